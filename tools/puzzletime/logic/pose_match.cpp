#include "tools/puzzletime/logic/pose_match.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cubexr::puzzletime {

Eigen::Quaterniond relative_to_neutral(const Eigen::Quaterniond& q_neutral,
                                       const Eigen::Quaterniond& q) {
  return (q_neutral.conjugate() * q).normalized();
}

double angle_between_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.conjugate() * b;
  // atan2 of |vec| and |w| stays accurate near 0 and 180 deg, where acos(|w|) does not.
  const double angle = 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
  return angle * 180.0 / std::numbers::pi;
}

bool PoseMatcher::update(double error_deg, double tolerance_deg) {
  const double limit = inside_ ? tolerance_deg + params_.hysteresis_deg : tolerance_deg;
  inside_ = error_deg <= limit;
  return inside_;
}

}  // namespace cubexr::puzzletime

#include "core/fusion/world_alignment.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cubexr::fusion {

namespace {

// Camera x within 10° of vertical (|x·up| > cos 10°): its horizontal part is too short to give
// a stable heading; the optical axis is then nearly horizontal and is used instead.
constexpr double kNearlyVerticalCos = 0.985;

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

const char* to_string(AlignmentUpdate update) {
  switch (update) {
    case AlignmentUpdate::kAccumulated:
      return "accumulated";
    case AlignmentUpdate::kReady:
      return "ready";
    case AlignmentUpdate::kRejectedGravity:
      return "rejected: specific force is not gravity";
    case AlignmentUpdate::kRestarted:
      return "restarted: up direction moved";
    case AlignmentUpdate::kRejectedInvalid:
      return "rejected: invalid input";
  }
  return "unknown";
}

Eigen::Isometry3d world_from_up_C(const Eigen::Vector3d& up_C) {
  const Eigen::Vector3d z = up_C.normalized();
  Eigen::Vector3d reference = Eigen::Vector3d::UnitX();  // the camera's x axis
  if (std::abs(reference.dot(z)) > kNearlyVerticalCos) reference = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d x = (reference - reference.dot(z) * z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T_C_W = Eigen::Isometry3d::Identity();
  T_C_W.linear().col(0) = x;
  T_C_W.linear().col(1) = y;
  T_C_W.linear().col(2) = z;
  return T_C_W;  // origin at the camera
}

Eigen::Vector3d up_in_camera(const Eigen::Quaterniond& q_C_B, const Eigen::Vector3d& acc_I_m_s2,
                             const Eigen::Isometry3d& T_B_I) {
  return (q_C_B.normalized() * (T_B_I.rotation() * acc_I_m_s2)).normalized();
}

WorldAlignment::WorldAlignment(const Eigen::Isometry3d& T_B_I, const Params& params)
    : T_B_I_(T_B_I), params_(params) {
  if (params.min_frames < 1) throw std::invalid_argument("WorldAlignment: min_frames must be >= 1");
  if (!(params.gravity_m_s2 > 0.0)) {
    throw std::invalid_argument("WorldAlignment: gravity_m_s2 must be > 0");
  }
  if (!(params.max_gravity_error_m_s2 > 0.0)) {
    throw std::invalid_argument("WorldAlignment: max_gravity_error_m_s2 must be > 0");
  }
  if (!(params.max_spread_rad > 0.0)) {
    throw std::invalid_argument("WorldAlignment: max_spread_rad must be > 0");
  }
}

AlignmentUpdate WorldAlignment::add(const Eigen::Quaterniond& q_C_B,
                                    const Eigen::Vector3d& acc_mean_I_m_s2) {
  if (!q_C_B.coeffs().allFinite() || std::abs(q_C_B.norm() - 1.0) > 1e-3 ||
      !acc_mean_I_m_s2.allFinite()) {
    return AlignmentUpdate::kRejectedInvalid;
  }
  if (std::abs(acc_mean_I_m_s2.norm() - params_.gravity_m_s2) > params_.max_gravity_error_m_s2) {
    return AlignmentUpdate::kRejectedGravity;
  }
  const Eigen::Vector3d up = up_in_camera(q_C_B, acc_mean_I_m_s2, T_B_I_);
  if (frames_ > 0) {
    const double deviation = angle_between(up, up_sum_.normalized());
    if (deviation > params_.max_spread_rad) {
      reset();
      up_sum_ = up;
      frames_ = 1;
      return ready() ? AlignmentUpdate::kReady : AlignmentUpdate::kRestarted;
    }
    max_deviation_rad_ = std::max(max_deviation_rad_, deviation);
  }
  up_sum_ += up;
  ++frames_;
  return ready() ? AlignmentUpdate::kReady : AlignmentUpdate::kAccumulated;
}

Eigen::Vector3d WorldAlignment::up_C() const {
  return frames_ > 0 ? Eigen::Vector3d(up_sum_.normalized()) : Eigen::Vector3d::Zero();
}

Eigen::Isometry3d WorldAlignment::T_C_W() const {
  return frames_ > 0 ? world_from_up_C(up_sum_) : Eigen::Isometry3d::Identity();
}

void WorldAlignment::reset() {
  up_sum_.setZero();
  frames_ = 0;
  max_deviation_rad_ = 0.0;
}

}  // namespace cubexr::fusion

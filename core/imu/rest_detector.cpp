#include "core/imu/rest_detector.hpp"

#include <algorithm>
#include <cmath>

#include "core/util/units.hpp"

namespace cubexr::imu {

namespace {
using util::kStandardGravity;
}

RestDetector::RestDetector(const Params& params) : params_(params) {}

void RestDetector::reset() {
  initialised_ = false;
  settle_s_ = 0.0;
  gyr_mean_.setZero();
  acc_mean_.setZero();
  gyr_var_ = 0.0;
  acc_var_ = 0.0;
  still_duration_s_ = 0.0;
}

bool RestDetector::update(const Eigen::Vector3d& gyr_rad_s, const Eigen::Vector3d& acc_m_s2,
                          double dt_s) {
  if (!std::isfinite(dt_s) || dt_s <= 0.0 || !gyr_rad_s.allFinite() || !acc_m_s2.allFinite()) {
    return is_rest();
  }
  if (!initialised_) {
    gyr_mean_ = gyr_rad_s;
    acc_mean_ = acc_m_s2;
    initialised_ = true;
    return is_rest();
  }
  // First-order low pass, exact for any dt: alpha = 1 - exp(-dt / tau).
  const double alpha = 1.0 - std::exp(-dt_s / std::max(params_.filter_tau_s, 1e-6));
  gyr_mean_ += alpha * (gyr_rad_s - gyr_mean_);
  acc_mean_ += alpha * (acc_m_s2 - acc_mean_);
  const double gyr_cap = 9.0 * params_.gyro_std_max_rad_s * params_.gyro_std_max_rad_s;
  const double acc_cap = 9.0 * params_.acc_std_max_m_s2 * params_.acc_std_max_m_s2;
  gyr_var_ += alpha * (std::min((gyr_rad_s - gyr_mean_).squaredNorm() / 3.0, gyr_cap) - gyr_var_);
  acc_var_ += alpha * (std::min((acc_m_s2 - acc_mean_).squaredNorm() / 3.0, acc_cap) - acc_var_);
  settle_s_ += dt_s;

  const bool jump = (gyr_rad_s - gyr_mean_).norm() > params_.gyro_jump_max_rad_s ||
                    (acc_m_s2 - acc_mean_).norm() > params_.acc_jump_max_m_s2;
  const bool quiet =
      !jump && settle_s_ >= params_.filter_tau_s &&
      std::sqrt(gyr_var_) < params_.gyro_std_max_rad_s &&
      std::sqrt(acc_var_) < params_.acc_std_max_m_s2 &&
      gyr_mean_.norm() < params_.gyro_mean_max_rad_s &&
      std::abs(acc_mean_.norm() - kStandardGravity) < params_.acc_norm_tolerance_m_s2;
  still_duration_s_ = quiet ? still_duration_s_ + dt_s : 0.0;
  return is_rest();
}

std::vector<RestPeriod> find_rest_periods(const std::vector<double>& t_s,
                                          const std::vector<Eigen::Vector3d>& gyr_rad_s,
                                          const std::vector<Eigen::Vector3d>& acc_m_s2,
                                          const RestDetector::Params& params) {
  std::vector<RestPeriod> periods;
  const std::size_t n = std::min({t_s.size(), gyr_rad_s.size(), acc_m_s2.size()});
  RestDetector detector(params);
  bool in_rest = false;
  RestPeriod current;
  for (std::size_t i = 0; i < n; ++i) {
    const double dt = i == 0 ? 0.0 : t_s[i] - t_s[i - 1];
    const bool rest = detector.update(gyr_rad_s[i], acc_m_s2[i], dt);
    if (rest && !in_rest) {
      // Back-date the start to where the quiet run began (the detector waited min_duration_s).
      std::size_t begin = i;
      const double start_t = t_s[i] - detector.rest_duration_s();
      while (begin > 0 && t_s[begin - 1] >= start_t) --begin;
      current.begin = begin;
      in_rest = true;
    }
    if (!rest && in_rest) {
      std::size_t end = i;
      while (end > current.begin + 1 && t_s[end - 1] > t_s[i] - params.filter_tau_s) --end;
      current.end = end;
      current.duration_s = t_s[end - 1] - t_s[current.begin];
      periods.push_back(current);
      in_rest = false;
    }
  }
  if (in_rest && n > 0) {
    current.end = n;
    current.duration_s = t_s[n - 1] - t_s[current.begin];
    periods.push_back(current);
  }
  return periods;
}

}  // namespace cubexr::imu

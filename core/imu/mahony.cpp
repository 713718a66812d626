#include "core/imu/mahony.hpp"

#include <algorithm>
#include <cmath>

#include "core/imu/orientation_init.hpp"

namespace cubexr::imu {
namespace {

// Eq. 2.16–2.17: q + ½ q ⊗ (0, ω)·δt, renormalised (first order, as in the seed).
Eigen::Quaterniond integrate(const Eigen::Quaterniond& q, const Eigen::Vector3d& w, double dt) {
  const Eigen::Quaterniond q_dot = q * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
  Eigen::Quaterniond next(q.coeffs() + 0.5 * dt * q_dot.coeffs());
  return next.normalized();
}

}  // namespace

MahonyFilter::MahonyFilter(const Params& params, bool use_magnetometer)
    : params_(params), use_magnetometer_(use_magnetometer) {
  reset();
}

void MahonyFilter::reset() {
  q_E_I_ = Eigen::Quaterniond::Identity();
  error_integral_.setZero();
  inclination_initialised_ = !params_.init_from_first_sample;
  heading_initialised_ = !params_.init_from_first_sample;
  has_last_step_ = false;
  q_prev_ = q_E_I_;
  error_integral_prev_.setZero();
  last_gyr_rad_s_.setZero();
  last_acc_dir_.setZero();
  last_dt_s_ = 0.0;
  time_since_mag_s_ = 0.0;
}

Eigen::Vector3d MahonyFilter::gyro_bias_rad_s() const {
  return -params_.ki * error_integral_;
}

UpdateResult MahonyFilter::update_imu(const Eigen::Vector3d& gyr_rad_s,
                                      const Eigen::Vector3d& acc_m_s2, double dt_s) {
  const UpdateResult checked = check_imu_sample(gyr_rad_s, acc_m_s2, dt_s, params_.max_dt_s);
  if (checked != UpdateResult::kApplied) return checked;
  const double acc_norm = acc_m_s2.norm();
  if (!inclination_initialised_) {
    if (acc_norm == 0.0) return UpdateResult::kIgnored;
    q_E_I_ = inclination_from_accelerometer(acc_m_s2);
    inclination_initialised_ = true;
    has_last_step_ = false;  // the sample initialised; there is no step for update_mag to redo
    return UpdateResult::kApplied;
  }
  q_prev_ = q_E_I_;
  error_integral_prev_ = error_integral_;
  last_gyr_rad_s_ = gyr_rad_s;
  // A free-falling (zero) reading has no direction: the gyroscope alone carries this step.
  last_acc_dir_ = acc_norm > 0.0 ? Eigen::Vector3d(acc_m_s2 / acc_norm) : Eigen::Vector3d::Zero();
  last_dt_s_ = dt_s;
  has_last_step_ = true;
  time_since_mag_s_ = std::min(time_since_mag_s_ + dt_s, params_.max_mag_interval_s);
  step(Eigen::Vector3d::Zero());
  return UpdateResult::kApplied;
}

void MahonyFilter::step(const Eigen::Vector3d& mag_error) {
  // Eq. 2.19: the predicted up direction in I.
  const Eigen::Vector3d g_hat_I = q_prev_.conjugate() * Eigen::Vector3d::UnitZ();
  // Eq. 2.18 (measured × predicted turns the estimate toward the measurement).
  const Eigen::Vector3d error = last_acc_dir_.cross(g_hat_I) + mag_error;
  error_integral_ = error_integral_prev_ + error * last_dt_s_;
  // Eq. 2.22 and 2.21.
  const Eigen::Vector3d phi = params_.kp * error + params_.ki * error_integral_;
  q_E_I_ = integrate(q_prev_, last_gyr_rad_s_ + phi, last_dt_s_);
}

UpdateResult MahonyFilter::update_mag(const Eigen::Vector3d& mag_uT) {
  if (!use_magnetometer_) return UpdateResult::kIgnored;
  if (!mag_uT.allFinite()) return UpdateResult::kNonFinite;
  const double norm = mag_uT.norm();
  if (norm == 0.0 || !inclination_initialised_) return UpdateResult::kIgnored;
  if (!heading_initialised_) {
    q_E_I_ = with_heading_from_magnetometer(q_E_I_, mag_uT);
    heading_initialised_ = true;
    has_last_step_ = false;
    time_since_mag_s_ = 0.0;
    return UpdateResult::kApplied;
  }
  if (!has_last_step_) return UpdateResult::kIgnored;
  // Eq. 2.20 with b_E from the measurement (see the header): only the heading is corrected.
  const Eigen::Vector3d m_I = mag_uT / norm;
  const Eigen::Vector3d h_E = q_prev_ * m_I;
  const Eigen::Vector3d b_E(0.0, std::hypot(h_E.x(), h_E.y()), h_E.z());
  const Eigen::Vector3d b_hat_I = q_prev_.conjugate() * b_E;
  const double weight = time_since_mag_s_ / last_dt_s_;
  step(weight * m_I.cross(b_hat_I));
  time_since_mag_s_ = 0.0;
  has_last_step_ = false;  // one magnetometer sample per IMU step
  return UpdateResult::kApplied;
}

}  // namespace cubexr::imu

#include "core/tracker/motion_extrapolation.hpp"

#include <cmath>
#include <stdexcept>

#include "core/imu/strapdown.hpp"

namespace cubexr::tracker {
namespace {

// Shrinks v towards zero near the floor (|v|² / (|v|² + floor²)) and clamps it to max_norm.
Eigen::Vector3d shrink_and_clamp(const Eigen::Vector3d& v, double floor, double max_norm) {
  const double n2 = v.squaredNorm();
  if (n2 == 0.0) return v;
  const Eigen::Vector3d shrunk = v * (n2 / (n2 + floor * floor));
  const double n = shrunk.norm();
  return n > max_norm ? Eigen::Vector3d(shrunk * (max_norm / n)) : shrunk;
}

void require_positive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("MotionExtrapolationParams::") + name +
                                " must be finite and > 0");
  }
}

}  // namespace

double fading_displacement(double delta_s, double tau_s) {
  if (!(tau_s > 0.0)) return 0.0;
  const double d = std::abs(delta_s);
  // τ (Δ - τ (1 - e^(-Δ/τ))); expm1 keeps it exact for Δ << τ, where it tends to ½ Δ².
  return tau_s * (d + tau_s * std::expm1(-d / tau_s));
}

double fading_velocity(double delta_s, double tau_s) {
  if (!(tau_s > 0.0)) return 0.0;
  const double d = std::abs(delta_s);
  const double v = -tau_s * std::expm1(-d / tau_s);
  return delta_s < 0.0 ? -v : v;
}

AccelerationEstimator::AccelerationEstimator(const MotionExtrapolationParams& params,
                                             const Eigen::Matrix3d& R_B_I,
                                             const Eigen::Vector3d& p_B_I)
    : params_(params), R_B_I_(R_B_I), p_B_I_(p_B_I) {
  require_positive(params.acceleration_lowpass_s, "acceleration_lowpass_s");
  require_positive(params.angular_acceleration_lowpass_s, "angular_acceleration_lowpass_s");
  require_positive(params.acceleration_persistence_s, "acceleration_persistence_s");
  require_positive(params.angular_acceleration_persistence_s, "angular_acceleration_persistence_s");
  require_positive(params.max_linear_acceleration_m_s2, "max_linear_acceleration_m_s2");
  require_positive(params.max_angular_acceleration_rad_s2, "max_angular_acceleration_rad_s2");
  require_positive(params.max_sample_gap_s, "max_sample_gap_s");
  if (!(params.acceleration_floor_m_s2 >= 0.0) || !(params.angular_acceleration_floor_rad_s2 >= 0.0)) {
    throw std::invalid_argument("MotionExtrapolationParams: the acceleration floors must be >= 0");
  }
}

void AccelerationEstimator::reset() {
  samples_ = 0;
  f_B_lowpass_.setZero();
  w_B_.setZero();
  alpha_B_lowpass_.setZero();
}

void AccelerationEstimator::add(int64_t t_ns, const Eigen::Vector3d& gyr_I_rad_s,
                                const Eigen::Vector3d& acc_I_m_s2) {
  if (!params_.enabled || !gyr_I_rad_s.allFinite() || !acc_I_m_s2.allFinite()) return;
  const Eigen::Vector3d w_B = R_B_I_ * gyr_I_rad_s;
  const Eigen::Vector3d f_B = R_B_I_ * acc_I_m_s2;
  if (samples_ == 0) {
    f_B_lowpass_ = f_B;
    w_B_ = w_B;
    last_t_ns_ = t_ns;
    samples_ = 1;
    return;
  }
  const double dt_s = static_cast<double>(t_ns - last_t_ns_) * 1e-9;
  if (dt_s <= 0.0) return;
  if (dt_s > params_.max_sample_gap_s) {
    reset();
    add(t_ns, gyr_I_rad_s, acc_I_m_s2);
    return;
  }
  const double k_f = -std::expm1(-dt_s / params_.acceleration_lowpass_s);
  const double k_a = -std::expm1(-dt_s / params_.angular_acceleration_lowpass_s);
  f_B_lowpass_ += k_f * (f_B - f_B_lowpass_);
  alpha_B_lowpass_ += k_a * ((w_B - w_B_) / dt_s - alpha_B_lowpass_);
  w_B_ = w_B;
  last_t_ns_ = t_ns;
  ++samples_;
}

Eigen::Vector3d AccelerationEstimator::angular_acceleration_B() const {
  if (!ready()) return Eigen::Vector3d::Zero();
  return shrink_and_clamp(alpha_B_lowpass_, params_.angular_acceleration_floor_rad_s2,
                          params_.max_angular_acceleration_rad_s2);
}

Eigen::Vector3d AccelerationEstimator::linear_acceleration_W(const Eigen::Quaterniond& q_W_B) const {
  if (!ready()) return Eigen::Vector3d::Zero();
  // The IMU sits at r = p_B_I: the origin's acceleration is the IMU's minus the rigid-body
  // terms of the arm (tangential α × r, centripetal ω × (ω × r)).
  const Eigen::Vector3d& r = p_B_I_;
  const Eigen::Vector3d alpha = alpha_B_lowpass_;
  const Eigen::Vector3d f_origin_B = f_B_lowpass_ - alpha.cross(r) - w_B_.cross(w_B_.cross(r));
  const Eigen::Vector3d a_W = q_W_B.normalized() * f_origin_B + imu::gravity_W_m_s2();
  return shrink_and_clamp(a_W, params_.acceleration_floor_m_s2, params_.max_linear_acceleration_m_s2);
}

}  // namespace cubexr::tracker

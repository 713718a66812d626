// The cube's pose at the display time (issue 14, part 6). An application asks where the cube
// will be when its frame is shown, 20-50 ms ahead of the newest IMU sample. Constant velocity
// misses a hand's acceleration: at 10 m/s² (a brisk hand) ½ a t² is 8 mm at 40 ms. The IMU
// measures that acceleration directly (the specific force rotated into W plus gravity), so the
// snapshot carries it, with the angular acceleration from the gyro's rate of change, and the
// prediction integrates both with an acceleration that fades:
//
//   a(t + s) = a(t) e^(-s/τ)   ⇒   v(t + Δ) = v + a τ (1 - e^(-Δ/τ)),
//                                  p(t + Δ) = p + v Δ + a τ (Δ - τ (1 - e^(-Δ/τ)))
//
// (and the same for the rotation vector with ω and α). τ → ∞ is constant acceleration, τ = 0
// constant velocity. A hand's acceleration does not persist: in a reaching movement (a
// minimum-jerk profile, 0.3-1 s long) it changes sign mid-way, so τ of a few tens of ms keeps
// most of the ½ a Δ² term at 20 ms and fades it by 100 ms, where a held acceleration would
// overshoot.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace cubexr::tracker {

struct MotionExtrapolationParams {
  bool enabled = true;  // false: constant velocity (the snapshot's accelerations stay zero)
  // First-order low-pass of the specific force (in B) and of the angular acceleration: the
  // accelerometer's noise (MPU-9250: 300 µg/√Hz) and the gyro's difference quotient (noise
  // ∝ 1/dt) need smoothing, but each ms of lag is a ms of prediction lost.
  double acceleration_lowpass_s = 0.008;
  double angular_acceleration_lowpass_s = 0.006;
  // τ of the fading acceleration (see above), linear and angular.
  double acceleration_persistence_s = 0.1;
  double angular_acceleration_persistence_s = 0.1;
  // Accelerations near these are mostly error, not motion: the accelerometer's residual bias
  // after calibration (~0.02 g) with the tilt error's share of g, and the gyro difference
  // quotient's noise. An acceleration a is used as a |a|² / (|a|² + floor²): a hand's motion
  // (metres per s², tens of rad/s²) passes, a cube held still predicts no drift.
  double acceleration_floor_m_s2 = 0.3;
  double angular_acceleration_floor_rad_s2 = 3.0;
  // Beyond these the samples are a knock or a drop (core/fusion's ESKF sees them as such), not
  // a hand's motion: the acceleration used is clamped to them.
  double max_linear_acceleration_m_s2 = 30.0;
  double max_angular_acceleration_rad_s2 = 150.0;
  // A gap between samples above this restarts the estimate (a device reset, a host sleep).
  double max_sample_gap_s = 0.25;
};

// The double integral of e^(-s/τ) over [0, Δ]: the displacement per unit of a fading
// acceleration. Even in Δ (a look back uses the same shape); τ <= 0 gives 0 (constant velocity).
double fading_displacement(double delta_s, double tau_s);
// The single integral: the velocity change per unit of fading acceleration, odd in Δ.
double fading_velocity(double delta_s, double tau_s);

// The accelerations of the cube body's origin, from its IMU samples. No allocation.
class AccelerationEstimator {
 public:
  // R_B_I, p_B_I: the IMU's mount in the body (CubeModel::T_B_I). Throws std::invalid_argument
  // for a non-positive low-pass or persistence time.
  AccelerationEstimator(const MotionExtrapolationParams& params, const Eigen::Matrix3d& R_B_I,
                        const Eigen::Vector3d& p_B_I);

  // One calibrated sample (I frame): angular rate (a constant gyro bias cancels in the rate of
  // change and barely matters in the centripetal term) and specific force.
  void add(int64_t t_ns, const Eigen::Vector3d& gyr_I_rad_s, const Eigen::Vector3d& acc_I_m_s2);
  void reset();
  bool ready() const { return samples_ >= 2; }

  // The linear acceleration of B's origin in W for the body's orientation q_W_B (W: gravity
  // along -z): R_W_B (f_B - α × r - ω × (ω × r)) + g, r = p_B_I; clamped. Zero until ready.
  Eigen::Vector3d linear_acceleration_W(const Eigen::Quaterniond& q_W_B) const;
  // The angular acceleration in B; clamped. Zero until ready.
  Eigen::Vector3d angular_acceleration_B() const;
  const MotionExtrapolationParams& params() const { return params_; }

 private:
  MotionExtrapolationParams params_;
  Eigen::Matrix3d R_B_I_;
  Eigen::Vector3d p_B_I_;
  int64_t last_t_ns_ = 0;
  uint64_t samples_ = 0;
  Eigen::Vector3d f_B_lowpass_ = Eigen::Vector3d::Zero();      // specific force in B
  Eigen::Vector3d w_B_ = Eigen::Vector3d::Zero();              // the newest rate, in B
  Eigen::Vector3d alpha_B_lowpass_ = Eigen::Vector3d::Zero();  // rad/s², in B
};

}  // namespace cubexr::tracker

// The seed's visuo-inertial fusion (seed §2.3, Fig. 2.14–2.15), faithfully, as the reference mode
// ("seed") that the ESKF is measured against.
//
// Orientation. A 6-axis Mahony filter (imu::MahonyFilter, seed §2.2.2.1) gives q_S_I in its own
// frame S (ENU, arbitrary heading). At each visual update the change of frame (eq. 2.27)
//   q_W_S = q_W_I,cam ⊗ q_S_I*,      q_W_I,cam = q_W_M,cam ⊗ q_I_M*
// maps S into the camera world W; between frames the orientation is (eq. 2.28)
//   q_W_I = q_W_S ⊗ q_S_I.
// At a visual update the orientation is therefore the camera's; between frames and during
// occlusions it follows the gyroscope (and the Mahony feedback) from there.
//
// Position. Eq. 2.28 with gravity added as in strapdown.hpp (g_W points down here):
//   a_W = q_W_I ⊗ (a_I − a_bias) ⊗ q_W_I* + g_W,
// integrated by imu::Strapdown (eq. 2.24–2.25) for the IMU's origin; the output is the pose of M,
// T_W_M = T_W_I ⊗ T_I_M, with the setup's T_I_M as given (the seed had no lever arm; nothing is
// estimated).
//
// Visual update (Fig. 2.15), applied on arrival as the seed did (no latency model: the camera
// pose replaces the state at the newest IMU sample):
//   p_W_I := the camera's,
//   v_W_I := (p_W_I,cam,k − p_W_I,cam,k−1) / (t_exp,k − t_exp,k−1) — the camera-position
//            difference over the exposure interval of the last two frames. The seed resets the
//            drift with the visual estimate and has no other velocity source; this is the mean
//            velocity over that interval (it lags the true one by half a frame, a·δt/2). For two
//            frames further apart than Params::max_frame_interval_s (an occlusion in between) the
//            difference says little about the current velocity, and the inertial one is kept.
//   q_W_S := eq. 2.27 again.
// The first visual update initialises the state (velocity zero); the pose is valid from then on.
//
// Accelerometer bias (Fig. 2.14). When the current and previous camera positions of M differ by
// less than Params::rest_threshold_m (no motion between the frames), the gravity-free
// acceleration in I over that interval, a_I = f_I + q_W_I* ⊗ g_W (raw, the bias included),
// averaged over the IMU samples since the previous frame, is pushed into an AccelBiasBuffer.
// When the buffer is full its mean becomes the bias and the buffer starts over. (The seed pushes
// "the current acceleration"; the interval mean is that acceleration over exactly the interval
// the camera found still, with the sensor noise averaged down.)
//
// Uncertainty summary (FusedPose sigmas). The seed has no covariance; the sigmas here are a
// growth model, not a filter output: at a visual update they are the camera's (its covariance
// when given, Params otherwise), and with τ the time since that frame's exposure
//   position_sigma_m      = σ_p,cam + σ_v·τ + ½·a_ε·τ²     (eq. 2.26, plus the velocity error)
//   orientation_sigma_rad = σ_θ,cam + ω_ε·τ
// with a_ε, ω_ε from Params and σ_v the velocity's: √2·σ_p,cam/δt for a velocity from two
// consecutive frames δt apart (the difference of two independent camera errors), and
// Params::unpaired_velocity_sigma_m_s when there is no such pair (the first frame, whose velocity
// is set to zero, and the first after a gap, which keeps the inertial velocity).
//
// Robustness (FusionStats): non-finite IMU samples or camera poses, non-unit quaternions and bad
// covariances are rejected without touching the state; an IMU sample not after the previous one is
// rejected; a gap above Params::max_imu_gap_s is a clock jump: the run restarts from that sample
// (Mahony and strapdown reset, pose invalid until the next camera pose; the accelerometer bias
// estimate is kept, it belongs to the sensor, not to the timeline). A camera pose exposed after
// the newest IMU sample is rejected (future); one exposed before the current run's first IMU
// sample or not after the previous applied frame is rejected (old). The seed has no gate:
// camera_rejected_gate stays 0. add_imu and add_camera allocate nothing.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/fusion/accel_bias_buffer.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/imu/mahony.hpp"
#include "core/imu/strapdown.hpp"

namespace cubexr::fusion {

class SeedFusion final : public PoseFusion {
 public:
  struct Params {
    // The 6-axis attitude filter (the seed's Mahony gains, mahony.hpp). Its max_dt_s must be at
    // least max_imu_gap_s, so that every accepted gap is a valid filter step.
    imu::MahonyFilter::Params mahony{};
    // An IMU gap above this (s) is a clock jump: restart and wait for the camera.
    double max_imu_gap_s = 0.5;
    // Fig. 2.14: camera positions of consecutive frames closer than this (m) mean "no motion".
    // 1 mm: above a marker tracker's frame-to-frame jitter at rest for a cube near the camera,
    // below the 3 mm a slow 0.1 m/s hand motion covers in one 30 Hz frame.
    double rest_threshold_m = 0.001;
    // Fig. 2.14: the bias is updated with the mean of this many still frame intervals (30 = 1 s
    // of rest at 30 Hz).
    std::size_t bias_buffer_frames = 30;
    // Two frames further apart than this (s) are not "consecutive": their difference is used
    // neither for the velocity nor for the rest test. 0.1 s = three 30 Hz frames.
    double max_frame_interval_s = 0.1;
    // A camera quaternion whose norm differs from 1 by more than this is rejected as invalid.
    double quaternion_norm_tolerance = 1e-3;
    // Camera 1-sigma used for the sigma summary when a pose has no covariance.
    double camera_position_sigma_m = 0.002;
    double camera_orientation_sigma_rad = 0.01;
    // Growth model of the sigma summary (see above): the velocity 1-sigma when no frame pair
    // gives it (m/s; 0.2 = a slow hand motion, unknown at the first frame), the residual
    // acceleration error a_ε of eq. 2.26 (m/s², bias residual + 0.5° of tilt leaking gravity
    // ≈ 0.1), and the gyroscope drift ω_ε (rad/s).
    double unpaired_velocity_sigma_m_s = 0.2;
    double acceleration_error_m_s2 = 0.1;
    double gyro_drift_rad_s = 0.005;
  };

  // Throws std::invalid_argument naming the parameter for a value that is not finite and positive
  // (non-negative for the sigmas), a zero buffer length, a non-finite T_I_M, or
  // mahony.max_dt_s < max_imu_gap_s.
  // (Two constructors rather than a default argument: a nested struct's member initialisers are
  // not usable in a default argument inside its enclosing class.)
  explicit SeedFusion(const FusionSetup& setup) : SeedFusion(setup, Params{}) {}
  SeedFusion(const FusionSetup& setup, const Params& params);

  std::string_view name() const override { return "seed"; }
  bool add_imu(const ImuSample& sample) override;
  bool add_camera(const CameraPose& pose) override;
  FusedPose pose() const override;
  FusedPose predict(int64_t t_ns) const override;
  FusionStats stats() const override { return stats_; }
  void reset() override;

  // The current accelerometer bias estimate (m/s², in I); zero until the buffer first fills.
  const Eigen::Vector3d& accel_bias_m_s2() const { return accel_bias_I_; }
  // Still frame intervals collected towards the next bias update.
  std::size_t bias_buffer_size() const { return bias_buffer_.size(); }
  const Params& params() const { return params_; }

 private:
  // Forget the run (Mahony, strapdown, camera history); keeps stats and the bias estimate.
  void restart_run();
  bool camera_pose_is_valid(const CameraPose& pose) const;
  // The orientation of I in W at the newest IMU sample (eq. 2.28).
  Eigen::Quaterniond q_W_I() const;
  // The sigma summary τ seconds after the last visual update.
  void fill_sigmas(FusedPose& out, double tau_s) const;

  Params params_;
  Eigen::Quaterniond q_I_M_;
  Eigen::Vector3d p_I_M_;

  imu::MahonyFilter mahony_;
  imu::Strapdown strapdown_;  // the state of I's origin in W
  AccelBiasBuffer bias_buffer_;
  Eigen::Vector3d accel_bias_I_ = Eigen::Vector3d::Zero();

  // IMU timeline of the current run.
  bool has_imu_ = false;
  int64_t run_start_ns_ = 0;
  int64_t last_imu_ns_ = 0;
  Eigen::Vector3d last_gyr_rad_s_ = Eigen::Vector3d::Zero();

  // Visual state.
  bool initialised_ = false;
  Eigen::Quaterniond q_W_S_ = Eigen::Quaterniond::Identity();  // eq. 2.27
  bool has_previous_frame_ = false;
  int64_t previous_frame_exposure_ns_ = 0;
  Eigen::Vector3d previous_frame_p_W_I_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_frame_p_W_M_ = Eigen::Vector3d::Zero();
  double camera_position_sigma_m_ = 0.0;
  double camera_orientation_sigma_rad_ = 0.0;
  double velocity_sigma_m_s_ = 0.0;  // σ_v of the sigma model, set at each visual update
  // Sum of the gravity-free accelerations in I since the previous applied frame (Fig. 2.14).
  Eigen::Vector3d interval_acc_sum_I_ = Eigen::Vector3d::Zero();
  uint64_t interval_acc_count_ = 0;

  FusionStats stats_;
};

}  // namespace cubexr::fusion

// The main fusion mode: the ESKF (eskf.hpp) with camera poses applied at their exposure time.
//
// Delayed updates without re-running the covariance: the filter (state + covariance) is kept at
// a *horizon* — the exposure time of the latest camera pose — and the IMU intervals after it wait
// in a fixed ring. The output state "now" is the horizon's nominal state propagated through the
// ring (cheap: no covariance). A camera pose with exposure t_e (IMU time t_e + t_d) moves the
// horizon forward to it, propagating state and covariance over the waiting intervals once, is
// applied there, and "now" is re-propagated from it. Every interval's covariance step is thus
// computed once, as in a filter that re-propagates everything after each late update, and the
// result is the same. The horizon also moves when the ring holds more than `history_s` of IMU
// (occlusions): a pose older than the horizon is rejected as too old.
//
// At rest (imu::RestDetector on the samples as the horizon passes them) zero-velocity and
// zero-rate pseudo-measurements hold the position still through occlusions and pin the gyro bias.
// Initialisation: from the first camera pose (q, p; v = 0 with a wide sigma); after
// `reinit_after_rejections` consecutive gated poses (the estimate has left the camera for good,
// e.g. a wrong initialisation on a flipped pose) the pose is re-initialised from the camera,
// biases kept.
#pragma once

#include <vector>

#include "core/fusion/eskf.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/imu/rest_detector.hpp"

namespace cubexr::fusion {

class EskfFusion : public PoseFusion {
 public:
  struct Params {
    EskfNoise noise;
    // Initial 1-sigma uncertainties.
    double initial_velocity_sigma_m_s = 0.5;     // hand motion at first sight
    double initial_gyro_bias_sigma_rad_s = 0.05;  // ~3°/s: MPU-9250 ZRO ±5°/s, before calibration
    double initial_acc_bias_sigma_m_s2 = 0.3;     // ±60 mg offsets (data sheet ±80 mg)
    double initial_lever_arm_sigma_m = 0.03;      // unknown mount: within a few cm (BROAD 1–3 cm)
    double initial_time_offset_sigma_s = 0.01;
    // Scale factors (eskf.hpp): MPU-9250 sensitivity tolerance ±3 % before calibration, ~0.5 %
    // after; 0 disables the state.
    double initial_acc_scale_sigma = 0.01;
    double initial_gyro_scale_sigma = 0.01;
    // Cross-axis sensitivities (eskf.hpp): MPU-9250 ±2 % before calibration; 0 disables them.
    double initial_acc_cross_axis_sigma = 0.01;
    double initial_gyro_cross_axis_sigma = 0.01;
    // The body's axes relative to the IMU's are refined from this prior (see eskf.hpp).
    bool estimate_extrinsic_rotation = true;
    double initial_extrinsic_rotation_sigma_rad = 0.035;  // 2°
    bool estimate_time_offset = true;
    double max_time_offset_s = 0.1;  // |t_d| clamp: beyond this the timing is broken, not late
    // Camera noise when a pose carries no covariance (a marker tracker at ~0.5 m: 0.7° and a few
    // mm, worse along the optical axis, which the fusion does not know here — so isotropic).
    double camera_rotation_sigma_rad = 0.0122;  // 0.7°
    double camera_position_sigma_m = 0.006;
    // χ²(6) at 1 − 1e-5: rejects planar-ambiguity flips (tens of degrees) while the normal tail
    // of the camera noise passes.
    double gate_chi2 = 33.1;
    // When the pose fails the gate but its orientation alone passes χ²(3) at 1 − 1e-5, it is the
    // inertial position that has left (a knock saturating the accelerometer), not a flipped pose:
    // position and velocity uncertainty are widened and the pose is applied.
    double rotation_gate_chi2 = 25.9;
    double reanchor_velocity_time_s = 0.2;  // velocity sigma widened to |r_p| / this
    // Camera noise learnt from the innovations (poses without a covariance): the running mean of
    // r rᵀ over ~`adaptive_noise_window` poses (not r rᵀ − H P Hᵀ, the unbiased estimate: that one
    // feeds back — a wide P makes R small, which narrows P — and diverged on BROAD; E[r rᵀ] is
    // stable and high by H P Hᵀ, which at 30 Hz is small next to the camera noise), used from `adaptive_noise_min_poses` on,
    // its eigenvalues kept within the floor and ceiling sigmas. Learns the depth axis and the
    // real noise level of whatever tracker feeds the fusion.
    bool adaptive_camera_noise = true;
    int adaptive_noise_window = 200;
    int adaptive_noise_min_poses = 30;
    double adaptive_rotation_sigma_floor_rad = 0.001;
    double adaptive_position_sigma_floor_m = 0.0003;
    double adaptive_rotation_sigma_ceiling_rad = 0.2;
    double adaptive_position_sigma_ceiling_m = 0.1;
    int reinit_after_rejections = 8;
    // The covariance is propagated over blocks of IMU intervals this long (the nominal state
    // over every interval): the error dynamics change slowly next to 1 kHz, and a 40-state step
    // costs a few µs. Every update first brings the covariance to the state's time.
    double covariance_period_s = 0.004;
    // IMU history: how late a camera pose may arrive. The ring holds `history_capacity` intervals
    // (0.5 s at 4 kHz).
    double history_s = 0.5;
    int history_capacity = 2048;
    // A gap between IMU samples above this is a clock jump (device reset, host sleep): restart.
    double max_imu_gap_s = 0.25;
    // Rest pseudo-measurements.
    bool rest_updates = true;
    imu::RestDetector::Params rest;
    double rest_update_period_s = 0.05;
    double rest_velocity_sigma_m_s = 0.003;
    double rest_rate_sigma_rad_s = 0.003;
    double rest_gate_chi2 = 16.3;  // χ²(3) at 0.999
    // Knocks: a sample whose acceleration departs from its 50 ms low-pass by more than this
    // (5 g: beyond a hand's motion) is a tap or a drop on the table, sampled too coarsely (and
    // often clipped) for its velocity increment to be trusted: the velocity uncertainty is
    // widened by that increment, so the next camera pose — or a zero-velocity update once the
    // gyro is quiet — resets the velocity instead of being gated. (Integrating the low-pass in
    // its place instead was tried: worse on BROAD's tapping trial, the taps do move the body.)
    double knock_threshold_m_s2 = 50.0;
    double knock_lowpass_tau_s = 0.05;
    // Still: a quiet bias-corrected gyro alone (the accelerometer ignored, so knocks do not break
    // it) also gives zero-velocity updates — a cube lying on a tapped table, or held still while
    // occluded. Gated like the rest updates, so a filter that knows the cube moves (a translation
    // without rotation) is not stopped.
    bool still_updates = true;
    imu::RestDetector::Params still = still_params();
  };

  // The still detector's defaults (see Params::still).
  static imu::RestDetector::Params still_params();

  explicit EskfFusion(const FusionSetup& setup) : EskfFusion(setup, Params{}) {}
  EskfFusion(const FusionSetup& setup, const Params& params);

  std::string_view name() const override { return "eskf"; }
  bool add_imu(const ImuSample& sample) override;
  bool add_camera(const CameraPose& pose) override;
  FusedPose pose() const override;
  FusedPose predict(int64_t t_ns) const override;
  FusionStats stats() const override { return stats_; }
  void reset() override;

  // For tests and diagnostics: the filter at its horizon.
  bool initialised() const { return initialised_; }
  const EskfState& horizon_state() const { return horizon_; }
  const EskfCovariance& horizon_covariance() const { return P_; }
  const Params& params() const { return params_; }

 private:
  size_t ring_size() const { return ring_count_; }
  const ImuInterval& ring_at(size_t k) const {
    return ring_[(ring_head_ + k) % ring_.size()];
  }
  void ring_pop() {
    ring_head_ = (ring_head_ + 1) % ring_.size();
    --ring_count_;
  }
  void ring_push(const ImuInterval& in);

  void restart();  // state back to "waiting for the camera", history kept
  void initialise(const CameraPose& pose, const PoseMeasurement& z, int64_t t_update_ns,
                  bool keep_biases);
  // Moves the horizon (state + covariance) forward to t_ns through the ring.
  void advance_horizon_to(int64_t t_ns);
  void rest_update(const ImuInterval& in, double dt_s);
  void flush_covariance();
  // the pending covariance block, to the horizon's time
  void zero_velocity_update();
  void repropagate_now();
  Eigen::Vector3d rate_at_horizon() const;  // bias-corrected angular rate at the horizon
  PoseMeasurement measurement_of(const CameraPose& pose) const;
  void learn_camera_noise(const PoseResidual& prior);

  FusionSetup setup_;
  Params params_;
  FusionStats stats_;

  std::vector<ImuInterval> ring_;
  size_t ring_head_ = 0, ring_count_ = 0;
  bool has_last_sample_ = false;
  ImuSample last_sample_;

  bool initialised_ = false;
  EskfState horizon_;
  EskfCovariance P_ = EskfCovariance::Zero();
  EskfState now_;
  int64_t last_camera_exposure_ns_ = INT64_MIN;
  int consecutive_rejections_ = 0;
  Matrix6d learnt_noise_ = Matrix6d::Zero();        // running mean of r rᵀ
  Matrix6d learnt_noise_spd_ = Matrix6d::Identity();  // its projection used as R
  int learnt_noise_count_ = 0;

  imu::RestDetector rest_detector_;
  imu::RestDetector still_detector_;
  Eigen::Vector3d knock_lowpass_m_s2_ = Eigen::Vector3d::Zero();  // of the incoming samples

  int64_t last_rest_update_ns_ = INT64_MIN;
  bool horizon_corrected_ = false;
  // The covariance block being accumulated: the state at its start and the dt-weighted sums.
  bool covariance_pending_ = false;
  EskfState covariance_start_;
  ImuInterval covariance_sum_;
  double covariance_dt_s_ = 0.0;  // an update since "now" was last propagated from it
};

}  // namespace cubexr::fusion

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
//
// Outages and returns (issue 14): an outage may cost accuracy, never the track.
//  - Fade: while the horizon's position sigma is beyond `fade_position_sigma_m` and the body is
//    not at rest, the IMU alone no longer knows where the body is, and double integration would
//    carry the estimate away by b t²/2. The velocity and the position then follow first-order
//    Gauss–Markov models on top of the inertial propagation (the velocity alone while only its
//    sigma is beyond `fade_velocity_sigma_threshold_m_s`): every `fade_period_s`
//      v ← a_v v,             a_v = exp(−Δt/fade_velocity_time_s), P_vv += (1 − a_v²) σ_v²
//      p ← c + a_p (p − c),   a_p = exp(−Δt/fade_position_time_s), P_pp += (1 − a_p²) σ_reach²
//    (c the anchor: the running mean of the camera positions over ~`anchor_time_s`, where a hand
//    works; rows and columns of P scaled with the state). The estimate fades from dead reckoning
//    to "somewhere near where the hand was", its sigma to the hand's reach.
//  - Bounds: a bias beyond `max_gyro_bias_rad_s` / `max_acc_bias_m_s2` or a velocity beyond
//    `max_velocity_m_s` is no sensor and no hand: it ran away; it is reset (zero, its initial
//    sigma, its correlations dropped).
//  - Returns: a gated pose that agrees with the previous gated pose (their relative rotation is
//    the IMU's between them, within χ²(3); the camera's own displacement possible for a hand) is
//    a camera that is back, not a flip: after `return_consistent_poses` such poses
//    (`return_consistent_poses_lost` while the position is not valid) the estimate is
//    re-initialised from the camera, the biases kept with their sigmas widened to at least the
//    initial ones, so that a bias that drifted during the outage is learnt again.
//  - Numerics: the Joseph form for updates whose prior is far wider than the measurement
//    (eskf.hpp, `joseph_form_ratio`).
//  - FusedPose::position_valid while the position sigma is at most `position_valid_sigma_m`.
// legacy_params() turns all of this off (the behaviour before issue 14, for the benchmark).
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

    // Outages and returns (see the header comment).
    // Position validity: FusedPose::position_valid while the position sigma is at most this
    // (10 cm, where the fade below starts: ~2 s of dead reckoning; beyond it the IMU no longer
    // knows where the body is, and a drawn cube would sit visibly elsewhere).
    double position_valid_sigma_m = 0.1;
    // The Joseph-form covariance update for priors this many times wider than the measurement.
    double joseph_form_ratio = 1e4;
    // Fade: starts beyond this position sigma (~2 s of dead reckoning on BROAD: the IMU's
    // velocity is still worth more than none for a second or two), when not at rest; applied
    // every fade_period_s.
    bool outage_fade = true;
    double fade_position_sigma_m = 0.1;
    double fade_period_s = 0.05;
    // The velocity alone also fades while its sigma is beyond this (a position fixed by single
    // frames after an outage, the velocity still unknown: held rather than integrated).
    double fade_velocity_sigma_threshold_m_s = 0.2;
    double fade_velocity_time_s = 1.0;    // a hand's motion reverses within a second or so
    double fade_velocity_sigma_m_s = 0.3;  // a hand's typical speed
    // The anchor takes over within a second or two: once the velocity is unknown, where the
    // hand works says more than where the integration went (1 s: the largest error on BROAD
    // 1.34 → 0.90 m against 5 s).
    double fade_position_time_s = 1.0;
    double fade_reach_m = 0.3;            // how far from its working place a hand goes
    double anchor_time_s = 10.0;          // 0: the anchor is the newest camera position
    // A frame stands for at most this long in the anchor's time-weighted mean (after it may
    // come an outage, where the hand was not seen).
    double anchor_max_frame_weight_s = 0.1;
    // Bounds: twice the MPU-9250's data-sheet tolerances (ZRO ±5°/s, zero-g ±80 mg); a hand
    // shaking a body fast reaches 5 m/s (BROAD's fast translation), none 8.
    double max_gyro_bias_rad_s = 0.17;
    double max_acc_bias_m_s2 = 1.6;
    double max_velocity_m_s = 8.0;
    // Returns: consistent gated poses that re-initialise (0: off), and as many while the
    // position is not valid (a state that uncertain has nothing to defend against a flip).
    int return_consistent_poses = 3;
    int return_consistent_poses_lost = 2;
    // Two gated poses agree in position when the camera moved at most max_velocity_m_s times
    // the time between them plus this many sigmas of the camera's position noise (of the
    // difference).
    double return_position_sigmas = 3.0;
  };

  // The parameters with every part of "outages and returns" off: the fusion as it was before
  // issue 14 (the accuracy benchmark's comparison).
  static Params legacy_params();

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
  double horizon_position_sigma_m() const;
  void fade(double dt_s);           // the outage fade over dt_s at the horizon
  void enforce_bounds();            // resets biases and velocity that ran away
  void reset_block(int index, double sigma);  // a 3-vector's covariance: sigma², uncorrelated
  void update_anchor(int64_t t_ns);
  // A gated pose: whether the camera is back (re-initialise from it).
  bool camera_is_back(const PoseMeasurement& z);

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
  // The previous gated pose (returns): the camera's and the estimate's orientation of M then.
  bool has_rejected_ = false;
  int consistent_rejections_ = 0;
  int64_t rejected_t_ns_ = 0;
  Eigen::Quaterniond rejected_q_camera_ = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond rejected_q_estimate_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rejected_p_camera_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rejected_rotation_cov_ = Eigen::Matrix3d::Zero();
  // The fade's anchor (p_W_I) and its clock.
  Eigen::Vector3d anchor_p_W_I_ = Eigen::Vector3d::Zero();
  int64_t anchor_t_ns_ = INT64_MIN;
  double fade_dt_s_ = 0.0;
  bool resting_ = false;  // the rest or still detector holds at the horizon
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

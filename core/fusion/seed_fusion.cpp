#include "core/fusion/seed_fusion.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cubexr::fusion {
namespace {

// The Mahony filter needs a valid time step even for the sample that only initialises its
// inclination (the step length is then unused); any positive value below max_dt_s does.
constexpr double kInitialisingStep_s = 1e-3;

void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("SeedFusion::Params::") + name +
                                " must be finite and positive, got " + std::to_string(value));
  }
}

void require_non_negative(double value, const char* name) {
  if (!std::isfinite(value) || value < 0.0) {
    throw std::invalid_argument(std::string("SeedFusion::Params::") + name +
                                " must be finite and non-negative, got " + std::to_string(value));
  }
}

const SeedFusion::Params& validated(const SeedFusion::Params& p) {
  require_positive(p.max_imu_gap_s, "max_imu_gap_s");
  require_positive(p.rest_threshold_m, "rest_threshold_m");
  if (p.bias_buffer_frames == 0) {
    throw std::invalid_argument("SeedFusion::Params::bias_buffer_frames must be at least 1, got 0");
  }
  require_positive(p.max_frame_interval_s, "max_frame_interval_s");
  require_positive(p.quaternion_norm_tolerance, "quaternion_norm_tolerance");
  require_non_negative(p.camera_position_sigma_m, "camera_position_sigma_m");
  require_non_negative(p.camera_orientation_sigma_rad, "camera_orientation_sigma_rad");
  require_non_negative(p.unpaired_velocity_sigma_m_s, "unpaired_velocity_sigma_m_s");
  require_non_negative(p.acceleration_error_m_s2, "acceleration_error_m_s2");
  require_non_negative(p.gyro_drift_rad_s, "gyro_drift_rad_s");
  if (!std::isfinite(p.mahony.max_dt_s) || p.mahony.max_dt_s < p.max_imu_gap_s) {
    throw std::invalid_argument("SeedFusion::Params::mahony.max_dt_s (" +
                                std::to_string(p.mahony.max_dt_s) +
                                ") must be at least max_imu_gap_s (" +
                                std::to_string(p.max_imu_gap_s) + ")");
  }
  return p;
}

// The 1-sigma of the largest axis of a 3×3 covariance block.
double largest_sigma(const Eigen::Matrix3d& block) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(block, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, solver.eigenvalues().maxCoeff()));
}

// exp of a rotation vector, as a unit quaternion.
Eigen::Quaterniond rotation_vector_to_quaternion(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-12) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle));
}

}  // namespace

SeedFusion::SeedFusion(const FusionSetup& setup, const Params& params)
    : params_(validated(params)),
      mahony_(params_.mahony, /*use_magnetometer=*/false),
      bias_buffer_(params_.bias_buffer_frames) {
  if (!setup.T_I_M.matrix().allFinite()) {
    throw std::invalid_argument("SeedFusion: FusionSetup::T_I_M is not finite");
  }
  q_I_M_ = Eigen::Quaterniond(setup.T_I_M.rotation()).normalized();
  p_I_M_ = setup.T_I_M.translation();
  reset();
}

void SeedFusion::reset() {
  restart_run();
  accel_bias_I_.setZero();
  stats_ = FusionStats{};
}

void SeedFusion::restart_run() {
  mahony_.reset();
  strapdown_.reset();
  bias_buffer_.clear();
  has_imu_ = false;
  run_start_ns_ = 0;
  last_imu_ns_ = 0;
  last_gyr_rad_s_.setZero();
  initialised_ = false;
  q_W_S_.setIdentity();
  has_previous_frame_ = false;
  previous_frame_exposure_ns_ = 0;
  previous_frame_p_W_I_.setZero();
  previous_frame_p_W_M_.setZero();
  camera_position_sigma_m_ = 0.0;
  camera_orientation_sigma_rad_ = 0.0;
  velocity_sigma_m_s_ = 0.0;
  interval_acc_sum_I_.setZero();
  interval_acc_count_ = 0;
}

Eigen::Quaterniond SeedFusion::q_W_I() const {
  return (q_W_S_ * mahony_.q_E_I()).normalized();  // eq. 2.28: q_res = q_dif ⊗ q_imu
}

bool SeedFusion::add_imu(const ImuSample& sample) {
  ++stats_.imu_samples;
  if (!sample.gyr_rad_s.allFinite() || !sample.acc_m_s2.allFinite() ||
      (sample.has_mag && !sample.mag_uT.allFinite())) {
    ++stats_.imu_rejected;
    return false;
  }
  if (has_imu_ && sample.t_ns <= last_imu_ns_) {
    ++stats_.imu_rejected;
    return false;
  }
  if (has_imu_ && ns_to_seconds(sample.t_ns - last_imu_ns_) > params_.max_imu_gap_s) {
    // A clock jump: nothing integrated across it would mean anything.
    ++stats_.clock_jumps;
    restart_run();
  }

  if (!has_imu_) {
    // The first sample of a run initialises the Mahony inclination and nothing else.
    mahony_.update_imu(sample.gyr_rad_s, sample.acc_m_s2, kInitialisingStep_s);
    has_imu_ = true;
    run_start_ns_ = sample.t_ns;
    last_imu_ns_ = sample.t_ns;
    last_gyr_rad_s_ = sample.gyr_rad_s;
    return true;
  }

  const double dt_s = ns_to_seconds(sample.t_ns - last_imu_ns_);
  // Cannot fail: the sample is finite and 0 < dt_s <= max_imu_gap_s <= mahony.max_dt_s.
  mahony_.update_imu(sample.gyr_rad_s, sample.acc_m_s2, dt_s);
  last_imu_ns_ = sample.t_ns;
  last_gyr_rad_s_ = sample.gyr_rad_s;

  if (initialised_) {
    const Eigen::Quaterniond q_W_I_now = q_W_I();
    // Eq. 2.28 (bias removed) integrated with eq. 2.24–2.25.
    strapdown_.propagate(q_W_I_now, sample.acc_m_s2 - accel_bias_I_, dt_s);
    // Fig. 2.14: the gravity-free acceleration in I, raw (bias included), for the bias buffer.
    interval_acc_sum_I_ += sample.acc_m_s2 + q_W_I_now.conjugate() * imu::gravity_W_m_s2();
    ++interval_acc_count_;
  }
  return true;
}

bool SeedFusion::camera_pose_is_valid(const CameraPose& pose) const {
  if (!pose.q_W_M.coeffs().allFinite() || !pose.p_W_M.allFinite()) return false;
  if (std::abs(pose.q_W_M.norm() - 1.0) > params_.quaternion_norm_tolerance) return false;
  if (pose.has_covariance) {
    const Matrix6d& c = pose.covariance;
    if (!c.allFinite()) return false;
    const double scale = c.cwiseAbs().maxCoeff();
    if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
    // Positive definite (a fixed-size Cholesky: no allocation).
    const Eigen::LLT<Matrix6d> llt(c);
    if (llt.info() != Eigen::Success) return false;
  }
  return true;
}

bool SeedFusion::add_camera(const CameraPose& pose) {
  ++stats_.camera_poses;
  if (!camera_pose_is_valid(pose)) {
    ++stats_.camera_rejected_invalid;
    return false;
  }
  if (!has_imu_ || pose.t_exposure_ns > last_imu_ns_) {
    ++stats_.camera_rejected_future;
    return false;
  }
  if (pose.t_exposure_ns < run_start_ns_ ||
      (has_previous_frame_ && pose.t_exposure_ns <= previous_frame_exposure_ns_)) {
    ++stats_.camera_rejected_old;
    return false;
  }

  // The camera's pose of I: T_W_I = T_W_M ⊗ T_I_M⁻¹.
  const Eigen::Quaterniond q_W_M = pose.q_W_M.normalized();
  const Eigen::Quaterniond q_W_I_cam = (q_W_M * q_I_M_.conjugate()).normalized();
  const Eigen::Vector3d p_W_I_cam = pose.p_W_M - q_W_I_cam * p_I_M_;

  const bool consecutive =
      has_previous_frame_ &&
      ns_to_seconds(pose.t_exposure_ns - previous_frame_exposure_ns_) <= params_.max_frame_interval_s;

  // Fig. 2.14: no motion between consecutive frames → the interval's mean gravity-free
  // acceleration is a bias sample. Only intervals integrated with a valid q_W_S count.
  if (consecutive && initialised_ && interval_acc_count_ > 0 &&
      (pose.p_W_M - previous_frame_p_W_M_).norm() < params_.rest_threshold_m) {
    const Eigen::Vector3d interval_mean =
        interval_acc_sum_I_ / static_cast<double>(interval_acc_count_);
    if (bias_buffer_.push(interval_mean)) {
      accel_bias_I_ = bias_buffer_.mean();
      bias_buffer_.clear();
    }
  }
  interval_acc_sum_I_.setZero();
  interval_acc_count_ = 0;

  // Fig. 2.15: the visual update resets position and velocity, and re-estimates the frame change.
  imu::StrapdownState state;
  state.p_W = p_W_I_cam;
  if (consecutive) {
    state.v_W = (p_W_I_cam - previous_frame_p_W_I_) /
                ns_to_seconds(pose.t_exposure_ns - previous_frame_exposure_ns_);
  } else if (initialised_) {
    state.v_W = strapdown_.state().v_W;  // after a gap: the inertial velocity
  }  // else: the first frame, at rest as far as anything knows
  if (initialised_) {
    strapdown_.set_state(state);
  } else {
    strapdown_.reset(state);
    initialised_ = true;
    ++stats_.reinitialisations;
  }
  q_W_S_ = (q_W_I_cam * mahony_.q_E_I().conjugate()).normalized();  // eq. 2.27

  if (pose.has_covariance) {
    camera_orientation_sigma_rad_ = largest_sigma(pose.covariance.topLeftCorner<3, 3>());
    camera_position_sigma_m_ = largest_sigma(pose.covariance.bottomRightCorner<3, 3>());
  } else {
    camera_orientation_sigma_rad_ = params_.camera_orientation_sigma_rad;
    camera_position_sigma_m_ = params_.camera_position_sigma_m;
  }
  // σ_v: two independent camera position errors over the frame interval.
  velocity_sigma_m_s_ =
      consecutive ? std::sqrt(2.0) * camera_position_sigma_m_ /
                        ns_to_seconds(pose.t_exposure_ns - previous_frame_exposure_ns_)
                  : params_.unpaired_velocity_sigma_m_s;
  has_previous_frame_ = true;
  previous_frame_exposure_ns_ = pose.t_exposure_ns;
  previous_frame_p_W_I_ = p_W_I_cam;
  previous_frame_p_W_M_ = pose.p_W_M;
  ++stats_.camera_applied;
  return true;
}

void SeedFusion::fill_sigmas(FusedPose& out, double tau_s) const {
  const double tau = std::max(0.0, tau_s);
  out.position_sigma_m = camera_position_sigma_m_ + velocity_sigma_m_s_ * tau +
                         imu::position_error_from_acceleration_bias_m(
                             params_.acceleration_error_m_s2, tau);  // eq. 2.26
  out.orientation_sigma_rad = camera_orientation_sigma_rad_ + params_.gyro_drift_rad_s * tau;
}

FusedPose SeedFusion::pose() const {
  FusedPose out;
  out.t_ns = last_imu_ns_;
  if (!initialised_) return out;
  const Eigen::Quaterniond q_W_I_now = q_W_I();
  const imu::StrapdownState& s = strapdown_.state();
  // T_W_M = T_W_I ⊗ T_I_M.
  const Eigen::Vector3d r_W = q_W_I_now * p_I_M_;  // I's origin to M's, in W
  const Eigen::Vector3d w_I = last_gyr_rad_s_ - mahony_.gyro_bias_rad_s();
  out.valid = true;
  out.position_valid = true;  // the seed's method has no limit: the tracker's recency rule
  out.q_W_M = (q_W_I_now * q_I_M_).normalized();
  out.p_W_M = s.p_W + r_W;
  out.v_W_M = s.v_W + (q_W_I_now * w_I).cross(r_W);  // rigid body: v_M = v_I + ω × r
  out.w_M_rad_s = q_I_M_.conjugate() * w_I;
  out.last_camera_exposure_ns = previous_frame_exposure_ns_;
  fill_sigmas(out, ns_to_seconds(last_imu_ns_ - previous_frame_exposure_ns_));
  return out;
}

FusedPose SeedFusion::predict(int64_t t_ns) const {
  FusedPose out = pose();
  if (!out.valid) {
    out.t_ns = t_ns;
    return out;
  }
  // In double: a caller's far-off time must not overflow the int64 difference.
  const double dt_s = ns_to_seconds(t_ns) - ns_to_seconds(out.t_ns);
  // Constant angular velocity (in M, so applied on the right) and constant linear velocity.
  out.q_W_M = (out.q_W_M * rotation_vector_to_quaternion(out.w_M_rad_s * dt_s)).normalized();
  out.p_W_M += out.v_W_M * dt_s;
  out.t_ns = t_ns;
  fill_sigmas(out, ns_to_seconds(t_ns - previous_frame_exposure_ns_));
  return out;
}

}  // namespace cubexr::fusion

#include "core/fusion/eskf_fusion.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cubexr::fusion {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using I = EskfIndex;

namespace {

bool finite(const Vector3d& v) { return v.allFinite(); }

// Host times are steady-clock nanoseconds, far from the int64 limits; a time near them (an
// unset INT64_MIN, a corrupted stamp) would overflow the differences taken below.
bool plausible_time(int64_t t_ns) {
  constexpr int64_t kLimit = INT64_MAX / 4;
  return t_ns > -kLimit && t_ns < kLimit;
}

// The pose extrapolated `dt_s` ahead with constant rates (angular rate w_I in I).
void extrapolate(Quaterniond& q_W_I, Vector3d& p_W_I, const Vector3d& v_W_I, const Vector3d& w_I,
                 double dt_s) {
  q_W_I = (q_W_I * quaternion_exp(w_I * dt_s)).normalized();
  p_W_I += v_W_I * dt_s;
}

}  // namespace

imu::RestDetector::Params EskfFusion::still_params() {
  imu::RestDetector::Params p;
  p.filter_tau_s = 0.1;
  p.gyro_std_max_rad_s = 0.02;
  p.gyro_mean_max_rad_s = 0.02;  // bias-corrected: a slow turn is not still
  p.gyro_jump_max_rad_s = 0.1;
  p.acc_std_max_m_s2 = 1e9;  // the accelerometer plays no part
  p.acc_jump_max_m_s2 = 1e9;
  p.acc_norm_tolerance_m_s2 = 1e9;
  p.min_duration_s = 0.25;
  return p;
}

EskfFusion::Params EskfFusion::legacy_params() {
  Params p;
  constexpr double kNever = std::numeric_limits<double>::infinity();
  p.position_valid_sigma_m = kNever;
  p.joseph_form_ratio = kNever;
  p.outage_fade = false;
  p.fade_period_s = kNever;
  p.max_gyro_bias_rad_s = kNever;
  p.max_acc_bias_m_s2 = kNever;
  p.max_velocity_m_s = kNever;
  p.return_consistent_poses = 0;
  return p;
}

EskfFusion::EskfFusion(const FusionSetup& setup, const Params& params)
    : setup_(setup), params_(params), rest_detector_(params.rest), still_detector_(params.still) {
  if (params_.history_capacity < 2) throw std::invalid_argument("eskf: history_capacity < 2");
  if (!(params_.history_s > 0.0)) throw std::invalid_argument("eskf: history_s must be > 0");
  if (!(params_.fade_period_s > 0.0)) throw std::invalid_argument("eskf: fade_period_s must be > 0");
  if (params_.outage_fade &&
      !(params_.fade_velocity_time_s > 0.0 && params_.fade_position_time_s > 0.0)) {
    throw std::invalid_argument(
        "eskf: fade_velocity_time_s and fade_position_time_s must be > 0 with outage_fade");
  }
  if (!(params_.anchor_time_s >= 0.0)) throw std::invalid_argument("eskf: anchor_time_s < 0");
  if (params_.return_consistent_poses > 0 && params_.return_consistent_poses_lost < 1) {
    throw std::invalid_argument("eskf: return_consistent_poses_lost must be >= 1");
  }
  ring_.resize(static_cast<size_t>(params_.history_capacity));
}

void EskfFusion::reset() {
  stats_ = {};
  ring_head_ = ring_count_ = 0;
  has_last_sample_ = false;
  restart();
}

void EskfFusion::restart() {
  initialised_ = false;
  P_.setZero();
  consecutive_rejections_ = 0;
  last_camera_exposure_ns_ = INT64_MIN;
  rest_detector_.reset();
  still_detector_.reset();
  last_rest_update_ns_ = INT64_MIN;
  covariance_pending_ = false;
  learnt_noise_.setZero();
  learnt_noise_spd_.setIdentity();
  learnt_noise_count_ = 0;
  has_rejected_ = false;
  consistent_rejections_ = 0;
  anchor_t_ns_ = INT64_MIN;
  fade_dt_s_ = 0.0;
  resting_ = false;
}

void EskfFusion::ring_push(const ImuInterval& in) {
  if (ring_count_ == ring_.size()) {
    // Full: the oldest interval goes through the filter (or is dropped before initialisation).
    if (initialised_) {
      advance_horizon_to(ring_at(0).t1_ns);
    } else {
      ring_pop();
    }
  }
  ring_[(ring_head_ + ring_count_) % ring_.size()] = in;
  ++ring_count_;
}

bool EskfFusion::add_imu(const ImuSample& s) {
  ++stats_.imu_samples;
  if (!finite(s.gyr_rad_s) || !finite(s.acc_m_s2) || !plausible_time(s.t_ns) ||
      (has_last_sample_ && s.t_ns <= last_sample_.t_ns)) {
    ++stats_.imu_rejected;
    return false;
  }
  if (has_last_sample_ &&
      ns_to_seconds(s.t_ns - last_sample_.t_ns) > params_.max_imu_gap_s) {
    // Clock jump: nothing before it can be propagated across the gap.
    ++stats_.clock_jumps;
    ring_head_ = ring_count_ = 0;
    restart();
    has_last_sample_ = false;
  }
  if (!has_last_sample_) {
    knock_lowpass_m_s2_ = s.acc_m_s2;
  } else {
    ImuInterval in;
    in.t0_ns = last_sample_.t_ns;
    in.t1_ns = s.t_ns;
    in.gyr_rad_s = 0.5 * (last_sample_.gyr_rad_s + s.gyr_rad_s);
    in.acc_m_s2 = 0.5 * (last_sample_.acc_m_s2 + s.acc_m_s2);
    const double dt_s = ns_to_seconds(in.t1_ns - in.t0_ns);
    knock_lowpass_m_s2_ += std::min(1.0, dt_s / params_.knock_lowpass_tau_s) *
                           (s.acc_m_s2 - knock_lowpass_m_s2_);
    const double excess_m_s2 = (in.acc_m_s2 - knock_lowpass_m_s2_).norm();
    if (excess_m_s2 > params_.knock_threshold_m_s2) {
      in.knock_dv_m_s = excess_m_s2 * dt_s;
      ++stats_.knocks;
    }
    ring_push(in);
    if (initialised_) {
      const double dt_now_s = ns_to_seconds(in.t1_ns - std::max(in.t0_ns, now_.t_ns));
      if (dt_now_s > 0.0) propagate_nominal(now_, in, dt_now_s);
      now_.t_ns = in.t1_ns;
    }
    // Keep at most history_s waiting: a late pose older than that is rejected anyway.
    const int64_t history_ns = seconds_to_ns(params_.history_s);
    while (ring_size() > 1 && ring_at(0).t1_ns < s.t_ns - history_ns) {
      if (initialised_) {
        advance_horizon_to(ring_at(0).t1_ns);
      } else {
        ring_pop();
      }
    }
    // A rest update moved the horizon (through an occlusion): carry it to "now".
    if (horizon_corrected_ && initialised_) repropagate_now();
    horizon_corrected_ = false;
  }
  last_sample_ = s;
  has_last_sample_ = true;
  return true;
}

PoseMeasurement EskfFusion::measurement_of(const CameraPose& pose) const {
  PoseMeasurement z;
  z.q_W_M = pose.q_W_M.normalized();
  z.p_W_M = pose.p_W_M;
  if (pose.has_covariance) {
    z.covariance = 0.5 * (pose.covariance + pose.covariance.transpose());
  } else {
    z.covariance.setZero();
    const double r2 = params_.camera_rotation_sigma_rad * params_.camera_rotation_sigma_rad;
    const double p2 = params_.camera_position_sigma_m * params_.camera_position_sigma_m;
    z.covariance.diagonal() << r2, r2, r2, p2, p2, p2;
    if (params_.adaptive_camera_noise && learnt_noise_count_ >= params_.adaptive_noise_min_poses) {
      z.covariance = learnt_noise_spd_;
    }
  }
  return z;
}

void EskfFusion::initialise(const CameraPose& pose, const PoseMeasurement& z,
                            int64_t t_update_ns, bool keep_biases) {
  flush_covariance();
  const EskfState previous = horizon_;
  const EskfCovariance previous_P = P_;
  horizon_ = EskfState{};
  horizon_.t_ns = t_update_ns;
  horizon_.p_I_M = setup_.T_I_M.translation();
  horizon_.q_I_M = Quaterniond(setup_.T_I_M.rotation()).normalized();
  if (keep_biases) {
    horizon_.gyro_bias_rad_s = previous.gyro_bias_rad_s;
    horizon_.acc_bias_m_s2 = previous.acc_bias_m_s2;
    horizon_.p_I_M = previous.p_I_M;
    horizon_.q_I_M = previous.q_I_M;
    horizon_.acc_scale = previous.acc_scale;
    horizon_.gyro_scale = previous.gyro_scale;
    horizon_.acc_cross_axis = previous.acc_cross_axis;
    horizon_.gyro_cross_axis = previous.gyro_cross_axis;
    horizon_.time_offset_s = previous.time_offset_s;
  }
  horizon_.q_W_I = (z.q_W_M * horizon_.q_I_M.inverse()).normalized();
  horizon_.p_W_I = z.p_W_M - horizon_.q_W_I * horizon_.p_I_M;

  P_.setZero();
  const auto diag3 = [&](int index, double sigma) {
    P_.block<3, 3>(index, index) = Matrix3d::Identity() * sigma * sigma;
  };
  P_.block<3, 3>(I::kTheta, I::kTheta) = z.covariance.topLeftCorner<3, 3>();
  P_.block<3, 3>(I::kP, I::kP) = z.covariance.bottomRightCorner<3, 3>();
  diag3(I::kV, params_.initial_velocity_sigma_m_s);
  if (keep_biases) {
    for (const int index : {I::kBg, I::kBa, I::kLever, I::kRot, I::kAccScale, I::kGyroScale}) {
      P_.block<3, 3>(index, index) = previous_P.block<3, 3>(index, index);
    }
    P_(I::kTd, I::kTd) = previous_P(I::kTd, I::kTd);
    for (const int index : {I::kAccCrossAxis, I::kGyroCrossAxis}) {
      P_.block<6, 6>(index, index) = previous_P.block<6, 6>(index, index);
    }
    if (params_.return_consistent_poses > 0) {
      // The camera is back after the estimate left it: the biases may have drifted with it.
      const auto widen = [&](int index, double sigma) {
        for (int k = index; k < index + 3; ++k) P_(k, k) = std::max(P_(k, k), sigma * sigma);
      };
      widen(I::kBg, params_.initial_gyro_bias_sigma_rad_s);
      widen(I::kBa, params_.initial_acc_bias_sigma_m_s2);
    }
  } else {
    diag3(I::kBg, params_.initial_gyro_bias_sigma_rad_s);
    diag3(I::kBa, params_.initial_acc_bias_sigma_m_s2);
    if (!setup_.lever_arm_known) diag3(I::kLever, params_.initial_lever_arm_sigma_m);
    if (params_.initial_acc_scale_sigma > 0.0) diag3(I::kAccScale, params_.initial_acc_scale_sigma);
    if (params_.initial_gyro_scale_sigma > 0.0) {
      diag3(I::kGyroScale, params_.initial_gyro_scale_sigma);
    }
    const auto diag6 = [&](int index, double sigma) {
      P_.block<6, 6>(index, index) = Matrix6d::Identity() * sigma * sigma;
    };
    if (params_.initial_acc_cross_axis_sigma > 0.0) {
      diag6(I::kAccCrossAxis, params_.initial_acc_cross_axis_sigma);
    }
    if (params_.initial_gyro_cross_axis_sigma > 0.0) {
      diag6(I::kGyroCrossAxis, params_.initial_gyro_cross_axis_sigma);
    }
    if (params_.estimate_extrinsic_rotation) {
      diag3(I::kRot, params_.initial_extrinsic_rotation_sigma_rad);
    }
    if (params_.estimate_time_offset) {
      P_(I::kTd, I::kTd) = params_.initial_time_offset_sigma_s * params_.initial_time_offset_sigma_s;
    }
  }
  initialised_ = true;
  consecutive_rejections_ = 0;
  has_rejected_ = false;
  consistent_rejections_ = 0;
  anchor_t_ns_ = INT64_MIN;
  update_anchor(t_update_ns);
  last_camera_exposure_ns_ = pose.t_exposure_ns;
  ++stats_.reinitialisations;
  // Intervals wholly before the new horizon are history the filter no longer needs.
  while (ring_size() > 0 && ring_at(0).t1_ns <= t_update_ns) ring_pop();
  rest_detector_.reset();
  repropagate_now();
}

void EskfFusion::flush_covariance() {
  if (!covariance_pending_) return;
  covariance_pending_ = false;
  if (!(covariance_dt_s_ > 0.0)) return;
  ImuInterval mean;
  mean.gyr_rad_s = covariance_sum_.gyr_rad_s / covariance_dt_s_;
  mean.acc_m_s2 = covariance_sum_.acc_m_s2 / covariance_dt_s_;
  propagate_covariance(P_, covariance_start_, mean, covariance_dt_s_, params_.noise,
                       !setup_.lever_arm_known, params_.estimate_time_offset);
}

void EskfFusion::advance_horizon_to(int64_t t_ns) {
  while (ring_size() > 0) {
    const ImuInterval& in = ring_at(0);
    const int64_t start = std::max(in.t0_ns, horizon_.t_ns);
    const int64_t end = std::min(in.t1_ns, t_ns);
    if (end > start) {
      const double dt_s = ns_to_seconds(end - start);
      if (!covariance_pending_) {
        covariance_pending_ = true;
        covariance_start_ = horizon_;
        covariance_sum_.gyr_rad_s.setZero();
        covariance_sum_.acc_m_s2.setZero();
        covariance_dt_s_ = 0.0;
      }
      covariance_sum_.gyr_rad_s += in.gyr_rad_s * dt_s;
      covariance_sum_.acc_m_s2 += in.acc_m_s2 * dt_s;
      covariance_dt_s_ += dt_s;
      propagate_nominal(horizon_, in, dt_s);
      horizon_.t_ns = end;
      if (covariance_dt_s_ >= params_.covariance_period_s) flush_covariance();
      if (in.knock_dv_m_s > 0.0) {
        flush_covariance();
        // The part of the interval passed now (the horizon may stop inside it).
        const double dv =
            in.knock_dv_m_s * std::min(1.0, dt_s / ns_to_seconds(in.t1_ns - in.t0_ns));
        P_.block<3, 3>(I::kV, I::kV).diagonal().array() += dv * dv;
      }
      if (params_.rest_updates) rest_update(in, dt_s);
      fade_dt_s_ += dt_s;
      if (fade_dt_s_ >= params_.fade_period_s) {
        flush_covariance();
        enforce_bounds();
        fade(fade_dt_s_);
        fade_dt_s_ = 0.0;
      }
    }
    if (in.t1_ns > t_ns) break;  // the horizon is inside this interval
    ring_pop();
  }
  if (horizon_.t_ns < t_ns) horizon_.t_ns = t_ns;  // beyond the newest sample: hold
}

void EskfFusion::rest_update(const ImuInterval& in, double dt_s) {
  const bool rest = rest_detector_.update(in.gyr_rad_s, in.acc_m_s2, dt_s);
  const bool still = params_.still_updates &&
                     still_detector_.update(corrected_rate(horizon_, in.gyr_rad_s), in.acc_m_s2,
                                            dt_s);
  resting_ = rest || still;
  if (!rest && !still) return;
  if (last_rest_update_ns_ != INT64_MIN &&
      ns_to_seconds(horizon_.t_ns - last_rest_update_ns_) < params_.rest_update_period_s) {
    return;
  }
  last_rest_update_ns_ = horizon_.t_ns;
  horizon_corrected_ = true;
  flush_covariance();
  zero_velocity_update();
  if (!rest) return;  // still: the gyro is quiet but the accelerometer is not (knocks)
  // Zero rate: the low-passed gyro reading is the bias.
  Eigen::Matrix<double, 3, kEskfDim> H = Eigen::Matrix<double, 3, kEskfDim>::Zero();
  H.block<3, 3>(0, I::kBg) = Matrix3d::Identity();
  const Vector3d r = rest_detector_.gyr_mean_rad_s() - horizon_.gyro_bias_rad_s;
  const Matrix3d Rm =
      Matrix3d::Identity() * params_.rest_rate_sigma_rad_s * params_.rest_rate_sigma_rad_s;
  apply_update<3>(horizon_, P_, r, H, Rm, params_.rest_gate_chi2, params_.joseph_form_ratio);
}

void EskfFusion::zero_velocity_update() {
  Eigen::Matrix<double, 3, kEskfDim> H = Eigen::Matrix<double, 3, kEskfDim>::Zero();
  H.block<3, 3>(0, I::kV) = Matrix3d::Identity();
  const Vector3d r = -horizon_.v_W_I;
  const Matrix3d Rm =
      Matrix3d::Identity() * params_.rest_velocity_sigma_m_s * params_.rest_velocity_sigma_m_s;
  apply_update<3>(horizon_, P_, r, H, Rm, params_.rest_gate_chi2, params_.joseph_form_ratio);
}

void EskfFusion::repropagate_now() {
  horizon_corrected_ = false;
  now_ = horizon_;
  for (size_t k = 0; k < ring_size(); ++k) {
    const ImuInterval& in = ring_at(k);
    const int64_t start = std::max(in.t0_ns, now_.t_ns);
    if (in.t1_ns > start) {
      propagate_nominal(now_, in, ns_to_seconds(in.t1_ns - start));
      now_.t_ns = in.t1_ns;
    }
  }
}

Vector3d EskfFusion::rate_at_horizon() const {
  // The interval the horizon sits in (or just ended), else the newest sample.
  const Vector3d gyr = ring_size() > 0 ? ring_at(0).gyr_rad_s : last_sample_.gyr_rad_s;
  return corrected_rate(horizon_, gyr);
}

bool EskfFusion::add_camera(const CameraPose& pose) {
  ++stats_.camera_poses;
  const double qn = pose.q_W_M.coeffs().norm();
  if (!plausible_time(pose.t_exposure_ns) || !pose.p_W_M.allFinite() || !pose.q_W_M.coeffs().allFinite() || std::abs(qn - 1.0) > 1e-3 ||
      (pose.has_covariance &&
       (!pose.covariance.allFinite() ||
        Eigen::LDLT<Matrix6d>(0.5 * (pose.covariance + pose.covariance.transpose())).info() !=
            Eigen::Success ||
        !(pose.covariance.diagonal().array() > 0.0).all()))) {
    ++stats_.camera_rejected_invalid;
    return false;
  }
  if (!has_last_sample_) {
    ++stats_.camera_rejected_future;
    return false;
  }
  const PoseMeasurement z = measurement_of(pose);
  const double t_d = initialised_ ? horizon_.time_offset_s : 0.0;
  if (pose.t_exposure_ns > last_sample_.t_ns) {
    ++stats_.camera_rejected_future;
    return false;
  }
  // A pose exposed at the newest sample with the IMU running late (t_d > 0) belongs a little
  // after it: applied at the newest sample, against the state extrapolated over the rest of
  // t_d (below) — what the Jacobian's t_d column assumes. Compared with the newest sample's
  // state as it is, a positive t_d would leave the residual unchanged while the Jacobian
  // claims it does not: t_d drifts positive unopposed (to +14 ms for poses handed over at their
  // exposure) and pose()'s extrapolation by t_d turns it into |ω| t_d of output error.
  const int64_t t_update_ns =
      std::min(pose.t_exposure_ns + seconds_to_ns(t_d), last_sample_.t_ns);
  if (!initialised_) {
    // The history must reach back to the exposure, so "now" can be propagated from it.
    if (ring_size() == 0 || ring_at(0).t0_ns > t_update_ns) {
      ++stats_.camera_rejected_old;
      return false;
    }
    initialise(pose, z, t_update_ns, false);
    ++stats_.camera_applied;
    return true;
  }
  if (t_update_ns < horizon_.t_ns) {
    ++stats_.camera_rejected_old;
    return false;
  }
  advance_horizon_to(t_update_ns);
  flush_covariance();
  // The part of the pose's IMU time t_e + t_d beyond the newest sample (≥ 0; 0 unless clipped).
  const double ahead_s =
      ns_to_seconds(pose.t_exposure_ns - t_update_ns) + t_d;
  const auto residual = [&]() {
    const Vector3d w_I = rate_at_horizon();
    PoseResidual res = pose_residual(horizon_, z, w_I);
    if (ahead_s > 0.0) {
      // Constant rates over the few ms ahead: H (at the horizon) is unchanged to first order.
      EskfState ahead = horizon_;
      extrapolate(ahead.q_W_I, ahead.p_W_I, ahead.v_W_I, w_I, ahead_s);
      res.r = pose_residual(ahead, z, w_I).r;
    }
    return res;
  };
  const PoseResidual prior = residual();
  const Matrix6d HPHt = prior.H * P_ * prior.H.transpose();
  UpdateOutcome outcome = apply_update<6>(horizon_, P_, prior.r, prior.H, z.covariance,
                                          params_.gate_chi2, params_.joseph_form_ratio);
  bool reanchored = false;
  if (!outcome.applied) {
    const Eigen::Matrix3d S_rot = HPHt.topLeftCorner<3, 3>() + z.covariance.topLeftCorner<3, 3>();
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(S_rot);
    const Vector3d r_rot = prior.r.head<3>();
    const double d2_rot = ldlt.info() == Eigen::Success ? r_rot.dot(ldlt.solve(r_rot)) : INFINITY;
    if (std::isfinite(d2_rot) && d2_rot <= params_.rotation_gate_chi2) {
      const Eigen::Array3d r_p = prior.r.tail<3>().array();
      const double t_v = params_.reanchor_velocity_time_s;
      P_.block<3, 3>(I::kP, I::kP).diagonal().array() += r_p.square();
      P_.block<3, 3>(I::kV, I::kV).diagonal().array() += (r_p / t_v).square();
      const PoseResidual again = residual();
      outcome = apply_update<6>(horizon_, P_, again.r, again.H, z.covariance, 0.0,
                                params_.joseph_form_ratio);
      reanchored = outcome.applied;
      if (reanchored) ++stats_.camera_position_resets;
    }
  }
  if (!outcome.applied) {
    ++stats_.camera_rejected_gate;
    const bool back = camera_is_back(z);
    if (++consecutive_rejections_ >= params_.reinit_after_rejections || back) {
      if (back) ++stats_.camera_returns;
      initialise(pose, z, horizon_.t_ns, true);
      return true;
    }
    repropagate_now();
    return false;
  }
  if (!reanchored && !pose.has_covariance) learn_camera_noise(prior);
  consecutive_rejections_ = 0;
  has_rejected_ = false;
  consistent_rejections_ = 0;
  update_anchor(horizon_.t_ns);
  enforce_bounds();
  horizon_.time_offset_s =
      std::clamp(horizon_.time_offset_s, -params_.max_time_offset_s, params_.max_time_offset_s);
  last_camera_exposure_ns_ = pose.t_exposure_ns;
  ++stats_.camera_applied;
  repropagate_now();
  return true;
}

void EskfFusion::learn_camera_noise(const PoseResidual& prior) {
  if (!params_.adaptive_camera_noise) return;
  ++learnt_noise_count_;
  const double alpha =
      1.0 / static_cast<double>(std::min(learnt_noise_count_, params_.adaptive_noise_window));
  const Matrix6d sample = prior.r * prior.r.transpose();
  learnt_noise_ = (1.0 - alpha) * learnt_noise_ + alpha * 0.5 * (sample + sample.transpose());
  if (learnt_noise_count_ < params_.adaptive_noise_min_poses) return;
  // Project onto the SPD matrices within the floor and ceiling (per block).
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(learnt_noise_);
  if (eig.info() != Eigen::Success) return;
  Eigen::Matrix<double, 6, 1> lambda = eig.eigenvalues();
  const double lo = std::min(params_.adaptive_rotation_sigma_floor_rad,
                             params_.adaptive_position_sigma_floor_m);
  const double hi = std::max(params_.adaptive_rotation_sigma_ceiling_rad,
                             params_.adaptive_position_sigma_ceiling_m);
  lambda = lambda.cwiseMax(lo * lo).cwiseMin(hi * hi);
  Matrix6d spd = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
  // Per-block floors: a rotation variance is never below its floor, a position one likewise.
  for (int k = 0; k < 3; ++k) {
    const double fr = params_.adaptive_rotation_sigma_floor_rad;
    const double fp = params_.adaptive_position_sigma_floor_m;
    spd(k, k) = std::clamp(spd(k, k), fr * fr,
                           params_.adaptive_rotation_sigma_ceiling_rad *
                               params_.adaptive_rotation_sigma_ceiling_rad);
    spd(3 + k, 3 + k) = std::clamp(spd(3 + k, 3 + k), fp * fp,
                                   params_.adaptive_position_sigma_ceiling_m *
                                       params_.adaptive_position_sigma_ceiling_m);
  }
  if (Eigen::LDLT<Matrix6d>(spd).info() == Eigen::Success) learnt_noise_spd_ = spd;
}

double EskfFusion::horizon_position_sigma_m() const {
  return std::sqrt(std::max(0.0, P_.block<3, 3>(I::kP, I::kP).diagonal().maxCoeff()));
}

void EskfFusion::reset_block(int index, double sigma) {
  P_.middleRows<3>(index).setZero();
  P_.middleCols<3>(index).setZero();
  P_.block<3, 3>(index, index) = Matrix3d::Identity() * sigma * sigma;
}

void EskfFusion::enforce_bounds() {
  // `>` (not `!(<=)`): infinite bounds (legacy_params) never reset, whatever the state.
  bool reset = false;
  if (horizon_.gyro_bias_rad_s.norm() > params_.max_gyro_bias_rad_s) {
    horizon_.gyro_bias_rad_s.setZero();
    reset_block(I::kBg, params_.initial_gyro_bias_sigma_rad_s);
    reset = true;
  }
  if (horizon_.acc_bias_m_s2.norm() > params_.max_acc_bias_m_s2) {
    horizon_.acc_bias_m_s2.setZero();
    reset_block(I::kBa, params_.initial_acc_bias_sigma_m_s2);
    reset = true;
  }
  if (horizon_.v_W_I.norm() > params_.max_velocity_m_s) {
    horizon_.v_W_I.setZero();
    reset_block(I::kV, params_.fade_velocity_sigma_m_s);
    reset = true;
  }
  if (reset) {
    ++stats_.bound_resets;
    horizon_corrected_ = true;
  }
}

void EskfFusion::update_anchor(int64_t t_ns) {
  if (anchor_t_ns_ == INT64_MIN || !(params_.anchor_time_s > 0.0)) {
    anchor_p_W_I_ = horizon_.p_W_I;
  } else {
    const double weight_s =
        std::clamp(ns_to_seconds(t_ns - anchor_t_ns_), 0.0, params_.anchor_max_frame_weight_s);
    const double alpha = 1.0 - std::exp(-weight_s / params_.anchor_time_s);
    anchor_p_W_I_ += alpha * (horizon_.p_W_I - anchor_p_W_I_);
  }
  anchor_t_ns_ = t_ns;
}

void EskfFusion::fade(double dt_s) {
  if (!params_.outage_fade || resting_) return;
  const bool position_lost = horizon_position_sigma_m() > params_.fade_position_sigma_m;
  const double velocity_sigma_m_s =
      std::sqrt(std::max(0.0, P_.block<3, 3>(I::kV, I::kV).diagonal().maxCoeff()));
  const bool velocity_lost = velocity_sigma_m_s > params_.fade_velocity_sigma_threshold_m_s;
  if (!position_lost && !velocity_lost) return;
  // x ← D x + (I − D) c on v and p (header comment), P ← D P Dᵀ + Q. A fresh position fix with
  // an unknown velocity (single frames after an outage) fades the velocity only.
  const double a_v = std::exp(-dt_s / params_.fade_velocity_time_s);
  const double a_p = position_lost ? std::exp(-dt_s / params_.fade_position_time_s) : 1.0;
  horizon_.v_W_I *= a_v;
  horizon_.p_W_I = anchor_p_W_I_ + a_p * (horizon_.p_W_I - anchor_p_W_I_);
  P_.middleRows<3>(I::kV) *= a_v;
  P_.middleCols<3>(I::kV) *= a_v;
  P_.middleRows<3>(I::kP) *= a_p;
  P_.middleCols<3>(I::kP) *= a_p;
  const double sv = params_.fade_velocity_sigma_m_s, sr = params_.fade_reach_m;
  P_.block<3, 3>(I::kV, I::kV).diagonal().array() += (1.0 - a_v * a_v) * sv * sv;
  P_.block<3, 3>(I::kP, I::kP).diagonal().array() += (1.0 - a_p * a_p) * sr * sr;
  horizon_corrected_ = true;
}

bool EskfFusion::camera_is_back(const PoseMeasurement& z) {
  if (params_.return_consistent_poses <= 0) return false;
  const Quaterniond q_estimate = (horizon_.q_W_I * horizon_.q_I_M).normalized();
  const Matrix3d rotation_cov = z.covariance.topLeftCorner<3, 3>();
  bool consistent = false;
  if (has_rejected_) {
    // The body-frame rotations between the two poses, the camera's and the estimate's: an
    // error of the estimate (constant over the interval) cancels; the camera's noise is
    // rotated into W by the newer pose, where its covariance is expressed.
    const Quaterniond step_camera = rejected_q_camera_.conjugate() * z.q_W_M;
    const Quaterniond step_estimate = rejected_q_estimate_.conjugate() * q_estimate;
    const Vector3d r =
        z.q_W_M.normalized() * quaternion_log(step_estimate.conjugate() * step_camera);
    const Eigen::LDLT<Matrix3d> ldlt(rotation_cov + rejected_rotation_cov_);
    const double d2 = ldlt.info() == Eigen::Success ? r.dot(ldlt.solve(r)) : INFINITY;
    const double dt_s = ns_to_seconds(horizon_.t_ns - rejected_t_ns_);
    const double position_noise_m =
        params_.return_position_sigmas *
        std::sqrt(2.0 * z.covariance.bottomRightCorner<3, 3>().diagonal().maxCoeff());
    const double reach_m =
        (dt_s > 0.0 ? params_.max_velocity_m_s * dt_s : 0.0) + position_noise_m;
    consistent = std::isfinite(d2) && d2 <= params_.rotation_gate_chi2 &&
                 (z.p_W_M - rejected_p_camera_).norm() <= reach_m;
  }
  consistent_rejections_ = consistent ? consistent_rejections_ + 1 : 1;
  has_rejected_ = true;
  rejected_t_ns_ = horizon_.t_ns;
  rejected_q_camera_ = z.q_W_M.normalized();
  rejected_q_estimate_ = q_estimate;
  rejected_p_camera_ = z.p_W_M;
  rejected_rotation_cov_ = rotation_cov;
  const int needed = horizon_position_sigma_m() > params_.position_valid_sigma_m
                         ? params_.return_consistent_poses_lost
                         : params_.return_consistent_poses;
  return consistent_rejections_ >= needed;
}

FusedPose EskfFusion::pose() const {
  FusedPose out;
  if (!initialised_ || !has_last_sample_) return out;
  out.valid = true;
  out.t_ns = now_.t_ns;
  // The IMU lags the camera's time base by t_d: the state at IMU time t + t_d is the body at t.
  const Vector3d w_I = corrected_rate(now_, last_sample_.gyr_rad_s);
  Quaterniond q_W_I = now_.q_W_I;
  Vector3d p_W_I = now_.p_W_I;
  extrapolate(q_W_I, p_W_I, now_.v_W_I, w_I, now_.time_offset_s);
  const Quaterniond& q_I_M = now_.q_I_M;
  out.q_W_M = (q_W_I * q_I_M).normalized();
  out.p_W_M = p_W_I + q_W_I * now_.p_I_M;
  out.v_W_M = now_.v_W_I + q_W_I * w_I.cross(now_.p_I_M);
  out.w_M_rad_s = q_I_M.inverse() * w_I;
  out.position_sigma_m = std::sqrt(P_.block<3, 3>(I::kP, I::kP).diagonal().maxCoeff());
  out.position_valid = out.position_sigma_m <= params_.position_valid_sigma_m;
  out.orientation_sigma_rad = std::sqrt(P_.block<3, 3>(I::kTheta, I::kTheta).diagonal().maxCoeff());
  out.last_camera_exposure_ns = last_camera_exposure_ns_;
  return out;
}

FusedPose EskfFusion::predict(int64_t t_ns) const {
  FusedPose out = pose();
  if (!out.valid) return out;
  // In double: a caller's far-off time must not overflow the int64 difference.
  const double dt_s = ns_to_seconds(t_ns) - ns_to_seconds(out.t_ns);
  const Vector3d w_W = out.q_W_M * out.w_M_rad_s;
  out.q_W_M = (quaternion_exp(w_W * dt_s) * out.q_W_M).normalized();
  out.p_W_M += out.v_W_M * dt_s;
  out.t_ns = t_ns;
  return out;
}

}  // namespace cubexr::fusion

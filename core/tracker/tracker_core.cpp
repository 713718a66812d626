#include "core/tracker/tracker_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <utility>

#include "core/force/force_calibration_file.hpp"
#include "core/force/fsr_divider.hpp"
#include "core/protocol/core_log.hpp"
#include "core/protocol/host_clock.hpp"

namespace cubexr::tracker {

namespace {

bool link_gone(protocol::LinkState link) {
  return link == protocol::LinkState::kLost || link == protocol::LinkState::kStopped ||
         link == protocol::LinkState::kTerminated || link == protocol::LinkState::kRejected;
}

// The rotation about W's z that takes `q_E_B`'s heading onto `q_W_B`'s (both z-up frames).
std::optional<Eigen::Quaterniond> yaw_offset(const Eigen::Quaterniond& q_W_B,
                                             const Eigen::Quaterniond& q_E_B) {
  const Eigen::Quaterniond q_W_E = q_W_B * q_E_B.conjugate();
  const Eigen::Vector3d x = q_W_E * Eigen::Vector3d::UnitX();
  if (std::hypot(x.x(), x.y()) < 0.5) return std::nullopt;  // frames far from both z-up
  return Eigen::Quaterniond(Eigen::AngleAxisd(std::atan2(x.y(), x.x()), Eigen::Vector3d::UnitZ()));
}

}  // namespace

TrackerCore::TrackerCore(const TrackerParams& params, const vision::CubeModel& model,
                         std::optional<imu::ImuCalibration> calibration)
    : params_(params),
      q_I_B_(Eigen::Quaterniond(model.T_B_I.rotation()).conjugate().normalized()),
      R_B_I_(model.T_B_I.rotation()),
      rest_(params.rest),
      acceleration_(params.extrapolation, model.T_B_I.rotation(), model.T_B_I.translation()),
      alignment_(model.T_B_I, params.alignment),
      grip_(params.grip) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("Tracker params: ") + what);
  };
  require(params_.tracking_timeout_s > 0.0, "tracking_timeout_s must be > 0");
  require(params_.inertial_limit_s >= params_.tracking_timeout_s,
          "inertial_limit_s must be >= tracking_timeout_s");
  require(params_.max_imu_gap_s > 0.0, "max_imu_gap_s must be > 0");
  require(params_.rest_gyro_bias_delay_s >= 0.0 && params_.rest_gyro_bias_delay_s <= 0.7,
          "rest_gyro_bias_delay_s must be in [0, 0.7] (the candidate ring spans 0.8 s)");
  fusion::FusionSetup fusion_setup;
  fusion_setup.T_I_M = model.T_B_I.inverse();  // M = the cube body B
  fusion_setup.lever_arm_known = true;
  fusion_ = fusion::make_pose_fusion(params_.fusion_mode, fusion_setup);
  attitude_ = imu::make_attitude_filter(params_.attitude_filter, false);
  if (calibration) {
    explicit_calibration_ = std::move(calibration);
    apply_calibration(*explicit_calibration_, "the tracker setup's calibration");
  }
  stats_.fusion = fusion_->stats();
}

void TrackerCore::set_device(const protocol::DeviceInfo& info) {
  stats_.device_known = true;
  grip_.set_divider(force::divider_params_from_hello(info.hello.supply_mv, info.hello.divider_ohm));
  if (explicit_calibration_) {
    apply_calibration(*explicit_calibration_, "the tracker setup's calibration");
    return;
  }
  if (!params_.load_device_calibration || info.id.empty()) return;
  std::filesystem::path path;
  try {
    path = imu::calibration_file_path(info.id);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      core_log().info("tracker: no calibration file for device {} ({}): samples used as delivered",
                      info.id, path.string());
      return;
    }
    apply_calibration(imu::load_calibration(path), path.string());
  } catch (const std::exception& e) {
    stats_.calibration_failed = true;
    core_log().error("tracker: calibration of device {} not applied: {}", info.id, e.what());
  }
}

void TrackerCore::apply_calibration(const imu::ImuCalibration& calibration,
                                    const std::string& source) {
  try {
    const force::ForceCalibration force_calibration =
        force::force_calibration_of(calibration, source);
    for (int c = 0; c < force::kForceChannels; ++c) {
      const auto& channel = force_calibration.channels[static_cast<size_t>(c)];
      if (channel) grip_.set_calibration(c, channel->params);
    }
  } catch (const std::exception& e) {
    stats_.calibration_failed = true;
    core_log().error("tracker: force calibration from {} not applied: {}", source, e.what());
  }
  calibration_ = calibration;
  stats_.calibration_applied = calibration.has_gyro || calibration.has_accel || calibration.has_mag;
}

void TrackerCore::add_imu(protocol::ImuSample sample) {
  if (calibration_) calibration_->apply(sample);
  ++stats_.imu_samples;
  if (sample.saturated) ++stats_.imu_saturated;
  const Eigen::Vector3d gyr(sample.gyr_rad_s[0], sample.gyr_rad_s[1], sample.gyr_rad_s[2]);
  const Eigen::Vector3d acc(sample.acc_m_s2[0], sample.acc_m_s2[1], sample.acc_m_s2[2]);
  if (have_imu_) {
    const double dt_s = static_cast<double>(sample.host_time_ns - last_imu_ns_) * 1e-9;
    if (dt_s > params_.max_imu_gap_s) {
      // The old attitude and rest state describe a device that may have moved or rebooted.
      ++stats_.imu_gaps;
      attitude_->reset();
      rest_.reset();
      attitude_updates_ = 0;
      // The restarted filter's heading starts anew: an offset to the old one means nothing.
      heading_reference_ = HeadingReference::kNone;
      acceleration_.reset();
    } else if (dt_s > 0.0) {
      if (rest_.update(gyr, acc, dt_s) && params_.rest_gyro_bias) {
        update_rest_gyro_bias(sample.host_time_ns);
      } else {
        bias_candidates_ = 0;  // the rest ended: its latest means may hold the motion's onset
      }
      if (attitude_->update_imu(gyr - rest_gyro_bias_, acc, dt_s) == imu::UpdateResult::kApplied) {
        ++attitude_updates_;
        if (heading_reference_ == HeadingReference::kNone) take_start_heading();
      }
    }
  }
  fusion::ImuSample f;
  f.t_ns = sample.host_time_ns;
  f.gyr_rad_s = gyr;
  f.acc_m_s2 = acc;
  f.has_mag = sample.mag_valid;
  if (sample.mag_valid)
    f.mag_uT = Eigen::Vector3d(sample.mag_uT[0], sample.mag_uT[1], sample.mag_uT[2]);
  fusion_->add_imu(f);
  acceleration_.add(sample.host_time_ns, gyr, acc);
  if (!have_imu_ || sample.host_time_ns > last_imu_ns_) last_imu_ns_ = sample.host_time_ns;
  last_gyr_ = gyr;
  have_imu_ = true;
}

void TrackerCore::take_start_heading() {
  // The filter's own heading is the IMU chip's at its first sample; the cube's is wanted.
  const Eigen::Quaterniond q_E_B = (attitude_->q_E_I() * q_I_B_).normalized();
  q_W_E_ = heading_about_z(q_E_B).conjugate();
  heading_reference_ = HeadingReference::kStart;
}

void TrackerCore::add_force(const protocol::ForceSample& sample) {
  ++stats_.force_samples;
  if (grip_.update(sample) == force::GripForce::Update::kRejected) ++stats_.force_rejected;
  last_force_ns_ = std::max(last_force_ns_, sample.host_time_ns);
}

void TrackerCore::update_rest_gyro_bias(int64_t t_ns) {
  // Means are kept every kBiasCandidatePeriod; the one committed is the newest at least
  // rest_gyro_bias_delay_s old, so a slow start of motion that the detector has not yet seen
  // (its mean is the rate low-passed over 0.2 s) never becomes the bias.
  const int64_t period_ns = protocol::seconds_to_ns(kBiasCandidatePeriodS);
  if (bias_candidates_ == 0 ||
      t_ns - bias_candidate_t_[(bias_candidate_head_ + bias_candidates_ - 1) % kBiasCandidates] >=
          period_ns) {
    if (bias_candidates_ == kBiasCandidates) {
      bias_candidate_head_ = (bias_candidate_head_ + 1) % kBiasCandidates;
      --bias_candidates_;
    }
    const size_t slot = (bias_candidate_head_ + bias_candidates_) % kBiasCandidates;
    bias_candidate_t_[slot] = t_ns;
    bias_candidate_[slot] = rest_.gyr_mean_rad_s();
    ++bias_candidates_;
  }
  const int64_t delay_ns = protocol::seconds_to_ns(params_.rest_gyro_bias_delay_s);
  while (bias_candidates_ > 0 && t_ns - bias_candidate_t_[bias_candidate_head_] >= delay_ns) {
    rest_gyro_bias_ = bias_candidate_[bias_candidate_head_];
    bias_candidate_head_ = (bias_candidate_head_ + 1) % kBiasCandidates;
    --bias_candidates_;
  }
}

void TrackerCore::add_observation(const CameraObservation& observation) {
  ++stats_.camera_observations;
  if (!observation.ok) return;
  if (!aligned_) {
    offer_to_alignment(observation);
    if (!aligned_) return;
  }
  // T_W_B = T_W_C T_C_B; the covariance's rotation and position blocks both turn by R_W_C.
  fusion::CameraPose pose;
  pose.t_exposure_ns = observation.t_exposure_ns;
  pose.t_arrival_ns = observation.t_arrival_ns;
  const Eigen::Matrix3d R_W_C = T_W_C_.rotation();
  pose.q_W_M = (Eigen::Quaterniond(R_W_C) * observation.q_C_B).normalized();
  pose.p_W_M = T_W_C_ * observation.p_C_B;
  pose.has_covariance = observation.has_covariance;
  if (observation.has_covariance) {
    fusion::Matrix6d J = fusion::Matrix6d::Zero();
    J.topLeftCorner<3, 3>() = R_W_C;
    J.bottomRightCorner<3, 3>() = R_W_C;
    pose.covariance = J * observation.covariance * J.transpose();
  }
  if (pending_count_ == kPendingCapacity) {  // the IMU stalled: the oldest pose is the least use
    pending_head_ = (pending_head_ + 1) % kPendingCapacity;
    --pending_count_;
    ++stats_.camera_pending_dropped;
  }
  pending_[(pending_head_ + pending_count_) % kPendingCapacity] = pose;
  ++pending_count_;
}

void TrackerCore::offer_to_alignment(const CameraObservation& observation) {
  if (!rest_.is_rest()) {
    // A rest that ended before enough frames: start again at the next one.
    if (alignment_.frames() > 0) alignment_.reset();
    return;
  }
  ++stats_.alignment_frames;
  switch (alignment_.add(observation.q_C_B, rest_.acc_mean_m_s2())) {
    case fusion::AlignmentUpdate::kRestarted:
      ++stats_.alignment_restarts;
      break;
    case fusion::AlignmentUpdate::kRejectedGravity:
    case fusion::AlignmentUpdate::kRejectedInvalid:
      ++stats_.alignment_rejected;
      break;
    default:
      break;
  }
  if (alignment_.ready()) {
    aligned_ = true;
    T_C_W_ = alignment_.T_C_W();
    T_W_C_ = T_C_W_.inverse();
    stats_.world_aligned = true;
    const Eigen::Vector3d up = alignment_.up_C();
    core_log().info("tracker: world aligned from {} frames at rest (up in C: {:.4f} {:.4f} {:.4f})",
                    alignment_.frames(), up.x(), up.y(), up.z());
  }
}

int TrackerCore::apply_pending() {
  int given = 0;
  // A pose is given once the IMU has reached its exposure (PoseFusion rejects future poses).
  while (pending_count_ > 0 && have_imu_) {
    const fusion::CameraPose& pose = pending_[pending_head_];
    if (pose.t_exposure_ns > last_imu_ns_) break;
    ++stats_.camera_to_fusion;
    ++given;
    if (fusion_->add_camera(pose)) ++stats_.camera_applied;
    pending_head_ = (pending_head_ + 1) % kPendingCapacity;
    --pending_count_;
  }
  return given;
}

PoseSnapshot TrackerCore::snapshot(protocol::LinkState link) {
  PoseSnapshot s;
  s.sequence = ++sequence_;
  s.t_ns = last_imu_ns_;
  s.world_aligned = aligned_;
  if (aligned_) s.set_T_C_W(T_C_W_);

  const force::GripForceOutput& g = grip_.evaluate(std::max(last_imu_ns_, last_force_ns_));
  s.squeeze = g.squeeze;
  s.force_above_click = g.force_above_click;
  s.click = g.click;
  s.force_stale = g.stale;
  s.channel_force_n = g.channel_force_n;
  s.grip_force_n = g.grip_force_n;
  s.force_time_ns = g.time_ns;

  const bool streaming = link == protocol::LinkState::kStreaming;
  const Eigen::Quaterniond q_E_B = (attitude_->q_E_I() * q_I_B_).normalized();
  const fusion::FusedPose fused = fusion_->pose();
  TrackingState state = TrackingState::kSearching;
  if (fused.valid) {
    s.set_q_W_B(fused.q_W_M);
    s.set_p_W_B(fused.p_W_M);
    s.set_v_W_B(fused.v_W_M);
    s.set_w_B(fused.w_M_rad_s);
    if (params_.extrapolation.enabled) {
      s.set_a_W_B(acceleration_.linear_acceleration_W(fused.q_W_M));
      s.set_alpha_B(acceleration_.angular_acceleration_B());
      s.acceleration_persistence_s = params_.extrapolation.acceleration_persistence_s;
      s.angular_acceleration_persistence_s =
          params_.extrapolation.angular_acceleration_persistence_s;
    }
    s.position_sigma_m = fused.position_sigma_m;
    s.orientation_sigma_rad = fused.orientation_sigma_rad;
    s.last_camera_exposure_ns = fused.last_camera_exposure_ns;
    s.heading_from_camera = true;
    // Position tracked/valid: a recent camera fix, and the fusion's own error bound within its
    // limit (FusedPose::position_valid: a long outage, or a state that ran away and waits for
    // the camera's return, has no position worth showing however recent the last fix).
    if (fused.last_camera_exposure_ns != INT64_MIN && fused.position_valid) {
      const double age_s = static_cast<double>(fused.t_ns - fused.last_camera_exposure_ns) * 1e-9;
      if (age_s <= params_.tracking_timeout_s) {
        state = TrackingState::kTracking;
      } else if (age_s <= params_.inertial_limit_s) {
        state = TrackingState::kInertialOnly;
      }
    }
    if (attitude_updates_ > 0) {
      if (const auto offset = yaw_offset(fused.q_W_M, q_E_B)) {
        q_W_E_ = *offset;
        heading_reference_ = HeadingReference::kCamera;
      }
    }
  } else {
    // IMU-only: gravity from the attitude filter, the heading of the last fused estimate, else
    // the start's (q_W_E_ is set at every first attitude, before which nothing is valid).
    s.set_q_W_B((q_W_E_ * q_E_B).normalized());
    s.heading_from_camera = heading_reference_ == HeadingReference::kCamera;
    s.set_w_B(R_B_I_ * (last_gyr_ - rest_gyro_bias_ - attitude_->gyro_bias_rad_s()));
  }
  if (link_gone(link)) state = TrackingState::kLost;
  s.state = state;
  const bool orientation =
      streaming && have_imu_ && attitude_updates_ > 0 && state != TrackingState::kLost;
  s.orientation_valid = orientation;
  s.orientation_tracked = orientation;
  s.position_valid = state == TrackingState::kTracking || state == TrackingState::kInertialOnly;
  s.position_tracked = state == TrackingState::kTracking;

  if (state != last_state_) {
    if (state == TrackingState::kLost) ++stats_.times_lost;
    if (last_state_ == TrackingState::kTracking && state == TrackingState::kInertialOnly) {
      ++stats_.occlusions;
    }
    if (state == TrackingState::kTracking && ever_tracked_) ++stats_.reacquisitions;
    if (state == TrackingState::kTracking) ever_tracked_ = true;
    core_log().debug("tracker: {} -> {}", to_string(last_state_), to_string(state));
  }
  last_state_ = state;
  stats_.state = state;
  stats_.link = link;
  ++stats_.snapshots;
  return s;
}

const TrackerStats& TrackerCore::stats() {
  stats_.fusion = fusion_->stats();
  return stats_;
}

}  // namespace cubexr::tracker

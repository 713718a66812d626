#include "tools/studio/studio_state.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/plot/colour.hpp"

namespace cubexr::tools::studio {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d vec(const double (&v)[3]) {
  return {v[0], v[1], v[2]};
}

double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return kRadToDeg * a.angularDistance(b);
}

// The angle between two directions, deg.
double direction_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return kRadToDeg * std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

const char* mode_name(Mode mode) {
  switch (mode) {
    case Mode::kMarker:
      return "marker";
    case Mode::kImu:
      return "imu";
    case Mode::kFused:
      return "fused";
    case Mode::kGrip:
      return "grip";
  }
  return "?";
}

std::optional<Mode> parse_mode(const std::string& name) {
  for (Mode m : {Mode::kMarker, Mode::kImu, Mode::kFused, Mode::kGrip}) {
    if (name == mode_name(m)) return m;
  }
  return std::nullopt;
}

Eigen::Vector3d roll_pitch_yaw_deg(const Eigen::Quaterniond& q_in) {
  const Eigen::Quaterniond q = q_in.normalized();
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  const double roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double pitch = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
  const double yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return kRadToDeg * Eigen::Vector3d(roll, pitch, yaw);
}

StudioState::StudioState(vision::CubeModel model, const StudioStateParams& params)
    : model_(std::move(model)),
      params_(params),
      filter_(imu::make_attitude_filter(params.attitude_filter, false)),
      marker_p_C_(params.window_s),
      marker_rpy_(params.window_s),
      truth_p_C_(params.window_s),
      truth_rpy_C_(params.window_s),
      marker_rates_(params.window_s),
      marker_error_(params.window_s),
      imu_rpy_(params.window_s),
      truth_rpy_W_(params.window_s),
      gyro_dps_(params.window_s),
      imu_rates_(params.window_s),
      fused_p_W_(params.window_s),
      fused_rpy_W_(params.window_s),
      fused_truth_p_W_(params.window_s),
      fused_truth_rpy_W_(params.window_s),
      fused_quality_(params.window_s),
      fused_error_(params.window_s),
      force_n_(params.window_s),
      truth_force_n_(params.window_s),
      grip_(params.window_s) {}

void StudioState::update(StudioFeed& feed, RawSink* raw) {
  if (!device_checked_) {
    protocol::DeviceInfo info;
    std::optional<imu::ImuCalibration> calibration;
    if (feed.device(info, calibration)) {
      calibration_ = calibration;
      device_checked_ = true;
    }
  }
  protocol::ImuSample imu;
  while (feed.pop_imu(imu)) {
    if (raw != nullptr) raw->imu(imu);
    add_imu(imu);
  }
  tracker::CameraObservation observation;
  while (feed.pop_observation(observation)) add_observation(observation);
  tracker::PoseSnapshot snapshot;
  while (feed.pop_snapshot(snapshot)) add_snapshot(snapshot);
  protocol::ForceSample force;
  // The grip is plotted from the snapshots (calibrated, summed); the raw volts only calibrate.
  while (feed.pop_force(force)) {
    if (raw != nullptr) raw->force(force);
  }
  update_rates();
}

void StudioState::add_imu(const protocol::ImuSample& raw) {
  protocol::ImuSample s = raw;
  if (calibration_) calibration_->apply(s);  // what the tracker's fusion gets
  if (t0_ns_ == 0) t0_ns_ = s.host_time_ns;
  latest_ns_ = std::max(latest_ns_, s.host_time_ns);
  ++imu_samples_;
  ++window_samples_;
  if (window_start_ns_ == 0) window_start_ns_ = s.host_time_ns;
  // Loss from the device clock: a step of n nominal periods means n - 1 samples missed. The
  // nominal period is the smallest step seen (the rate is fixed; lost samples only lengthen it).
  if (last_device_us_ != 0) {
    const int64_t step_us = s.device_time_us - last_device_us_;
    if (step_us > 0 && (nominal_period_us_ == 0 || step_us < nominal_period_us_)) {
      nominal_period_us_ = step_us;
    }
    if (nominal_period_us_ > 0 && step_us > nominal_period_us_ * 3 / 2) {
      window_missing_ += static_cast<uint64_t>(
          std::llround(static_cast<double>(step_us) / static_cast<double>(nominal_period_us_)) - 1);
    }
  }
  last_device_us_ = s.device_time_us;

  const double dt =
      last_imu_ns_ == 0 ? 0.0 : 1e-9 * static_cast<double>(s.host_time_ns - last_imu_ns_);
  last_imu_ns_ = s.host_time_ns;
  const Eigen::Vector3d gyr = vec(s.gyr_rad_s);
  const Eigen::Vector3d acc = vec(s.acc_m_s2);
  if (dt > 0.0 && filter_->update_imu(gyr, acc, dt) == imu::UpdateResult::kApplied) {
    imu_has_attitude_ = true;
    q_E_I_ = filter_->q_E_I();
  }
  const double t = seconds(s.host_time_ns);
  gyro_dps_.add(t, {kRadToDeg * gyr.x(), kRadToDeg * gyr.y(), kRadToDeg * gyr.z()});
  if (!imu_has_attitude_) return;
  const Eigen::Quaterniond q_I_B(model_.T_B_I.linear().transpose());
  const Eigen::Quaterniond q_E_B = q_E_I_ * q_I_B;
  const Eigen::Vector3d rpy = roll_pitch_yaw_deg(q_E_B);
  imu_rpy_.add(t, {rpy.x(), rpy.y(), rpy.z()});
  if (truth_) {
    const Truth truth = truth_(s.host_time_ns);
    const Eigen::Quaterniond q_W_B(truth.T_Wsim_B.linear());
    const Eigen::Vector3d true_rpy = roll_pitch_yaw_deg(q_W_B);
    // The heading of a 6-axis filter is arbitrary: only roll and pitch compare.
    truth_rpy_W_.add(t, {true_rpy.x(), true_rpy.y(), kNaN});
    const Eigen::Vector3d down(0.0, 0.0, -1.0);
    imu_tilt_error_deg_ = direction_angle_deg(q_E_B.conjugate() * down, q_W_B.conjugate() * down);
  }
}

void StudioState::add_observation(const tracker::CameraObservation& o) {
  ++window_frames_;
  if (camera_window_start_ns_ == 0) camera_window_start_ns_ = o.t_exposure_ns;
  const double t = seconds(o.t_exposure_ns);
  if (!o.ok) {
    marker_p_C_.add_gap(t);
    marker_rpy_.add_gap(t);
    marker_error_.add_gap(t);
  } else {
    ++window_detected_;
    Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
    T_C_B.linear() = o.q_C_B.normalized().toRotationMatrix();
    T_C_B.translation() = o.p_C_B;
    last_marker_T_C_B_ = T_C_B;
    const Eigen::Vector3d rpy = roll_pitch_yaw_deg(o.q_C_B);
    marker_p_C_.add(t, {1e3 * o.p_C_B.x(), 1e3 * o.p_C_B.y(), 1e3 * o.p_C_B.z()});
    marker_rpy_.add(t, {rpy.x(), rpy.y(), rpy.z()});
    // The IMU-only cube is drawn in C with the heading of this camera pose (once).
    if (!imu_aligned_ && imu_has_attitude_) {
      const Eigen::Quaterniond q_B_I(model_.T_B_I.linear());
      q_C_E_ = (o.q_C_B * q_B_I * q_E_I_.conjugate()).normalized();
      imu_aligned_ = true;
    }
    if (truth_) {
      const Truth truth = truth_(o.t_exposure_ns);
      const Eigen::Quaterniond q_true(truth.T_C_B.linear());
      marker_error_mm_ = 1e3 * (truth.T_C_B.translation() - o.p_C_B).norm();
      marker_error_deg_ = angle_deg(q_true, o.q_C_B);
      marker_error_.add(t, {marker_error_mm_, marker_error_deg_});
    }
  }
  if (truth_) {
    const Truth truth = truth_(o.t_exposure_ns);
    const Eigen::Vector3d p = 1e3 * truth.T_C_B.translation();
    const Eigen::Vector3d rpy = roll_pitch_yaw_deg(Eigen::Quaterniond(truth.T_C_B.linear()));
    truth_p_C_.add(t, {p.x(), p.y(), p.z()});
    truth_rpy_C_.add(t, {rpy.x(), rpy.y(), rpy.z()});
  }
}

void StudioState::add_snapshot(const tracker::PoseSnapshot& s) {
  snapshot_ = s;
  if (s.t_ns == 0) return;
  if (t0_ns_ == 0) t0_ns_ = s.t_ns;
  const double t = seconds(s.t_ns);
  // Snapshots come per IMU batch (up to 1 kHz): 200 rows a second are plenty for a plot.
  if (last_fused_row_ns_ != 0 && s.t_ns - last_fused_row_ns_ < 5'000'000) return;
  last_fused_row_ns_ = s.t_ns;
  force_n_.add(t,
               {s.channel_force_n[0], s.channel_force_n[1], s.channel_force_n[2], s.grip_force_n});
  grip_.add(t, {s.squeeze, s.click ? 1.0 : 0.0});
  std::optional<Truth> truth;
  if (truth_) {
    truth = truth_(s.t_ns);
    truth_force_n_.add(t, {truth->grip_force_n});
  }
  const double state = static_cast<double>(static_cast<int>(s.state));
  const double speed = s.v_W_B_vec().norm();
  fused_quality_.add(t, {state, s.position_valid ? 1e3 * s.position_sigma_m : kNaN,
                         s.position_valid ? speed : kNaN});
  if (!s.orientation_valid) {
    fused_p_W_.add_gap(t);
    fused_rpy_W_.add_gap(t);
    return;
  }
  const Eigen::Vector3d rpy = roll_pitch_yaw_deg(s.q_W_B_quat());
  fused_rpy_W_.add(t, {rpy.x(), rpy.y(), rpy.z()});
  if (s.position_valid) {
    const Eigen::Vector3d p = 1e3 * s.p_W_B_vec();
    fused_p_W_.add(t, {p.x(), p.y(), p.z()});
  } else {
    fused_p_W_.add_gap(t);
  }
  // The truth in the tracker's W (through the camera: T_W_C T_C_B), once W is aligned.
  if (truth && s.world_aligned) {
    const Eigen::Isometry3d T_W_B_true = s.T_C_W().inverse() * truth->T_C_B;
    const Eigen::Vector3d p = 1e3 * T_W_B_true.translation();
    const Eigen::Quaterniond q_true(T_W_B_true.linear());
    const Eigen::Vector3d true_rpy = roll_pitch_yaw_deg(q_true);
    fused_truth_p_W_.add(t, {p.x(), p.y(), p.z()});
    fused_truth_rpy_W_.add(t, {true_rpy.x(), true_rpy.y(), true_rpy.z()});
    fused_error_deg_ = angle_deg(q_true, s.q_W_B_quat());
    fused_error_mm_ = s.position_valid ? (p - 1e3 * s.p_W_B_vec()).norm() : kNaN;
    fused_error_.add(t, {fused_error_mm_, fused_error_deg_});
  }
}

void StudioState::update_rates() {
  const int64_t window_ns = static_cast<int64_t>(params_.rate_window_s * 1e9);
  if (window_start_ns_ != 0 && latest_ns_ - window_start_ns_ >= window_ns) {
    const double span = 1e-9 * static_cast<double>(latest_ns_ - window_start_ns_);
    imu_rate_hz_ = static_cast<double>(window_samples_) / span;
    const double expected = static_cast<double>(window_samples_ + window_missing_);
    imu_loss_percent_ =
        expected > 0 ? 100.0 * static_cast<double>(window_missing_) / expected : 0.0;
    imu_rates_.add(seconds(latest_ns_), {imu_rate_hz_, imu_loss_percent_});
    window_start_ns_ = latest_ns_;
    window_samples_ = window_missing_ = 0;
  }
  if (camera_window_start_ns_ != 0 && latest_ns_ - camera_window_start_ns_ >= window_ns) {
    const double span = 1e-9 * static_cast<double>(latest_ns_ - camera_window_start_ns_);
    camera_rate_hz_ = static_cast<double>(window_frames_) / span;
    detected_percent_ = window_frames_ > 0 ? 100.0 * static_cast<double>(window_detected_) /
                                                 static_cast<double>(window_frames_)
                                           : 0.0;
    marker_rates_.add(seconds(latest_ns_), {camera_rate_hz_, detected_percent_});
    camera_window_start_ns_ = latest_ns_;
    window_frames_ = window_detected_ = 0;
  }
}

std::optional<Eigen::Isometry3d> StudioState::imu_T_C_B() const {
  if (!imu_aligned_ || !imu_has_attitude_ || !last_marker_T_C_B_) return std::nullopt;
  const Eigen::Quaterniond q_I_B(model_.T_B_I.linear().transpose());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (q_C_E_ * q_E_I_ * q_I_B).normalized().toRotationMatrix();
  T.translation() = last_marker_T_C_B_->translation();
  return T;
}

std::optional<Eigen::Isometry3d> StudioState::fused_T_C_B() const {
  if (!snapshot_.world_aligned || !snapshot_.position_valid) return std::nullopt;
  return snapshot_.T_C_W() * snapshot_.T_W_B();
}

std::optional<Truth> StudioState::truth_now() const {
  if (!truth_ || latest_ns_ == 0) return std::nullopt;
  return truth_(latest_ns_);
}

std::vector<plot::Panel> StudioState::panels(Mode mode) const {
  const double t0 = std::max(0.0, seconds(latest_ns_) - params_.window_s);
  const std::array<plot::Rgb, 3> xyz{plot::kRed, plot::kGreen, plot::kBlue};
  const std::array<const char*, 3> axis{"x", "y", "z"};
  const std::array<const char*, 3> angle{"roll", "pitch", "yaw"};
  std::vector<plot::Panel> out;
  // Three values (x, y, z or roll, pitch, yaw) and their truth. about_mean: each axis is drawn
  // about the estimate's mean over the window (named in the legend), so that a centimetre of
  // motion is not flattened by the half metre to the camera.
  const auto triple = [&](const char* title, const char* unit, const RollingHistory<3>& estimate,
                          const RollingHistory<3>* truth, const std::array<const char*, 3>& names,
                          bool about_mean) {
    plot::Panel p{title, unit, {}, std::nullopt};
    for (std::size_t k = 0; k < 3; ++k) {
      const double mean = estimate.mean(k);
      const double offset = about_mean && std::isfinite(mean) ? mean : 0.0;
      std::string name = names[k];
      if (about_mean && std::isfinite(mean)) {
        char text[48];
        std::snprintf(text, sizeof text, " (mean %+.0f)", mean);
        name += text;
      }
      if (truth != nullptr && !truth->empty()) {
        p.series.push_back(
            truth->series(k, std::string(names[k]) + " true", xyz[k], t0, true, offset));
      }
      p.series.push_back(estimate.series(k, name, xyz[k], t0, false, offset));
    }
    out.push_back(std::move(p));
  };
  switch (mode) {
    case Mode::kMarker: {
      triple("marker pose: position in the camera frame, about its mean", "mm", marker_p_C_,
             truth_ ? &truth_p_C_ : nullptr, axis, true);
      triple("marker pose: attitude in the camera frame", "deg", marker_rpy_,
             truth_ ? &truth_rpy_C_ : nullptr, angle, false);
      plot::Panel rates{"camera: frames/s and frames with a cube pose (%)", "", {}, std::nullopt};
      rates.series.push_back(marker_rates_.series(0, "frames/s", plot::kBlue, t0));
      rates.series.push_back(marker_rates_.series(1, "detected %", plot::kOrange, t0));
      out.push_back(std::move(rates));
      if (truth_) {
        plot::Panel e{"marker pose error vs truth", "mm | deg", {}, std::nullopt};
        e.series.push_back(marker_error_.series(0, "position mm", plot::kPurple, t0));
        e.series.push_back(marker_error_.series(1, "rotation deg", plot::kBrown, t0));
        out.push_back(std::move(e));
      }
      break;
    }
    case Mode::kImu: {
      triple("IMU-only attitude (Mahony, 6-axis: yaw arbitrary)", "deg", imu_rpy_,
             truth_ ? &truth_rpy_W_ : nullptr, angle, false);
      triple(calibration_ ? "gyroscope (calibrated)" : "gyroscope (uncalibrated)", "deg/s",
             gyro_dps_, nullptr, axis, false);
      plot::Panel rates{"IMU: samples/s and loss (%)", "", {}, std::nullopt};
      rates.series.push_back(imu_rates_.series(0, "samples/s", plot::kBlue, t0));
      rates.series.push_back(imu_rates_.series(1, "loss %", plot::kRed, t0));
      out.push_back(std::move(rates));
      break;
    }
    case Mode::kFused: {
      triple("fused position in W, about its mean", "mm", fused_p_W_,
             truth_ ? &fused_truth_p_W_ : nullptr, axis, true);
      triple("fused attitude in W", "deg", fused_rpy_W_, truth_ ? &fused_truth_rpy_W_ : nullptr,
             angle, false);
      plot::Panel q{"state (0 searching, 1 tracking, 2 inertial, 3 lost), sigma, speed",
                    "",
                    {},
                    std::nullopt};
      q.series.push_back(fused_quality_.series(0, "state", plot::kGrey, t0));
      q.series.push_back(fused_quality_.series(1, "sigma mm", plot::kOrange, t0));
      q.series.push_back(fused_quality_.series(2, "speed m/s", plot::kCyan, t0));
      out.push_back(std::move(q));
      if (truth_) {
        plot::Panel e{"fused error vs truth", "mm | deg", {}, std::nullopt};
        e.series.push_back(fused_error_.series(0, "position mm", plot::kPurple, t0));
        e.series.push_back(fused_error_.series(1, "rotation deg", plot::kBrown, t0));
        out.push_back(std::move(e));
      }
      break;
    }
    case Mode::kGrip: {
      plot::Panel f{"grip force per sensor and total", "N", {}, std::nullopt};
      if (truth_)
        f.series.push_back(truth_force_n_.series(0, "total true", plot::kBlack, t0, true));
      for (std::size_t c = 0; c < 3; ++c) {
        f.series.push_back(force_n_.series(c, "FSR " + std::to_string(c), plot::kPalette[c], t0));
      }
      f.series.push_back(force_n_.series(3, "total", plot::kBlack, t0));
      out.push_back(std::move(f));
      plot::Panel g{"squeeze (0..1) and click", "", {}, std::make_pair(-0.05, 1.05)};
      g.series.push_back(grip_.series(0, "squeeze", plot::kBlue, t0));
      g.series.push_back(grip_.series(1, "click", plot::kRed, t0));
      out.push_back(std::move(g));
      break;
    }
  }
  return out;
}

}  // namespace cubexr::tools::studio

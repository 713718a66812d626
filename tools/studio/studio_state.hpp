// The studio's view of the cube, on the window's thread: drains the StudioFeed each frame and
// keeps what the four modes show (seed §4.2.1: each function evaluated on its own) —
//   marker  the camera's own measurement, frame by frame (pose in C, detection rate and loss);
//   imu     an IMU-only attitude filter (the seed's Mahony, on the calibrated samples the tracker
//           also gets), its rates, the IMU's sample rate and loss;
//   fused   the tracker's snapshot (pose in W, tracking state, uncertainty);
//   grip    the grip force per sensor and in total, squeeze and click.
// With a simulated cube the ground truth is kept beside each estimate (dashed in the plots) and
// the error is shown.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/imu/attitude_filter.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "core/vision/cube_model.hpp"
#include "tools/studio/rolling_history.hpp"
#include "tools/studio/studio_feed.hpp"

namespace cubexr::tools::studio {

enum class Mode { kMarker, kImu, kFused, kGrip };
const char* mode_name(Mode mode);
// "marker", "imu", "fused", "grip".
std::optional<Mode> parse_mode(const std::string& name);

// The simulation's truth at a host time: the cube in the camera frame and in the simulation's
// world (gravity -z, like the tracker's W but with its own heading), and the grip force.
struct Truth {
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_Wsim_B = Eigen::Isometry3d::Identity();
  double grip_force_n = 0.0;
};
using TruthFunction = std::function<Truth(int64_t t_ns)>;

// Roll, pitch, yaw (deg; intrinsic z-y-x, yaw first) of a rotation.
Eigen::Vector3d roll_pitch_yaw_deg(const Eigen::Quaterniond& q);

struct StudioStateParams {
  double window_s = 10.0;                  // the plots' span
  std::string attitude_filter = "mahony";  // the seed's IMU-only filter (eq. 2.13-2.16)
  double rate_window_s = 1.0;              // sample and detection rates are counted over this
};

class StudioState {
 public:
  StudioState(vision::CubeModel model, const StudioStateParams& params = {});

  // Truth for a simulated cube (nullptr: none).
  void set_truth(TruthFunction truth) { truth_ = std::move(truth); }
  bool has_truth() const { return static_cast<bool>(truth_); }

  // Drains the feed (call once per window frame); the raw samples also go to `raw` (a guided
  // calibration), when set.
  class RawSink {
   public:
    virtual ~RawSink() = default;
    virtual void imu(const protocol::ImuSample& raw) = 0;
    virtual void force(const protocol::ForceSample& sample) = 0;
  };
  void update(StudioFeed& feed, RawSink* raw = nullptr);

  // The IMU-only attitude is drawn over the camera image with a heading offset taken from a
  // camera pose: re-taken at the next detection (key 'a').
  void realign_imu_to_camera() { imu_aligned_ = false; }

  // ---- current values ----
  const tracker::PoseSnapshot& snapshot() const { return snapshot_; }
  bool has_snapshot() const { return snapshot_.sequence != 0; }
  // The IMU-only filter's cube in C (orientation from the filter, position from the last
  // camera pose), once aligned.
  std::optional<Eigen::Isometry3d> imu_T_C_B() const;
  // The fused cube in C (world aligned and position valid).
  std::optional<Eigen::Isometry3d> fused_T_C_B() const;
  std::optional<Eigen::Isometry3d> last_marker_T_C_B() const { return last_marker_T_C_B_; }
  std::optional<Truth> truth_now() const;
  double imu_rate_hz() const { return imu_rate_hz_; }
  double imu_loss_percent() const { return imu_loss_percent_; }
  double camera_rate_hz() const { return camera_rate_hz_; }
  double detected_percent() const { return detected_percent_; }
  bool calibration_applied() const { return calibration_.has_value(); }
  uint64_t imu_samples() const { return imu_samples_; }
  int64_t latest_ns() const { return latest_ns_; }
  double seconds(int64_t t_ns) const { return t0_ns_ == 0 ? 0.0 : 1e-9 * double(t_ns - t0_ns_); }
  // Errors against the truth (NaN without a truth or an estimate).
  double fused_position_error_mm() const { return fused_error_mm_; }
  double fused_rotation_error_deg() const { return fused_error_deg_; }
  double marker_position_error_mm() const { return marker_error_mm_; }
  double marker_rotation_error_deg() const { return marker_error_deg_; }
  double imu_tilt_error_deg() const { return imu_tilt_error_deg_; }

  // ---- the mode's plot panels (time relative to the newest sample minus the window) ----
  std::vector<plot::Panel> panels(Mode mode) const;

 private:
  void add_imu(const protocol::ImuSample& raw);
  void add_observation(const tracker::CameraObservation& observation);
  void add_snapshot(const tracker::PoseSnapshot& snapshot);
  void update_rates();

  vision::CubeModel model_;
  StudioStateParams params_;
  TruthFunction truth_;
  std::unique_ptr<imu::AttitudeFilter> filter_;
  std::optional<imu::ImuCalibration> calibration_;
  bool device_checked_ = false;
  int64_t t0_ns_ = 0;
  int64_t latest_ns_ = 0;

  // IMU.
  int64_t last_imu_ns_ = 0;
  int64_t last_device_us_ = 0;
  int64_t nominal_period_us_ = 0;
  uint64_t imu_samples_ = 0;
  uint64_t window_samples_ = 0, window_missing_ = 0;
  int64_t window_start_ns_ = 0;
  double imu_rate_hz_ = 0.0, imu_loss_percent_ = 0.0;
  bool imu_aligned_ = false;
  Eigen::Quaterniond q_C_E_ = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q_E_I_ = Eigen::Quaterniond::Identity();
  bool imu_has_attitude_ = false;
  double imu_tilt_error_deg_ = std::numeric_limits<double>::quiet_NaN();

  // Camera.
  std::optional<Eigen::Isometry3d> last_marker_T_C_B_;
  uint64_t window_frames_ = 0, window_detected_ = 0;
  int64_t camera_window_start_ns_ = 0;
  double camera_rate_hz_ = 0.0, detected_percent_ = 0.0;
  double marker_error_mm_ = std::numeric_limits<double>::quiet_NaN();
  double marker_error_deg_ = std::numeric_limits<double>::quiet_NaN();

  // Fused.
  tracker::PoseSnapshot snapshot_;
  double fused_error_mm_ = std::numeric_limits<double>::quiet_NaN();
  double fused_error_deg_ = std::numeric_limits<double>::quiet_NaN();
  int64_t last_fused_row_ns_ = 0;

  // Histories (values per row in the comment).
  RollingHistory<3> marker_p_C_, marker_rpy_;  // mm / deg, in C
  RollingHistory<3> truth_p_C_, truth_rpy_C_;  // at the marker rows' times
  RollingHistory<2> marker_rates_;             // frames/s, detected %
  RollingHistory<2> marker_error_;             // mm, deg
  RollingHistory<3> imu_rpy_, truth_rpy_W_;    // deg (filter's E vs the sim's world)
  RollingHistory<3> gyro_dps_;                 // deg/s, calibrated, in I
  RollingHistory<2> imu_rates_;                // samples/s, loss %
  RollingHistory<3> fused_p_W_, fused_rpy_W_;  // mm / deg, in the tracker's W
  RollingHistory<3> fused_truth_p_W_, fused_truth_rpy_W_;
  RollingHistory<3> fused_quality_;  // state (0..3), position sigma mm, speed m/s
  RollingHistory<2> fused_error_;    // mm, deg
  RollingHistory<4> force_n_;        // channels 0..2, total
  RollingHistory<1> truth_force_n_;
  RollingHistory<2> grip_;  // squeeze 0..1, click 0/1
};

}  // namespace cubexr::tools::studio

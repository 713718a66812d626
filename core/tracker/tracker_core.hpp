// The tracker's state, single-threaded and driven by events: IMU and force samples, camera
// measurements, the device's identity, and requests for a snapshot. Tracker (tracker.hpp) runs
// one on its fusion thread, fed from the device link and the camera thread; a replay
// (session_replay.hpp) runs one over a recorded session in time order, which is how a replay
// reproduces the live pipeline exactly and deterministically.
//
// What it does per event (the frames and states are described in tracker.hpp):
//   add_imu          device calibration, rest detector, rest gyro bias, IMU-only attitude filter
//                    (its heading fixed at the first attitude, see snapshot), PoseFusion::add_imu
//   add_force        GripForce
//   add_observation  world alignment (until aligned), then T_W_B = T_W_C T_C_B queued until the
//                    IMU has reached its exposure
//   apply_pending    hands the queued camera poses whose exposure the IMU has reached to the fusion
//   snapshot         the PoseSnapshot of the current estimate for a link state
// Nothing here allocates per sample; set_device may (once per device).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/force/grip_force.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/fusion/world_alignment.hpp"
#include "core/imu/attitude_filter.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/imu/rest_detector.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/samples.hpp"
#include "core/tracker/camera_input.hpp"
#include "core/tracker/motion_extrapolation.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "core/tracker/tracker_types.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::tracker {

class TrackerCore {
 public:
  // `calibration`: replaces the per-device calibration file (params.load_device_calibration
  // then does not matter). Throws std::invalid_argument for bad parameters, an unknown fusion
  // mode or attitude filter.
  TrackerCore(const TrackerParams& params, const vision::CubeModel& model,
              std::optional<imu::ImuCalibration> calibration = std::nullopt);

  // The device's identity (its Hello): the force divider, and the calibration file of its id
  // unless an explicit calibration was given or params.load_device_calibration is false. A
  // calibration file that cannot be read is logged and counted (stats().calibration_failed).
  void set_device(const protocol::DeviceInfo& info);
  bool device_known() const { return stats_.device_known; }

  // A sample as delivered (raw: the calibration is applied here).
  void add_imu(protocol::ImuSample sample);
  void add_force(const protocol::ForceSample& sample);
  void add_observation(const CameraObservation& observation);
  // Returns how many camera poses were given to the fusion.
  int apply_pending();

  // The current estimate as it is published for `link`; counts the state changes in stats().
  // Without a fused pose (no camera, or none yet) the orientation is the IMU-only attitude in a
  // gravity-aligned W whose heading is the cube's at the first attitude: there q_W_B has no turn
  // about W's z (the twist of its swing-twist decomposition about z is the identity: the
  // orientation is the cube's tilt alone), so a cube that starts level, +z up, starts with its
  // axes along W's. The attitude filter's restart after an IMU gap takes the heading again. Once
  // the fusion has had a camera pose, the IMU-only orientation keeps the camera's heading.
  PoseSnapshot snapshot(protocol::LinkState link);

  // The fusion thread's counters (camera-thread counters stay zero here).
  const TrackerStats& stats();
  // The calibration applied to the samples (explicit, or the device's file), if any.
  const std::optional<imu::ImuCalibration>& calibration() const { return calibration_; }
  const TrackerParams& params() const { return params_; }
  int64_t last_imu_ns() const { return last_imu_ns_; }
  bool aligned() const { return aligned_; }
  const Eigen::Isometry3d& T_C_W() const { return T_C_W_; }

 private:
  static constexpr size_t kPendingCapacity = 16;
  static constexpr size_t kBiasCandidates = 8;
  static constexpr double kBiasCandidatePeriodS = 0.1;

  void apply_calibration(const imu::ImuCalibration& calibration, const std::string& source);
  void update_rest_gyro_bias(int64_t t_ns);
  void offer_to_alignment(const CameraObservation& observation);
  void take_start_heading();

  TrackerParams params_;
  Eigen::Quaterniond q_I_B_;  // from T_B_I
  Eigen::Matrix3d R_B_I_;
  std::optional<imu::ImuCalibration> explicit_calibration_;

  std::unique_ptr<fusion::PoseFusion> fusion_;
  std::unique_ptr<imu::AttitudeFilter> attitude_;
  imu::RestDetector rest_;
  AccelerationEstimator acceleration_;
  fusion::WorldAlignment alignment_;
  force::GripForce grip_;
  std::optional<imu::ImuCalibration> calibration_;
  bool aligned_ = false;
  Eigen::Isometry3d T_C_W_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_W_C_ = Eigen::Isometry3d::Identity();
  bool have_imu_ = false;
  int64_t last_imu_ns_ = 0;
  int64_t last_force_ns_ = 0;
  Eigen::Vector3d last_gyr_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rest_gyro_bias_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, kBiasCandidates> bias_candidate_{};
  std::array<int64_t, kBiasCandidates> bias_candidate_t_{};
  size_t bias_candidate_head_ = 0, bias_candidates_ = 0;
  uint64_t attitude_updates_ = 0;
  // What fixes the IMU-only orientation's heading (q_W_E_): nothing yet, the cube's heading at
  // the first attitude (no camera fix yet, or after the attitude filter restarted), or the last
  // fused estimate (the camera's W).
  enum class HeadingReference : uint8_t { kNone, kStart, kCamera };
  HeadingReference heading_reference_ = HeadingReference::kNone;
  Eigen::Quaterniond q_W_E_ = Eigen::Quaterniond::Identity();  // yaw only
  std::array<fusion::CameraPose, kPendingCapacity> pending_{};
  size_t pending_head_ = 0, pending_count_ = 0;
  TrackingState last_state_ = TrackingState::kSearching;
  bool ever_tracked_ = false;
  uint64_t sequence_ = 0;
  TrackerStats stats_;
};

}  // namespace cubexr::tracker

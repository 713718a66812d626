// The tracker's parameters and counters (tracker.hpp, tracker_core.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/force/grip_force.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/fusion/world_alignment.hpp"
#include "core/imu/rest_detector.hpp"
#include "core/protocol/device_client.hpp"
#include "core/tracker/camera_input.hpp"
#include "core/tracker/motion_extrapolation.hpp"
#include "core/tracker/pose_snapshot.hpp"

namespace cubexr::tracker {

struct TrackerParams {
  // fusion::fusion_mode_names(): "eskf" (default) or "seed".
  std::string fusion_mode = "eskf";
  // Position tracked while the newest camera pose used is at most this old: 6 frames at 30 Hz,
  // so a few missed detections do not flicker the flag.
  double tracking_timeout_s = 0.2;
  // Inertial-only: the position stays valid this long after the last camera pose. Double
  // integration of a residual accelerometer bias b drifts b t²/2: 2.5 cm at 2 s for 0.0125 m/s²
  // (~1.3 mg after the ESKF's bias estimate); beyond that the error grows too fast to show.
  double inertial_limit_s = 2.0;
  // The IMU-only orientation before the first camera fix (imu::attitude_filter_names()), 6-axis
  // (the camera, not the magnetometer, gives the heading).
  std::string attitude_filter = "cubexr";
  // While at rest (the rest detector below), the mean gyro rate is the gyro bias: it is taken
  // off the rate the attitude filter sees. An uncalibrated MPU-9250 reads up to ±5°/s at rest
  // (data-sheet ZRO); the "cubexr" filter learns its bias at rest only when the rate is within
  // 2°/s of its estimate, so without this an uncalibrated cube's IMU-only tilt drifts by
  // degrees for minutes (bias × its 3 s accelerometer time constant). The fusion gets the rate
  // as measured: the ESKF estimates its own bias.
  bool rest_gyro_bias = true;
  // ... the mean of this long ago (within the same rest): the detector sees the start of a slow
  // turn only after ~0.2 s, and its mean then already holds some of the turn.
  double rest_gyro_bias_delay_s = 0.3;
  // IMU gaps above this restart the attitude filter and the rest detector (device reset, a
  // lost link): the fusion applies its own limit (EskfFusion::Params::max_imu_gap_s).
  double max_imu_gap_s = 0.25;
  // Rest for the world alignment: the cube must lie still this long before frames count.
  imu::RestDetector::Params rest = default_rest();
  fusion::WorldAlignmentParams alignment;
  // Camera thread (FrameSource + CubeDetector).
  DetectorCameraInput::Params camera;
  force::GripForceParams grip;
  // Load the per-device calibration file (imu/calibration_store.hpp) once the device's id is
  // known, and apply it to every IMU sample (and its "force" section to the grip). An explicit
  // TrackerSetup::calibration replaces the file.
  bool load_device_calibration = true;
  // Device gone: the DeviceClient this tracker creates declares the link lost after this much
  // silence (its own default is 250 ms); with the poll below the state is lost within 250 ms.
  double device_lost_after_s = 0.2;
  protocol::StreamMode stream_mode = protocol::StreamMode::kNormal;
  // Camera measurements waiting for the fusion thread (a power of two).
  size_t camera_queue_capacity = 64;
  // The fusion thread waits for the source's, the camera's or stop()'s wake-up
  // (protocol::Wakeup: a sample is handled within a thread wake-up of its arrival), at most
  // this long: the period of its housekeeping (the device's identity, link changes a source
  // does not signal).
  double poll_period_s = 0.01;
  // A snapshot after at most this many IMU samples (while catching up after a stall).
  int max_samples_per_publish = 16;
  // predict(): the extrapolation horizon (pose_snapshot.hpp) and the accelerations it uses
  // (motion_extrapolation.hpp; enabled false: constant velocity).
  double predict_horizon_s = 0.1;
  MotionExtrapolationParams extrapolation;

  static imu::RestDetector::Params default_rest() {
    imu::RestDetector::Params p;
    p.min_duration_s = 0.5;  // half a second still: the user should not wait long at start
    return p;
  }
};

// Counters (they only grow) and the current state; trivially copyable (published through a
// SeqlockSlot by the fusion thread).
struct TrackerStats {
  TrackingState state = TrackingState::kSearching;
  protocol::LinkState link = protocol::LinkState::kIdle;
  uint64_t snapshots = 0;
  uint64_t imu_samples = 0;      // consumed by the fusion thread
  uint64_t imu_saturated = 0;
  uint64_t imu_gaps = 0;         // gaps above max_imu_gap_s
  uint64_t force_samples = 0;
  uint64_t force_rejected = 0;
  // Camera thread.
  uint64_t camera_frames = 0;         // measured
  uint64_t camera_detections = 0;     // with a cube pose
  uint64_t camera_tracking_mode = 0;  // found in the predicted regions (no full-frame search)
  uint64_t camera_queue_overruns = 0;
  bool camera_ended = false;  // the camera input returned false (end of file, failure)
  // Fusion thread.
  uint64_t camera_observations = 0;    // received from the camera thread
  uint64_t camera_pending_dropped = 0;  // waited too long for the IMU to catch up
  uint64_t camera_to_fusion = 0;       // given to PoseFusion::add_camera
  uint64_t camera_applied = 0;         // ... and applied
  bool world_aligned = false;
  uint64_t alignment_frames = 0;     // camera poses offered to the alignment at rest
  uint64_t alignment_restarts = 0;
  uint64_t alignment_rejected = 0;  // specific force not gravity, invalid input
  bool device_known = false;
  bool calibration_applied = false;
  bool calibration_failed = false;  // the file exists but could not be read (logged)
  uint32_t times_lost = 0;
  uint32_t occlusions = 0;  // tracking -> inertial_only
  uint32_t reacquisitions = 0;  // back to tracking after inertial_only or searching
  fusion::FusionStats fusion;
};

}  // namespace cubexr::tracker

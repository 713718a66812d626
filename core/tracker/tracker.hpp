// The tracker (issue 5): the cube's pose from its IMU and a camera, on the host clock, published
// lock-free for the OpenXR layer.
//
// Threads:
//  * the fusion thread owns everything single-threaded: it drains the sample source (IMU and
//    force), applies the device calibration, runs the IMU-only attitude filter, the rest
//    detector, the world alignment and the PoseFusion (make_pose_fusion), watches the link, and
//    publishes one PoseSnapshot per IMU batch (at most max_samples_per_publish samples) and on
//    every link change;
//  * the camera thread (when there is a camera) measures frames (CameraInput: FrameSource +
//    CubeDetector, whose tracking-mode prior is the latest snapshot predicted to the frame's
//    exposure) and hands the measurements, in C, to the fusion thread through an SPSC queue;
//  * readers (any thread, any rate): latest() / predict() read a SeqlockSlot: never blocking,
//    never allocating, taking no lock.
//
// Frames: the fusion runs in W (gravity −z). W is found once, from the first rest during which
// the camera sees the cube (fusion/world_alignment.hpp): T_C_W. Camera poses are then converted,
// T_W_B = T_W_C T_C_B, their covariance rotated by R_W_C. The fused body is M = B, with
// T_I_M = T_B_I⁻¹ from the cube model and the lever arm known.
//
// States (all times on the IMU's host time stamps, so that injected samples behave as live ones):
//   searching      no camera fix yet, or inertial-only for longer than inertial_limit_s: the
//                  position is invalid; the orientation comes from the fusion once it has been
//                  initialised (gravity + W's heading), from the attitude filter before
//                  (heading arbitrary, or W's when an earlier fusion estimate gave the offset)
//   tracking       the fusion used a camera pose at most tracking_timeout_s ago
//   inertial_only  older than that: position valid, not tracked (occluded)
//   lost           the link is lost, stopped, terminated or rejected (the DeviceClient the
//                  tracker creates declares a streaming device lost device_lost_after_s, 200 ms,
//                  after its last datagram): every flag false
// Orientation valid and tracked whenever the link streams and the IMU has delivered.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "core/force/grip_force.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/fusion/world_alignment.hpp"
#include "core/imu/attitude_filter.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/imu/rest_detector.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/spsc_queue.hpp"
#include "core/tracker/camera_input.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "core/tracker/sample_source.hpp"
#include "core/tracker/seqlock.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/frame_source.hpp"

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
  // The fusion thread sleeps this long when nothing arrived (the device sends 4-sample batches
  // at 1 kHz: 0.5 ms keeps the added latency below a batch period).
  double poll_period_s = 0.0005;
  // A snapshot after at most this many IMU samples (while catching up after a stall).
  int max_samples_per_publish = 16;
  // predict(): the extrapolation horizon (pose_snapshot.hpp).
  double predict_horizon_s = 0.1;

  static imu::RestDetector::Params default_rest() {
    imu::RestDetector::Params p;
    p.min_duration_s = 0.5;  // half a second still: the user should not wait long at start
    return p;
  }
};

struct TrackerSetup {
  vision::CubeModel model = vision::CubeModel::default_model();
  // A camera: either frames (measured here with a CubeDetector; intrinsics required) ...
  std::unique_ptr<vision::FrameSource> frames;
  std::optional<vision::CameraIntrinsics> intrinsics;
  // ... or measurements (tests, benchmarks). Neither: IMU-only (position never valid).
  std::unique_ptr<CameraInput> camera;
  // Replaces the per-device calibration file.
  std::optional<imu::ImuCalibration> calibration;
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

class Tracker {
 public:
  using Params = TrackerParams;

  // The tracker's own DeviceClient (device id, endpoint or discovery targets in `device`).
  // Throws std::invalid_argument for a bad fusion mode or filter name, frames without
  // intrinsics, or bad parameters; std::system_error when the client's socket cannot be opened.
  Tracker(protocol::DeviceClientParams device, TrackerSetup setup, const Params& params = Params{});
  // An injected source of samples (tests, benchmarks, replays).
  Tracker(std::unique_ptr<SampleSource> source, TrackerSetup setup,
          const Params& params = Params{});
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Starts the source and the threads. Once only (std::logic_error on a second call).
  void start();
  // Stops the threads (the camera thread after its current frame) and the source, then
  // publishes a final lost snapshot. Idempotent.
  void stop();

  // Any thread, lock-free and allocation-free. The newest snapshot; sequence 0 and every flag
  // false before the first publication (or, practically never, when every read attempt
  // overlapped a write).
  PoseSnapshot latest() const;
  // Same, keeping `last_good` when the read fails (returns false then): a reader that keeps its
  // previous copy never sees a flicker.
  bool latest(PoseSnapshot& last_good) const;
  // latest() extrapolated to t_ns (pose_snapshot.hpp predict, params.predict_horizon_s).
  PoseSnapshot predict(int64_t t_ns) const;
  TrackerStats stats() const;

  const Params& params() const { return params_; }
  const vision::CubeModel& model() const { return model_; }
  // The source (e.g. to reach the DeviceClient of a DeviceSampleSource); owned by the tracker.
  SampleSource& source() { return *source_; }

 private:
  class Predictor final : public PosePredictor {
   public:
    explicit Predictor(const Tracker& tracker) : tracker_(tracker) {}
    std::optional<Eigen::Isometry3d> predict_T_C_B(int64_t t_ns) const override;

   private:
    const Tracker& tracker_;
  };

  static constexpr size_t kPendingCapacity = 16;

  void validate_and_build(TrackerSetup& setup);
  void fusion_loop();
  void camera_loop();

  // Fusion thread.
  void resolve_device();
  void apply_calibration(const imu::ImuCalibration& calibration, const std::string& source);
  void handle_imu(protocol::ImuSample sample);
  void update_rest_gyro_bias(int64_t t_ns);
  void handle_observation(const CameraObservation& observation);
  void offer_to_alignment(const CameraObservation& observation);
  void apply_pending();
  void publish(protocol::LinkState link);
  void publish_stats();

  Params params_;
  vision::CubeModel model_;
  Eigen::Quaterniond q_I_B_;  // from T_B_I
  Eigen::Matrix3d R_B_I_;
  std::unique_ptr<SampleSource> source_;
  std::unique_ptr<CameraInput> camera_;
  std::optional<imu::ImuCalibration> explicit_calibration_;

  // Fusion-thread state.
  std::unique_ptr<fusion::PoseFusion> fusion_;
  std::unique_ptr<imu::AttitudeFilter> attitude_;
  imu::RestDetector rest_;
  fusion::WorldAlignment alignment_;
  force::GripForce grip_;
  std::optional<imu::ImuCalibration> calibration_;
  bool device_resolved_ = false;
  bool first_sample_checked_ = false;
  int64_t next_device_check_ns_ = 0;
  bool aligned_ = false;
  Eigen::Isometry3d T_C_W_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_W_C_ = Eigen::Isometry3d::Identity();
  bool have_imu_ = false;
  int64_t last_imu_ns_ = 0;
  int64_t last_force_ns_ = 0;
  Eigen::Vector3d last_gyr_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rest_gyro_bias_ = Eigen::Vector3d::Zero();
  static constexpr size_t kBiasCandidates = 8;
  static constexpr double kBiasCandidatePeriodS = 0.1;
  std::array<Eigen::Vector3d, kBiasCandidates> bias_candidate_{};
  std::array<int64_t, kBiasCandidates> bias_candidate_t_{};
  size_t bias_candidate_head_ = 0, bias_candidates_ = 0;
  uint64_t attitude_updates_ = 0;
  bool has_heading_offset_ = false;
  Eigen::Quaterniond q_W_E_ = Eigen::Quaterniond::Identity();  // yaw only
  std::array<fusion::CameraPose, kPendingCapacity> pending_{};
  size_t pending_head_ = 0, pending_count_ = 0;
  protocol::LinkState last_link_ = protocol::LinkState::kIdle;
  TrackingState last_state_ = TrackingState::kSearching;
  bool ever_tracked_ = false;
  uint64_t sequence_ = 0;
  TrackerStats work_;

  // Camera thread -> fusion thread.
  protocol::SpscQueue<CameraObservation> camera_queue_;
  std::atomic<uint64_t> camera_frames_{0};
  std::atomic<uint64_t> camera_detections_{0};
  std::atomic<uint64_t> camera_tracking_mode_{0};
  std::atomic<uint64_t> camera_overruns_{0};
  std::atomic<bool> camera_ended_{false};

  // Published.
  SeqlockSlot<PoseSnapshot> snapshot_;
  SeqlockSlot<TrackerStats> stats_;

  Predictor predictor_{*this};
  std::atomic<bool> stop_requested_{false};
  bool started_ = false;
  bool stopped_ = false;
  std::thread fusion_thread_;
  std::thread camera_thread_;
};

}  // namespace cubexr::tracker

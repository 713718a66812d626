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
//    exposure) and hands the measurements, in C, to the fusion thread through an SPSC queue; it
//    opens a live camera itself and reopens it with backoff when it fails (camera_input.hpp), so
//    neither the fusion thread nor the application ever waits for a camera;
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
//   tracking       the fusion used a camera pose at most tracking_timeout_s ago, and its
//                  position is valid (FusedPose::position_valid: the error bound within the
//                  fusion's limit)
//   inertial_only  older than that: position valid, not tracked (occluded); searching as soon as
//                  the fusion withdraws position_valid
//   lost           the link is lost, stopped, terminated or rejected (the DeviceClient the
//                  tracker creates declares a streaming device lost device_lost_after_s, 200 ms,
//                  after its last datagram): every flag false
// Orientation valid and tracked whenever the link streams and the IMU has delivered.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "core/imu/calibration_store.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/spsc_queue.hpp"
#include "core/protocol/wakeup.hpp"
#include "core/tracker/camera_input.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "core/tracker/sample_source.hpp"
#include "core/tracker/seqlock.hpp"
#include "core/tracker/tracker_core.hpp"
#include "core/tracker/tracker_tap.hpp"
#include "core/tracker/tracker_types.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::tracker {

struct TrackerSetup {
  vision::CubeModel model = vision::CubeModel::default_model();
  // A camera: either frames (measured here with a CubeDetector; intrinsics required), from an
  // open source (its end is the camera's end) ...
  std::unique_ptr<vision::FrameSource> frames;
  // ... or from a source the camera thread opens, and reopens with backoff after a failure when
  // it is live (camera_opener.open set; intrinsics required) ...
  FrameSourceOpener camera_opener;
  std::optional<vision::CameraIntrinsics> intrinsics;
  // ... or measurements (tests, benchmarks). None: IMU-only (position never valid).
  std::unique_ptr<CameraInput> camera;
  // Replaces the per-device calibration file.
  std::optional<imu::ImuCalibration> calibration;
  // Sees every input and snapshot (a session recorder); not owned, must outlive the tracker.
  TrackerTap* tap = nullptr;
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
  // The camera input's state (opening, streaming, retrying, ended), nullopt without a camera.
  // Any thread; not for a hot path (it may wait for the camera thread's brief lock).
  std::optional<CameraInputStatus> camera_status() const;
  // What the log calls the camera (the configured source), empty without one.
  const std::string& camera_name() const { return camera_name_; }

  const Params& params() const { return params_; }
  const vision::CubeModel& model() const { return model_; }
  // The source (e.g. to reach the DeviceClient of a DeviceSampleSource); owned by the tracker.
  SampleSource& source() { return *source_; }

 private:
  class Predictor final : public PosePredictor {
   public:
    explicit Predictor(const Tracker& tracker) : tracker_(tracker) {}
    std::optional<CameraPrediction> predict_in_camera(int64_t t_ns) const override;

   private:
    const Tracker& tracker_;
  };

  void validate_and_build(TrackerSetup& setup);
  void fusion_loop();
  void camera_loop();
  void resolve_device();
  void publish(protocol::LinkState link);
  void publish_stats();

  Params params_;
  vision::CubeModel model_;
  std::unique_ptr<SampleSource> source_;
  std::unique_ptr<CameraInput> camera_;
  std::string camera_name_;
  TrackerTap* tap_ = nullptr;

  // Fusion-thread state.
  std::unique_ptr<TrackerCore> core_;
  bool device_resolved_ = false;
  bool first_sample_checked_ = false;
  int64_t next_device_check_ns_ = 0;
  protocol::LinkState last_link_ = protocol::LinkState::kIdle;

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
  // The fusion thread sleeps on it; the source, the camera thread and stop() notify it.
  protocol::Wakeup wakeup_;
  std::atomic<bool> stop_requested_{false};
  bool started_ = false;
  bool stopped_ = false;
  std::thread fusion_thread_;
  std::thread camera_thread_;
};

}  // namespace cubexr::tracker

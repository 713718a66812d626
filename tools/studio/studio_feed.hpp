// What the studio's window sees of a running tracker: every input and snapshot (TrackerTap, on
// the fusion thread) and every measured camera frame with its detection (DetectionObserver, on
// the camera thread), handed to the window's thread without blocking either of them.
//
// Samples, observations and snapshots travel through SPSC queues (a full queue drops and counts:
// a window that stalls never slows the tracker). The newest frame and detection are swapped under
// a mutex that only the camera thread and the window take. A session recorder can be attached and
// detached while the tracker runs (one-click recording): the fusion thread forwards to it
// through an atomic pointer, and detach() waits until no forward is in flight.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>

#include "core/imu/calibration_store.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/samples.hpp"
#include "core/protocol/spsc_queue.hpp"
#include "core/tracker/camera_input.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "core/tracker/tracker_tap.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::tools::studio {

struct StudioFeedParams {
  std::size_t imu_capacity = 8192;  // 8 s at 1 kHz: a window stalled that long loses the rest
  std::size_t force_capacity = 2048;
  std::size_t observation_capacity = 512;
  std::size_t snapshot_capacity = 8192;
};

// The newest camera frame and what the detector found in it.
struct FrameView {
  uint64_t frame_index = 0;
  int64_t t_exposure_ns = 0;
  cv::Mat image;  // BGR or grey, as the source delivered it
  vision::CubeDetection detection;
};

// Where an attached recorder's camera frames go (the session recorder's frames/).
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void add_frame(const vision::Frame& frame) = 0;
};

struct FeedDrops {
  uint64_t imu = 0, force = 0, observations = 0, snapshots = 0;
};

class StudioFeed final : public tracker::TrackerTap, public tracker::DetectionObserver {
 public:
  explicit StudioFeed(const StudioFeedParams& params = {});

  // ---- the tracker's side (fusion thread / camera thread) ----
  void on_device(const protocol::DeviceInfo& info,
                 const std::optional<imu::ImuCalibration>& calibration) override;
  void on_imu(const protocol::ImuSample& raw) override;
  void on_force(const protocol::ForceSample& sample) override;
  void on_observation(const tracker::CameraObservation& observation) override;
  void on_link(int64_t t_ns, protocol::LinkState link) override;
  void on_snapshot(const tracker::PoseSnapshot& snapshot) override;
  void on_detection(const vision::Frame& frame, const vision::CubeDetection& detection) override;

  // ---- the window's side (one thread) ----
  bool pop_imu(protocol::ImuSample& out) { return imu_.try_pop(out); }
  bool pop_force(protocol::ForceSample& out) { return force_.try_pop(out); }
  bool pop_observation(tracker::CameraObservation& out) { return observations_.try_pop(out); }
  bool pop_snapshot(tracker::PoseSnapshot& out) { return snapshots_.try_pop(out); }
  // Copies the newest frame into `out` when one newer than out.frame_index arrived.
  bool take_frame(FrameView& out);
  // The device and the calibration the tracker applies, once known.
  bool device(protocol::DeviceInfo& info, std::optional<imu::ImuCalibration>& calibration) const;
  protocol::LinkState link() const { return link_.load(std::memory_order_acquire); }
  FeedDrops drops() const;

  // Forwards everything from now on to `recorder`, and each camera frame to `frames` if given
  // (not owned; the recorder gets on_device first, here, when the device is known). One at a
  // time: a second attach() throws std::logic_error.
  void attach(tracker::TrackerTap* recorder, FrameSink* frames = nullptr);
  // Stops forwarding and returns once neither the fusion thread nor the camera thread is inside
  // the recorder.
  void detach();

 private:
  // Calls f(recorder) when one is attached, marking the forward as in flight.
  template <typename F>
  void forward(F&& f);

  protocol::SpscQueue<protocol::ImuSample> imu_;
  protocol::SpscQueue<protocol::ForceSample> force_;
  protocol::SpscQueue<tracker::CameraObservation> observations_;
  protocol::SpscQueue<tracker::PoseSnapshot> snapshots_;
  std::atomic<uint64_t> dropped_imu_{0}, dropped_force_{0}, dropped_observations_{0},
      dropped_snapshots_{0};
  std::atomic<protocol::LinkState> link_{protocol::LinkState::kIdle};

  mutable std::mutex device_mutex_;  // on_device (once) vs the window
  bool device_known_ = false;
  protocol::DeviceInfo device_;
  std::optional<imu::ImuCalibration> calibration_;

  std::mutex frame_mutex_;  // the camera thread vs the window, one frame copy each
  FrameView frame_;

  std::atomic<tracker::TrackerTap*> recorder_{nullptr};
  std::atomic<FrameSink*> frame_sink_{nullptr};
  std::atomic<int> forwarding_{0};  // forwards in flight, on either thread
};

}  // namespace cubexr::tools::studio

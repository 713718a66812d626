#include "tools/studio/studio_feed.hpp"

#include <stdexcept>
#include <thread>

namespace cubexr::tools::studio {

StudioFeed::StudioFeed(const StudioFeedParams& params)
    : imu_(params.imu_capacity),
      force_(params.force_capacity),
      observations_(params.observation_capacity),
      snapshots_(params.snapshot_capacity) {}

template <typename F>
void StudioFeed::forward(F&& f) {
  // Announce the forward before reading the pointer: detach() clears the pointer, then waits
  // for the count to drop, so it never returns while a forward that saw the recorder runs.
  forwarding_.fetch_add(1, std::memory_order_seq_cst);
  tracker::TrackerTap* recorder = recorder_.load(std::memory_order_seq_cst);
  if (recorder != nullptr) f(*recorder);
  forwarding_.fetch_sub(1, std::memory_order_release);
}

void StudioFeed::on_device(const protocol::DeviceInfo& info,
                           const std::optional<imu::ImuCalibration>& calibration) {
  // Under the lock attach() takes: a recorder attached meanwhile gets on_device exactly once.
  std::lock_guard lock(device_mutex_);
  device_known_ = true;
  device_ = info;
  calibration_ = calibration;
  forward([&](tracker::TrackerTap& r) { r.on_device(info, calibration); });
}

void StudioFeed::on_imu(const protocol::ImuSample& raw) {
  if (!imu_.try_push(raw)) dropped_imu_.fetch_add(1, std::memory_order_relaxed);
  forward([&](tracker::TrackerTap& r) { r.on_imu(raw); });
}

void StudioFeed::on_force(const protocol::ForceSample& sample) {
  if (!force_.try_push(sample)) dropped_force_.fetch_add(1, std::memory_order_relaxed);
  forward([&](tracker::TrackerTap& r) { r.on_force(sample); });
}

void StudioFeed::on_observation(const tracker::CameraObservation& observation) {
  if (!observations_.try_push(observation)) {
    dropped_observations_.fetch_add(1, std::memory_order_relaxed);
  }
  forward([&](tracker::TrackerTap& r) { r.on_observation(observation); });
}

void StudioFeed::on_link(int64_t t_ns, protocol::LinkState link) {
  link_.store(link, std::memory_order_release);
  forward([&](tracker::TrackerTap& r) { r.on_link(t_ns, link); });
}

void StudioFeed::on_snapshot(const tracker::PoseSnapshot& snapshot) {
  if (!snapshots_.try_push(snapshot)) dropped_snapshots_.fetch_add(1, std::memory_order_relaxed);
  forward([&](tracker::TrackerTap& r) { r.on_snapshot(snapshot); });
}

void StudioFeed::on_detection(const vision::Frame& frame, const vision::CubeDetection& detection) {
  forwarding_.fetch_add(1, std::memory_order_seq_cst);
  if (FrameSink* sink = frame_sink_.load(std::memory_order_seq_cst)) sink->add_frame(frame);
  forwarding_.fetch_sub(1, std::memory_order_release);
  std::lock_guard lock(frame_mutex_);
  frame.image.copyTo(frame_.image);      // reuses the buffer once sized
  frame_.frame_index = frame.index + 1;  // 0 means "none yet" to take_frame
  frame_.t_exposure_ns = frame.t_host_ns;
  frame_.detection = detection;
}

bool StudioFeed::take_frame(FrameView& out) {
  std::lock_guard lock(frame_mutex_);
  if (frame_.frame_index == 0 || frame_.frame_index == out.frame_index) return false;
  out.frame_index = frame_.frame_index;
  out.t_exposure_ns = frame_.t_exposure_ns;
  frame_.image.copyTo(out.image);
  out.detection = frame_.detection;
  return true;
}

bool StudioFeed::device(protocol::DeviceInfo& info,
                        std::optional<imu::ImuCalibration>& calibration) const {
  std::lock_guard lock(device_mutex_);
  if (!device_known_) return false;
  info = device_;
  calibration = calibration_;
  return true;
}

FeedDrops StudioFeed::drops() const {
  return {dropped_imu_.load(std::memory_order_relaxed),
          dropped_force_.load(std::memory_order_relaxed),
          dropped_observations_.load(std::memory_order_relaxed),
          dropped_snapshots_.load(std::memory_order_relaxed)};
}

void StudioFeed::attach(tracker::TrackerTap* recorder, FrameSink* frames) {
  if (recorder_.load() != nullptr) throw std::logic_error("studio feed: a recorder is attached");
  // The recorder learns the device before its first sample (as from a tracker starting with it).
  std::lock_guard lock(device_mutex_);
  if (device_known_) recorder->on_device(device_, calibration_);
  frame_sink_.store(frames, std::memory_order_seq_cst);
  recorder_.store(recorder, std::memory_order_seq_cst);
}

void StudioFeed::detach() {
  recorder_.store(nullptr, std::memory_order_seq_cst);
  frame_sink_.store(nullptr, std::memory_order_seq_cst);
  while (forwarding_.load(std::memory_order_acquire) != 0) std::this_thread::yield();
}

}  // namespace cubexr::tools::studio

#include "core/tracker/tracker.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "core/protocol/core_log.hpp"
#include "core/protocol/host_clock.hpp"

namespace cubexr::tracker {

std::optional<CameraPrediction> Tracker::Predictor::predict_in_camera(int64_t t_ns) const {
  PoseSnapshot snapshot;
  if (!tracker_.snapshot_.try_read(snapshot)) return std::nullopt;
  return tracker::predict_in_camera(snapshot, t_ns, tracker_.params_.predict_horizon_s);
}

namespace {
protocol::DeviceClientParams with_lost_timeout(protocol::DeviceClientParams device,
                                               double lost_after_s) {
  device.streaming_lost_timeout =
      std::chrono::milliseconds(static_cast<int64_t>(std::lround(lost_after_s * 1000.0)));
  return device;
}
}  // namespace

Tracker::Tracker(protocol::DeviceClientParams device, TrackerSetup setup, const Params& params)
    : Tracker(
          std::make_unique<DeviceSampleSource>(
              with_lost_timeout(std::move(device), params.device_lost_after_s), params.stream_mode),
          std::move(setup), params) {}

Tracker::Tracker(std::unique_ptr<SampleSource> source, TrackerSetup setup, const Params& params)
    : params_(params),
      model_(setup.model),
      source_(std::move(source)),
      tap_(setup.tap),
      camera_queue_(params.camera_queue_capacity) {
  validate_and_build(setup);
}

Tracker::~Tracker() {
  stop();
}

void Tracker::validate_and_build(TrackerSetup& setup) {
  if (!source_) throw std::invalid_argument("Tracker: no sample source");
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("Tracker params: ") + what);
  };
  require(params_.poll_period_s > 0.0 && params_.poll_period_s <= 0.1,
          "poll_period_s must be in (0, 0.1]");
  require(params_.max_samples_per_publish >= 1, "max_samples_per_publish must be >= 1");
  require(params_.predict_horizon_s >= 0.0, "predict_horizon_s must be >= 0");
  const bool opener = static_cast<bool>(setup.camera_opener.open);
  if (static_cast<int>(setup.frames != nullptr) + static_cast<int>(opener) +
          static_cast<int>(setup.camera != nullptr) >
      1) {
    throw std::invalid_argument(
        "Tracker: give one of frames, a camera opener or a camera input, not several");
  }
  if ((setup.frames || opener) && !setup.intrinsics) {
    throw std::invalid_argument("Tracker: frames need camera intrinsics");
  }
  if (setup.frames) {
    camera_ = std::make_unique<DetectorCameraInput>(std::move(setup.frames), model_,
                                                    *setup.intrinsics, params_.camera);
  } else if (opener) {
    camera_ = std::make_unique<DetectorCameraInput>(std::move(setup.camera_opener), model_,
                                                    *setup.intrinsics, params_.camera);
  } else {
    camera_ = std::move(setup.camera);
  }
  // Before the camera thread runs: an opener's name, or an open source's description.
  if (camera_) camera_name_ = camera_->describe();
  core_ = std::make_unique<TrackerCore>(params_, model_, std::move(setup.calibration));
}

void Tracker::start() {
  if (started_) throw std::logic_error("Tracker::start: already started");
  started_ = true;
  source_->set_wakeup(&wakeup_);
  source_->start();
  fusion_thread_ = std::thread([this] { fusion_loop(); });
  if (camera_) camera_thread_ = std::thread([this] { camera_loop(); });
}

void Tracker::stop() {
  if (stopped_) return;
  stopped_ = true;
  stop_requested_.store(true, std::memory_order_release);
  wakeup_.notify();
  if (camera_) camera_->interrupt();
  if (camera_thread_.joinable()) camera_thread_.join();
  if (fusion_thread_.joinable()) fusion_thread_.join();
  if (started_) {
    source_->stop();
    source_->set_wakeup(nullptr);
  }
  // The fusion thread has ended: this thread is now the slots' only writer.
  if (started_) {
    if (tap_) tap_->on_link(protocol::host_now_ns(), protocol::LinkState::kStopped);
    publish(protocol::LinkState::kStopped);
    publish_stats();
  }
}

PoseSnapshot Tracker::latest() const {
  PoseSnapshot snapshot;
  snapshot_.try_read(snapshot);
  return snapshot;
}

bool Tracker::latest(PoseSnapshot& last_good) const {
  return snapshot_.try_read(last_good);
}

PoseSnapshot Tracker::predict(int64_t t_ns) const {
  return tracker::predict(latest(), t_ns, params_.predict_horizon_s);
}

TrackerStats Tracker::stats() const {
  TrackerStats stats;
  stats_.try_read(stats);
  stats.camera_frames = camera_frames_.load(std::memory_order_acquire);
  stats.camera_detections = camera_detections_.load(std::memory_order_acquire);
  stats.camera_tracking_mode = camera_tracking_mode_.load(std::memory_order_acquire);
  stats.camera_queue_overruns = camera_overruns_.load(std::memory_order_acquire);
  stats.camera_ended = camera_ended_.load(std::memory_order_acquire);
  return stats;
}

std::optional<CameraInputStatus> Tracker::camera_status() const {
  if (!camera_) return std::nullopt;
  return camera_->status();
}

// ---- camera thread ----

void Tracker::camera_loop() {
  CameraObservation observation;
  while (!stop_requested_.load(std::memory_order_acquire)) {
    bool got = false;
    try {
      got = camera_->next(predictor_, observation);
    } catch (const std::exception& e) {
      core_log().error("tracker: camera {}: {}", camera_->describe(), e.what());
      got = false;
    }
    if (!got) {
      camera_ended_.store(true, std::memory_order_release);
      if (!stop_requested_.load(std::memory_order_acquire)) {
        const std::string problem = camera_->status().problem;
        core_log().warn("tracker: camera {} ended{}; tracking continues IMU-only",
                        camera_->describe(), problem.empty() ? "" : " (" + problem + ")");
      }
      return;
    }
    camera_frames_.fetch_add(1, std::memory_order_acq_rel);
    if (observation.ok) camera_detections_.fetch_add(1, std::memory_order_acq_rel);
    if (observation.ok && observation.tracking_mode && !observation.fell_back_to_full_frame) {
      camera_tracking_mode_.fetch_add(1, std::memory_order_acq_rel);
    }
    if (camera_queue_.try_push(observation)) {
      wakeup_.notify();
    } else {
      camera_overruns_.fetch_add(1, std::memory_order_acq_rel);
    }
  }
}

// ---- fusion thread ----

void Tracker::fusion_loop() {
  const auto poll = std::chrono::nanoseconds(protocol::seconds_to_ns(params_.poll_period_s));
  protocol::ImuSample imu;
  protocol::ForceSample force;
  CameraObservation observation;
  while (!stop_requested_.load(std::memory_order_acquire)) {
    if (!device_resolved_ && protocol::host_now_ns() >= next_device_check_ns_) {
      next_device_check_ns_ = protocol::host_now_ns() + protocol::seconds_to_ns(0.05);
      resolve_device();
    }
    bool changed = false;
    int samples = 0;
    while (samples < params_.max_samples_per_publish && source_->pop_imu(imu)) {
      if (!first_sample_checked_ && !device_resolved_) {
        // The device is usually known before its first sample: calibrate from the first one on.
        first_sample_checked_ = true;
        resolve_device();
      }
      if (tap_) tap_->on_imu(imu);
      core_->add_imu(imu);
      ++samples;
    }
    while (source_->pop_force(force)) {
      if (tap_) tap_->on_force(force);
      core_->add_force(force);
      changed = true;
    }
    while (camera_queue_.try_pop(observation)) {
      if (tap_) tap_->on_observation(observation);
      core_->add_observation(observation);
      changed = true;
    }
    const int given = core_->apply_pending();
    changed = changed || samples > 0 || given > 0;
    const protocol::LinkState link = source_->state();
    if (link != last_link_) {
      if (tap_) tap_->on_link(protocol::host_now_ns(), link);
      changed = true;
    }
    if (changed) {
      publish(link);
      publish_stats();
    } else {
      wakeup_.wait_for(poll);  // until samples, a measurement, a link change or stop()
    }
  }
}

void Tracker::resolve_device() {
  protocol::DeviceInfo info;
  if (!source_->device_info(info)) return;
  device_resolved_ = true;
  core_->set_device(info);
  if (tap_) tap_->on_device(info, core_->calibration());
}

void Tracker::publish(protocol::LinkState link) {
  const PoseSnapshot s = core_->snapshot(link);
  snapshot_.write(s);
  if (tap_) tap_->on_snapshot(s);
  last_link_ = link;
}

void Tracker::publish_stats() {
  stats_.write(core_->stats());
}

}  // namespace cubexr::tracker

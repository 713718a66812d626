#include "driver/tracker_host.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <utility>

#include "core/protocol/device_id.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/vision/frame_source.hpp"
#include "driver/layer_log.hpp"

namespace cubexr::driver {

namespace {

// The watch looks this often; reports come every absence_report_period_s at most.
constexpr auto kWatchPeriod = std::chrono::milliseconds(500);

std::string describe_selector(const std::string& selector) {
  if (selector.empty()) return "the first free cube";
  if (protocol::parse_device_id(selector)) return "cube " + selector;
  return "the cube at " + selector;
}

std::string describe_link(const protocol::DiscoveryTargets& targets,
                          const protocol::DeviceClientStats& link) {
  std::string text = std::string("link ") + protocol::to_string(link.state);
  if (link.device.known) {
    text += ", device " + link.device.id + " last at " + protocol::to_string(link.device.endpoint);
  } else {
    text += ", not found yet (discovery: " + protocol::describe_targets(targets) + ")";
  }
  if (!link.problem.empty()) text += ": " + link.problem;
  return text;
}

std::string describe_camera(const std::string& name,
                            const std::optional<tracker::CameraInputStatus>& camera) {
  if (!camera) return "no camera (orientation only)";
  std::string text = "camera " + name + " " + tracker::to_string(camera->state);
  if (camera->state != tracker::CameraInputState::kStreaming && !camera->problem.empty()) {
    text += " (" + camera->problem + ")";
  }
  return text;
}

}  // namespace

std::string absence_report(const std::string& selector, const protocol::DiscoveryTargets& targets,
                           const protocol::DeviceClientStats& link, const std::string& camera_name,
                           const std::optional<tracker::CameraInputStatus>& camera,
                           double absent_s) {
  return fmt::format("waiting for {} ({:.0f} s): {}; {}", describe_selector(selector), absent_s,
                     describe_link(targets, link), describe_camera(camera_name, camera));
}

std::optional<std::string> unusable_device_reason(const wire::Hello& hello) {
  if ((hello.faults & wire::kFaultImuMissing) != 0) return "reports no IMU (fault: IMU missing)";
  const uint32_t motion = wire::kCapAccel | wire::kCapGyro;
  if ((hello.capabilities & motion) != motion) {
    return "reports no accelerometer and gyroscope (capabilities 0x" +
           fmt::format("{:x}", hello.capabilities) + ")";
  }
  return std::nullopt;
}

TrackerHost::TrackerHost(Factory factory, double absence_report_period_s)
    : absence_report_period_s_(absence_report_period_s) {
  starter_ = std::thread([this, factory = std::move(factory)] {
    start(factory);
    settled_.store(true, std::memory_order_release);
    if (owned_) watch();
  });
}

TrackerHost::~TrackerHost() {
  {
    std::lock_guard lock(stop_mutex_);
    stopping_ = true;
  }
  stop_changed_.notify_all();
  if (starter_.joinable()) starter_.join();
  running_.store(nullptr, std::memory_order_release);
  if (owned_) {
    try {
      owned_->stop();
    } catch (...) {
      layer_log().error("the cube's tracker did not stop cleanly");
    }
  }
}

void TrackerHost::start(const Factory& factory) {
  try {
    std::unique_ptr<tracker::Tracker> built = factory();
    built->start();
    owned_ = std::move(built);
    running_.store(owned_.get(), std::memory_order_release);
    layer_log().info("tracker started");
  } catch (const std::exception& e) {
    layer_log().error("the cube's tracker could not start: {}; the cube stays absent", e.what());
  } catch (...) {
    layer_log().error("the cube's tracker could not start; the cube stays absent");
  }
}

void TrackerHost::watch() {
  std::unique_lock lock(stop_mutex_);
  while (!stop_changed_.wait_for(lock, kWatchPeriod, [this] { return stopping_; })) {
    lock.unlock();
    try {
      watch_once(protocol::host_now_ns());
    } catch (const std::exception& e) {
      // A report that cannot be made never ends the cube; it is said once per watch period.
      layer_log().debug("tracker watch: {}", e.what());
    }
    lock.lock();
  }
}

void TrackerHost::watch_once(int64_t now_ns) {
  auto* device = dynamic_cast<tracker::DeviceSampleSource*>(&owned_->source());
  if (device == nullptr) return;  // injected samples: nothing to wait for
  const protocol::DeviceClient& client = device->client();
  const protocol::DeviceClientStats link = client.stats();
  if (link.device.known && no_imu_reported_boot_ != link.device.boot_id) {
    if (const auto reason = unusable_device_reason(link.device.hello)) {
      layer_log().warn(
          "device {} at {} {}: the layer will not use it (no orientation without an IMU); the "
          "application keeps its own controllers",
          link.device.id, protocol::to_string(link.device.endpoint), *reason);
      no_imu_reported_boot_ = link.device.boot_id;
    }
  }
  if (cube_present(owned_->latest())) {
    absent_since_ns_ = 0;
    return;
  }
  if (absent_since_ns_ == 0) {
    absent_since_ns_ = now_ns;
    next_report_ns_ = now_ns + protocol::seconds_to_ns(absence_report_period_s_);
    return;
  }
  if (now_ns < next_report_ns_) return;
  next_report_ns_ = now_ns + protocol::seconds_to_ns(absence_report_period_s_);
  layer_log().info("{}", absence_report(client.params().device, client.params().targets, link,
                                        owned_->camera_name(), owned_->camera_status(),
                                        static_cast<double>(now_ns - absent_since_ns_) * 1e-9));
}

tracker::PoseSnapshot TrackerHost::latest() const {
  const tracker::Tracker* t = tracker();
  return t != nullptr ? t->latest() : tracker::PoseSnapshot{};
}

tracker::PoseSnapshot TrackerHost::predict(int64_t t_ns) const {
  const tracker::Tracker* t = tracker();
  return t != nullptr ? t->predict(t_ns) : tracker::PoseSnapshot{};
}

std::unique_ptr<tracker::Tracker> make_tracker(const LayerConfig& config) {
  tracker::TrackerSetup setup;
  setup.model = config.cube;
  if (!config.camera_source.empty()) {
    // Opened on the camera thread: a camera that is not there yet (or goes away) is retried
    // there, and the cube is tracked IMU-only meanwhile.
    setup.camera_opener.name = config.camera_source;
    setup.camera_opener.live = vision::is_live_source(config.camera_source);
    setup.camera_opener.open = [source = config.camera_source, options = config.camera_options] {
      return vision::open_frame_source(source, options);
    };
    setup.intrinsics = config.intrinsics;
  }
  tracker::TrackerParams params = config.tracker;
  // A manual exposure is what the detector's blur model smears the motion over.
  if (config.camera_options.exposure_ms > 0.0) {
    params.camera.exposure_s = config.camera_options.exposure_ms * 1e-3;
  }
  return std::make_unique<tracker::Tracker>(config.device, std::move(setup), params);
}

}  // namespace cubexr::driver

#include "driver/tracker_host.hpp"

#include <exception>
#include <utility>

#include "core/vision/frame_source.hpp"
#include "driver/layer_log.hpp"

namespace cubexr::driver {

TrackerHost::TrackerHost(Factory factory) {
  starter_ = std::thread([this, factory = std::move(factory)] {
    try {
      owned_ = factory();
      owned_->start();
      running_.store(owned_.get(), std::memory_order_release);
      layer_log().info("tracker started");
    } catch (const std::exception& e) {
      layer_log().error("the cube's tracker could not start: {}; the cube stays absent",
                        e.what());
    } catch (...) {
      layer_log().error("the cube's tracker could not start; the cube stays absent");
    }
    settled_.store(true, std::memory_order_release);
  });
}

TrackerHost::~TrackerHost() {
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
    setup.frames = vision::open_frame_source(config.camera_source, config.camera_options);
    setup.intrinsics = config.intrinsics;
  }
  return std::make_unique<tracker::Tracker>(config.device, std::move(setup), config.tracker);
}

}  // namespace cubexr::driver

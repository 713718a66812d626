// The tracker inside the application's process: built and started on a thread of its own, so
// that xrCreateInstance never waits for a camera to open or a cube to answer. Until it runs (or
// when it could not be built) the cube is simply absent: CubeSource answers sequence 0.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "core/tracker/tracker.hpp"
#include "driver/cube_source.hpp"
#include "driver/layer_config.hpp"

namespace cubexr::driver {

class TrackerHost final : public CubeSource {
 public:
  using Factory = std::function<std::unique_ptr<tracker::Tracker>()>;

  // Calls factory() and start() on the starter thread; a throw is logged (the layer stays
  // pass-through for the cube, the application unaffected).
  explicit TrackerHost(Factory factory);
  // Joins the starter, stops the tracker.
  ~TrackerHost() override;
  TrackerHost(const TrackerHost&) = delete;
  TrackerHost& operator=(const TrackerHost&) = delete;

  tracker::PoseSnapshot latest() const override;
  tracker::PoseSnapshot predict(int64_t t_ns) const override;

  // The running tracker, or nullptr (not yet, failed).
  const tracker::Tracker* tracker() const { return running_.load(std::memory_order_acquire); }
  // The starter has finished (successfully or not).
  bool settled() const { return settled_.load(std::memory_order_acquire); }

 private:
  std::unique_ptr<tracker::Tracker> owned_;
  std::atomic<tracker::Tracker*> running_{nullptr};
  std::atomic<bool> settled_{false};
  std::thread starter_;
};

// The tracker the configuration describes: its device, its camera (opened here: may take a
// while for a network camera), the cube model, the tracker parameters. Throws
// std::runtime_error naming what failed (the camera source, ...).
std::unique_ptr<tracker::Tracker> make_tracker(const LayerConfig& config);

}  // namespace cubexr::driver

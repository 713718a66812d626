// The tracker inside the application's process: built and started on a thread of its own, so
// that xrCreateInstance never waits for a camera to open or a cube to answer. Until it runs (or
// when it could not be built) the cube is simply absent: CubeSource answers sequence 0.
//
// The same thread then watches the tracker, so that a user whose cube does not appear learns
// why from the log: while the cube is absent it says, every absence_report_period_s, what it is
// waiting for (the device, where it was or is looked for, the link's state and trouble, the
// camera's state); a cube that reports no IMU is said not to be used (its orientation never
// comes, the application keeps its controllers).
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "core/tracker/tracker.hpp"
#include "driver/cube_source.hpp"
#include "driver/layer_config.hpp"

namespace cubexr::driver {

class TrackerHost final : public CubeSource {
 public:
  using Factory = std::function<std::unique_ptr<tracker::Tracker>()>;

  // How often an absent cube is reported (the first report after one period of absence).
  static constexpr double kAbsenceReportPeriodS = 5.0;

  // Calls factory() and start() on the starter thread; a throw is logged (the layer stays
  // pass-through for the cube, the application unaffected). Then watches the tracker.
  explicit TrackerHost(Factory factory, double absence_report_period_s = kAbsenceReportPeriodS);
  // Ends the watch, joins the thread, stops the tracker.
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
  void start(const Factory& factory);
  void watch();
  void watch_once(int64_t now_ns);

  const double absence_report_period_s_;
  std::unique_ptr<tracker::Tracker> owned_;
  std::atomic<tracker::Tracker*> running_{nullptr};
  std::atomic<bool> settled_{false};

  // The watch (the starter thread): absence since, the next report, the device whose missing
  // IMU has been reported (its boot id).
  int64_t absent_since_ns_ = 0;
  int64_t next_report_ns_ = 0;
  std::optional<uint32_t> no_imu_reported_boot_;

  std::mutex stop_mutex_;
  std::condition_variable stop_changed_;
  bool stopping_ = false;
  std::thread starter_;
};

// What an absent cube's report says: the device looked for (`selector` as device.id has it:
// an id, an address, or "" for the first free cube), where (the address it was found at, else
// the discovery targets), the link's state and trouble; the camera (`camera_name`, `camera`:
// its state and last failure; nullopt: none configured). One line, for the log.
std::string absence_report(const std::string& selector, const protocol::DiscoveryTargets& targets,
                           const protocol::DeviceClientStats& link, const std::string& camera_name,
                           const std::optional<tracker::CameraInputStatus>& camera,
                           double absent_s);

// Why a device cannot be the cube, from its Hello (faults, capabilities): "reports no IMU
// (fault: IMU missing)", ...; nullopt when it can.
std::optional<std::string> unusable_device_reason(const wire::Hello& hello);

// The tracker the configuration describes: its device, its camera (opened and, when it is a
// camera rather than a recording, reopened on the tracker's camera thread: a camera that is not
// there yet never keeps the cube away), the cube model, the tracker parameters. Throws
// std::runtime_error or std::invalid_argument naming what failed (the device selector, ...).
std::unique_ptr<tracker::Tracker> make_tracker(const LayerConfig& config);

}  // namespace cubexr::driver

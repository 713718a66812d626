// What a recorder sees of a running tracker: every input as the fusion thread received it (raw
// samples, before calibration; camera measurements in C), the device's identity, link changes
// and every published snapshot. Called on the tracker's fusion thread, in the order the
// fusion thread handled them: an implementation must not block or do I/O there (the session
// recorder queues and writes from its own thread).
#pragma once

#include <optional>

#include "core/imu/calibration_store.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/samples.hpp"
#include "core/tracker/camera_input.hpp"
#include "core/tracker/pose_snapshot.hpp"

namespace cubexr::tracker {

class TrackerTap {
 public:
  virtual ~TrackerTap() = default;
  // Once, when the device becomes known, with the calibration the tracker applies (may
  // allocate: called once).
  virtual void on_device(const protocol::DeviceInfo& info,
                         const std::optional<imu::ImuCalibration>& calibration) = 0;
  virtual void on_imu(const protocol::ImuSample& raw) = 0;
  virtual void on_force(const protocol::ForceSample& sample) = 0;
  virtual void on_observation(const CameraObservation& observation) = 0;
  // The link changed (t_ns: the host time the fusion thread noticed).
  virtual void on_link(int64_t t_ns, protocol::LinkState link) = 0;
  virtual void on_snapshot(const PoseSnapshot& snapshot) = 0;
};

}  // namespace cubexr::tracker

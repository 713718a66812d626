// Where the layer's behaviour reads the cube from: the tracker's published snapshots. An
// interface so that the hooks are tested with a scripted cube, and the tracker (threads, a
// socket, a camera) is started away from the application's thread (tracker_host.hpp).
#pragma once

#include <cstdint>

#include "core/tracker/pose_snapshot.hpp"

namespace cubexr::driver {

class CubeSource {
 public:
  virtual ~CubeSource() = default;
  // Any thread, lock-free, allocation-free. Sequence 0 (nothing) until the tracker runs.
  virtual tracker::PoseSnapshot latest() const = 0;
  // latest() extrapolated to host time t_ns (tracker::predict).
  virtual tracker::PoseSnapshot predict(int64_t t_ns) const = 0;
};

// The cube counts as a controller while its IMU streams: something published, not lost, the
// orientation valid. (Its position may still be unknown: the space flags say so.)
inline bool cube_present(const tracker::PoseSnapshot& s) {
  return s.sequence != 0 && s.state != tracker::TrackingState::kLost && s.orientation_valid;
}

}  // namespace cubexr::driver

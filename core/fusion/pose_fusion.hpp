// One interface for the two fusion modes: the seed's reference method (seed_fusion.hpp) and the
// error-state Kalman filter (eskf_fusion.hpp). Single-threaded: the tracker (#5) calls it from
// one thread; add_imu allocates nothing.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/fusion/fusion_types.hpp"

namespace cubexr::fusion {

class PoseFusion {
 public:
  virtual ~PoseFusion() = default;
  virtual std::string_view name() const = 0;

  // One IMU sample. Samples must come in time order; a sample that is not after the previous one
  // or has a NaN is rejected (counted) and changes nothing. A gap longer than the mode's limit is
  // a clock jump: the state restarts and waits for the camera. Returns whether it was used.
  virtual bool add_imu(const ImuSample& sample) = 0;
  // One camera pose, given when it arrives (after the IMU samples up to its arrival). Returns
  // whether it was applied.
  virtual bool add_camera(const CameraPose& pose) = 0;

  // The estimate at the newest IMU sample.
  virtual FusedPose pose() const = 0;
  // The estimate extrapolated (constant angular and linear velocity) to t_ns.
  virtual FusedPose predict(int64_t t_ns) const = 0;

  virtual FusionStats stats() const = 0;
  virtual void reset() = 0;
};

// "eskf" (the default) and "seed".
const std::vector<std::string>& fusion_mode_names();
// Builds a mode with its default parameters and the IMU-to-body transform T_I_M (translation =
// lever arm). lever_arm_known false: the ESKF estimates it from this initial value. Throws
// std::invalid_argument naming the mode for an unknown one.
struct FusionSetup {
  Eigen::Isometry3d T_I_M = Eigen::Isometry3d::Identity();
  bool lever_arm_known = true;
};
std::unique_ptr<PoseFusion> make_pose_fusion(std::string_view mode, const FusionSetup& setup = {});

}  // namespace cubexr::fusion

// The runtime's one simulated device: a khr/simple_controller in the right hand, held still.
// Its grip pose in STAGE is Params::right_grip_in_stage (default 0.2 m right, 1.2 m up, 0.3 m
// forward, identity orientation); its aim pose is 5 cm further forward (-z of the grip) with the
// same orientation; select/click follows Params::select_toggle_ms (default never pressed);
// menu/click is never pressed. The left hand has no device.
#pragma once

#include <optional>

#include "tests/runtime/handles.hpp"
#include "tests/runtime/pose_math.hpp"

namespace cubexr::test_runtime {

// The offset from grip to aim pose (in the grip frame).
inline constexpr double kAimForwardOfGrip_m = 0.05;

struct SourceSample {
  bool present = false;    // false: no device reads that source (the action stays inactive)
  float value = 0.0f;      // booleans are 0 or 1
  XrTime last_change = 0;  // when the value last changed (XrTime)
};

// A boolean/float source's value at host time `now` (XrTime).
SourceSample sample_source(const InstanceObj& instance, const InteractionProfile& profile,
                           unsigned hand, const Component& component, XrTime now);
// A pose source in STAGE, or nothing when no device provides it.
std::optional<Pose> pose_in_stage(const InstanceObj& instance, const InteractionProfile& profile,
                                  unsigned hand, const Component& component);

}  // namespace cubexr::test_runtime

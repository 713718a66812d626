#include "tests/runtime/simulated_controller.hpp"

#include <cmath>

namespace cubexr::test_runtime {
namespace {

bool is_device(const InteractionProfile& profile, unsigned hand) {
  return profile.path == kSimpleController && hand == kRight;
}

}  // namespace

SourceSample sample_source(const InstanceObj& instance, const InteractionProfile& profile,
                           unsigned hand, const Component& component, XrTime now) {
  SourceSample out;
  if (!is_device(profile, hand)) return out;
  out.present = true;
  const int64_t offset = instance.params.time_offset_ns;
  const XrTime appeared = instance.created_ns + offset;
  out.last_change = appeared;
  if (component.suffix == "input/select/click" && instance.params.select_toggle_ms > 0) {
    const int64_t half_period_ns = instance.params.select_toggle_ms * 1'000'000;
    const int64_t phase = (now - appeared) / half_period_ns;
    out.value = (phase % 2) == 1 ? 1.0f : 0.0f;
    out.last_change = appeared + phase * half_period_ns;
  }
  return out;
}

std::optional<Pose> pose_in_stage(const InstanceObj& instance, const InteractionProfile& profile,
                                  unsigned hand, const Component& component) {
  if (!is_device(profile, hand)) return std::nullopt;
  const Pose T_S_grip = from_xr(instance.params.right_grip_in_stage);
  if (component.suffix == "input/grip/pose") return T_S_grip;
  if (component.suffix == "input/aim/pose") {
    Pose T_grip_aim;
    T_grip_aim.p = Eigen::Vector3d(0.0, 0.0, -kAimForwardOfGrip_m);
    return T_S_grip * T_grip_aim;
  }
  return std::nullopt;
}

}  // namespace cubexr::test_runtime

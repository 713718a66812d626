#include "driver/cube_profile.hpp"

#include <array>

namespace cubexr::driver {
namespace {

constexpr const char* kSimple = "/interaction_profiles/khr/simple_controller";
constexpr const char* kIndex = "/interaction_profiles/valve/index_controller";
constexpr const char* kTouch = "/interaction_profiles/oculus/touch_controller";

// One input identifier of a profile, and what answers it for each action type (nullopt: the
// cube cannot give that type there).
struct Row {
  const char* profile;
  const char* component;  // after the hand path
  std::optional<CubeInput> pose;
  std::optional<CubeInput> value;  // float actions
  std::optional<CubeInput> click;  // boolean actions
};

constexpr auto kNone = std::nullopt;
using enum CubeInput;

// Boolean actions on a value take the cube's click (its hysteresis is the runtime-defined
// threshold the specification allows); float actions on a click read 0 or 1.
constexpr std::array kRows = {
    // The cube's own profile.
    Row{kCubeProfilePath, "/input/grip/pose", kGripPose, kNone, kNone},
    Row{kCubeProfilePath, "/input/grip", kGripPose, kNone, kNone},
    Row{kCubeProfilePath, "/input/aim/pose", kAimPose, kNone, kNone},
    Row{kCubeProfilePath, "/input/aim", kAimPose, kNone, kNone},
    Row{kCubeProfilePath, "/input/squeeze/value", kNone, kSqueezeValue, kSqueezeClick},
    Row{kCubeProfilePath, "/input/squeeze/force", kNone, kSqueezeForce, kSqueezeClick},
    Row{kCubeProfilePath, "/input/squeeze/click", kNone, kSqueezeClick, kSqueezeClick},
    Row{kCubeProfilePath, "/input/squeeze", kNone, kSqueezeValue, kSqueezeClick},
    Row{kCubeProfilePath, "/input/select/click", kNone, kSqueezeClick, kSqueezeClick},
    Row{kCubeProfilePath, "/input/select", kNone, kSqueezeClick, kSqueezeClick},
    Row{kCubeProfilePath, "/input/fsr_0/value", kNone, kFsr0, kNone},
    Row{kCubeProfilePath, "/input/fsr_0", kNone, kFsr0, kNone},
    Row{kCubeProfilePath, "/input/fsr_1/value", kNone, kFsr1, kNone},
    Row{kCubeProfilePath, "/input/fsr_1", kNone, kFsr1, kNone},
    Row{kCubeProfilePath, "/input/fsr_2/value", kNone, kFsr2, kNone},
    Row{kCubeProfilePath, "/input/fsr_2", kNone, kFsr2, kNone},
    // khr/simple_controller: no squeeze; its select is the cube's grip click.
    Row{kSimple, "/input/grip/pose", kGripPose, kNone, kNone},
    Row{kSimple, "/input/grip", kGripPose, kNone, kNone},
    Row{kSimple, "/input/aim/pose", kAimPose, kNone, kNone},
    Row{kSimple, "/input/aim", kAimPose, kNone, kNone},
    Row{kSimple, "/input/select/click", kNone, kSqueezeClick, kSqueezeClick},
    Row{kSimple, "/input/select", kNone, kSqueezeClick, kSqueezeClick},
    // valve/index_controller: squeeze value and force as on the Index; the trigger follows the
    // squeeze so that trigger-to-grab applications work too.
    Row{kIndex, "/input/grip/pose", kGripPose, kNone, kNone},
    Row{kIndex, "/input/grip", kGripPose, kNone, kNone},
    Row{kIndex, "/input/aim/pose", kAimPose, kNone, kNone},
    Row{kIndex, "/input/aim", kAimPose, kNone, kNone},
    Row{kIndex, "/input/squeeze/value", kNone, kSqueezeValue, kSqueezeClick},
    Row{kIndex, "/input/squeeze/force", kNone, kSqueezeForce, kSqueezeClick},
    Row{kIndex, "/input/squeeze", kNone, kSqueezeValue, kSqueezeClick},
    Row{kIndex, "/input/trigger/value", kNone, kSqueezeValue, kSqueezeClick},
    Row{kIndex, "/input/trigger/click", kNone, kSqueezeClick, kSqueezeClick},
    Row{kIndex, "/input/trigger", kNone, kSqueezeValue, kSqueezeClick},
    // oculus/touch_controller.
    Row{kTouch, "/input/grip/pose", kGripPose, kNone, kNone},
    Row{kTouch, "/input/grip", kGripPose, kNone, kNone},
    Row{kTouch, "/input/aim/pose", kAimPose, kNone, kNone},
    Row{kTouch, "/input/aim", kAimPose, kNone, kNone},
    Row{kTouch, "/input/squeeze/value", kNone, kSqueezeValue, kSqueezeClick},
    Row{kTouch, "/input/squeeze", kNone, kSqueezeValue, kSqueezeClick},
    Row{kTouch, "/input/trigger/value", kNone, kSqueezeValue, kSqueezeClick},
    Row{kTouch, "/input/trigger", kNone, kSqueezeValue, kSqueezeClick},
};

}  // namespace

const char* to_string(CubeInput input) {
  switch (input) {
    case kGripPose: return "grip_pose";
    case kAimPose: return "aim_pose";
    case kSqueezeValue: return "squeeze_value";
    case kSqueezeForce: return "squeeze_force";
    case kSqueezeClick: return "squeeze_click";
    case kFsr0: return "fsr_0";
    case kFsr1: return "fsr_1";
    case kFsr2: return "fsr_2";
  }
  return "?";
}

bool is_pose(CubeInput input) { return input == kGripPose || input == kAimPose; }

const char* localized_name(CubeInput input) {
  switch (input) {
    case kGripPose: return "Grip pose";
    case kAimPose: return "Aim pose";
    case kSqueezeValue: return "Grip force";
    case kSqueezeForce: return "Grip force above click";
    case kSqueezeClick: return "Grip click";
    case kFsr0: return "Force sensor 1";
    case kFsr1: return "Force sensor 2";
    case kFsr2: return "Force sensor 3";
  }
  return "?";
}

std::optional<CubeInput> cube_input_for(std::string_view profile_path,
                                        std::string_view binding_path, std::string_view hand_path,
                                        ActionKind kind) {
  if (hand_path.empty() || !binding_path.starts_with(hand_path)) return std::nullopt;
  const std::string_view component = binding_path.substr(hand_path.size());
  for (const Row& row : kRows) {
    if (profile_path != row.profile || component != row.component) continue;
    switch (kind) {
      case ActionKind::kPose: return row.pose;
      case ActionKind::kFloat: return row.value;
      case ActionKind::kBoolean: return row.click;
      case ActionKind::kOther: return std::nullopt;
    }
  }
  return std::nullopt;
}

const std::vector<std::string>& emulatable_profiles() {
  static const std::vector<std::string> profiles = {kSimple, kIndex, kTouch};
  return profiles;
}

bool is_cube_profile(std::string_view profile_path) { return profile_path == kCubeProfilePath; }

std::string cube_binding_path(std::string_view hand_path, CubeInput input) {
  for (const Row& row : kRows) {
    if (!is_cube_profile(row.profile)) continue;
    if (row.pose == input || row.value == input) return std::string(hand_path) + row.component;
  }
  return std::string(hand_path) + "/input/squeeze/click";
}

}  // namespace cubexr::driver

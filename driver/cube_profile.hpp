// The cube as an OpenXR controller: its own interaction profile and the standard profiles it
// emulates, as tables of input paths (OpenXR-free strings, matched once at attach time, never on
// the frame path).
//
// /interaction_profiles/cubexr/instrumented_cube, for /user/hand/left and /user/hand/right:
//   /input/grip/pose       the cube's body frame B at its centre (the grip pose)
//   /input/aim/pose        the same pose: a cube has no pointing direction of its own
//   /input/squeeze/value   grip force normalised to the full scale, 0..1
//   /input/squeeze/force   grip force above the click point, 0..1 (as on the Index controller)
//   /input/squeeze/click   squeeze with hysteresis (press 0.6, release 0.4 by default)
//   /input/select/click    the same click: gripping the cube is how one "selects" with it
//   /input/fsr_0/value … /input/fsr_2/value
//                          each force sensor's force normalised to the full scale, 0..1
// The parent paths /input/grip, /input/aim, /input/squeeze and /input/select are accepted too,
// meaning the pose, the value (float action) or the click (boolean action), as the OpenXR
// specification's rule for identifiers without a component.
//
// Emulated profiles (the configured hand only; every other path stays the runtime's):
//   khr/simple_controller    grip/pose, aim/pose; select/click = squeeze click
//   valve/index_controller   grip/pose, aim/pose; squeeze/value, squeeze/force; trigger/value =
//                            squeeze value, trigger/click = squeeze click
//   oculus/touch_controller  grip/pose, aim/pose; squeeze/value; trigger/value = squeeze value
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cubexr::driver {

inline constexpr const char* kCubeProfilePath = "/interaction_profiles/cubexr/instrumented_cube";
inline constexpr int kCubeForceSensors = 3;

// What the cube answers an input with.
enum class CubeInput : uint8_t {
  kGripPose,
  kAimPose,
  kSqueezeValue,
  kSqueezeForce,
  kSqueezeClick,
  kFsr0,
  kFsr1,
  kFsr2,
};
const char* to_string(CubeInput input);
bool is_pose(CubeInput input);
// A localized name for xrGetInputSourceLocalizedName ("Grip force").
const char* localized_name(CubeInput input);

enum class ActionKind : uint8_t { kBoolean, kFloat, kPose, kOther };

// The cube input behind `binding_path` ("/user/hand/right/input/squeeze/value") in `profile_path`
// for an action of `kind`, when `hand_path` ("/user/hand/right") is the cube's hand; nullopt when
// the cube does not answer it (another hand, another component, an action type the input cannot
// give, a profile that is neither the cube's nor emulated).
std::optional<CubeInput> cube_input_for(std::string_view profile_path,
                                        std::string_view binding_path, std::string_view hand_path,
                                        ActionKind kind);

// The profiles that can be emulated (each has a table above).
const std::vector<std::string>& emulatable_profiles();
bool is_cube_profile(std::string_view profile_path);

// The full binding path of `input` in the cube's own profile ("/user/hand/right/input/grip/pose").
std::string cube_binding_path(std::string_view hand_path, CubeInput input);

}  // namespace cubexr::driver

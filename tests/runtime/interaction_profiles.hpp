// The interaction profiles the runtime knows: it accepts suggested bindings for these (and only
// these, XR_ERROR_PATH_UNSUPPORTED otherwise), and its one simulated device is a
// khr/simple_controller in the right hand.
#pragma once

#include <openxr/openxr.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cubexr::test_runtime {

enum class SourceKind { kBoolean, kFloat, kVector2f, kPose, kHaptic };

enum HandMask : unsigned { kLeft = 1u, kRight = 2u, kBoth = 3u };

struct Component {
  unsigned hands;           // HandMask: which of /user/hand/left|right carry it
  std::string_view suffix;  // below the user path, e.g. "input/select/click"
  SourceKind kind;
  std::string_view localized;  // e.g. "Select Button"
};

struct InteractionProfile {
  std::string_view path;  // "/interaction_profiles/khr/simple_controller"
  std::string_view localized;
  std::vector<Component> components;
};

inline constexpr std::string_view kSimpleController = "/interaction_profiles/khr/simple_controller";
inline constexpr std::string_view kLeftHand = "/user/hand/left";
inline constexpr std::string_view kRightHand = "/user/hand/right";

// All known profiles: khr/simple_controller, valve/index_controller, oculus/touch_controller.
const std::vector<InteractionProfile>& known_profiles();
const InteractionProfile* find_profile(std::string_view path);

// A binding path resolved against a profile: the hand and the component. A path naming only an
// identifier ("/user/hand/right/input/select") is resolved per the specification's rule: the
// runtime picks the component that suits the action type (click, then value, for booleans;
// value, then click, for floats; the identifier itself for vector2f, pose for poses).
struct ResolvedSource {
  unsigned hand;  // kLeft or kRight
  const Component* component;
};

// Whether a binding path exists in the profile at all (the suggestion check).
bool profile_supports_path(const InteractionProfile& profile, std::string_view binding_path);
// The component an action of this type reads through that path, or nothing if the types do not
// fit (such a binding is accepted but never active).
std::optional<ResolvedSource> resolve_source(const InteractionProfile& profile,
                                             std::string_view binding_path, XrActionType type);
std::string_view hand_path(unsigned hand);
std::string_view hand_localized(unsigned hand);

}  // namespace cubexr::test_runtime

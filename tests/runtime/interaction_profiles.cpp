#include "tests/runtime/interaction_profiles.hpp"

namespace cubexr::test_runtime {
namespace {

using K = SourceKind;

std::vector<InteractionProfile> make_profiles() {
  std::vector<InteractionProfile> profiles;
  profiles.push_back({kSimpleController,
                      "Simple Controller",
                      {{kBoth, "input/select/click", K::kBoolean, "Select Button"},
                       {kBoth, "input/menu/click", K::kBoolean, "Menu Button"},
                       {kBoth, "input/grip/pose", K::kPose, "Grip Pose"},
                       {kBoth, "input/aim/pose", K::kPose, "Aim Pose"},
                       {kBoth, "output/haptic", K::kHaptic, "Haptics"}}});
  profiles.push_back({"/interaction_profiles/valve/index_controller",
                      "Index Controller",
                      {{kBoth, "input/system/click", K::kBoolean, "System Button"},
                       {kBoth, "input/system/touch", K::kBoolean, "System Button Touch"},
                       {kBoth, "input/a/click", K::kBoolean, "A Button"},
                       {kBoth, "input/a/touch", K::kBoolean, "A Button Touch"},
                       {kBoth, "input/b/click", K::kBoolean, "B Button"},
                       {kBoth, "input/b/touch", K::kBoolean, "B Button Touch"},
                       {kBoth, "input/squeeze/value", K::kFloat, "Squeeze"},
                       {kBoth, "input/squeeze/force", K::kFloat, "Squeeze Force"},
                       {kBoth, "input/trigger/click", K::kBoolean, "Trigger Click"},
                       {kBoth, "input/trigger/value", K::kFloat, "Trigger"},
                       {kBoth, "input/trigger/touch", K::kBoolean, "Trigger Touch"},
                       {kBoth, "input/thumbstick", K::kVector2f, "Thumbstick"},
                       {kBoth, "input/thumbstick/x", K::kFloat, "Thumbstick X"},
                       {kBoth, "input/thumbstick/y", K::kFloat, "Thumbstick Y"},
                       {kBoth, "input/thumbstick/click", K::kBoolean, "Thumbstick Click"},
                       {kBoth, "input/thumbstick/touch", K::kBoolean, "Thumbstick Touch"},
                       {kBoth, "input/trackpad", K::kVector2f, "Trackpad"},
                       {kBoth, "input/trackpad/x", K::kFloat, "Trackpad X"},
                       {kBoth, "input/trackpad/y", K::kFloat, "Trackpad Y"},
                       {kBoth, "input/trackpad/force", K::kFloat, "Trackpad Force"},
                       {kBoth, "input/trackpad/touch", K::kBoolean, "Trackpad Touch"},
                       {kBoth, "input/grip/pose", K::kPose, "Grip Pose"},
                       {kBoth, "input/aim/pose", K::kPose, "Aim Pose"},
                       {kBoth, "output/haptic", K::kHaptic, "Haptics"}}});
  profiles.push_back({"/interaction_profiles/oculus/touch_controller",
                      "Touch Controller",
                      {{kLeft, "input/x/click", K::kBoolean, "X Button"},
                       {kLeft, "input/x/touch", K::kBoolean, "X Button Touch"},
                       {kLeft, "input/y/click", K::kBoolean, "Y Button"},
                       {kLeft, "input/y/touch", K::kBoolean, "Y Button Touch"},
                       {kLeft, "input/menu/click", K::kBoolean, "Menu Button"},
                       {kRight, "input/a/click", K::kBoolean, "A Button"},
                       {kRight, "input/a/touch", K::kBoolean, "A Button Touch"},
                       {kRight, "input/b/click", K::kBoolean, "B Button"},
                       {kRight, "input/b/touch", K::kBoolean, "B Button Touch"},
                       {kRight, "input/system/click", K::kBoolean, "System Button"},
                       {kBoth, "input/squeeze/value", K::kFloat, "Squeeze"},
                       {kBoth, "input/trigger/value", K::kFloat, "Trigger"},
                       {kBoth, "input/trigger/touch", K::kBoolean, "Trigger Touch"},
                       {kBoth, "input/thumbstick", K::kVector2f, "Thumbstick"},
                       {kBoth, "input/thumbstick/x", K::kFloat, "Thumbstick X"},
                       {kBoth, "input/thumbstick/y", K::kFloat, "Thumbstick Y"},
                       {kBoth, "input/thumbstick/click", K::kBoolean, "Thumbstick Click"},
                       {kBoth, "input/thumbstick/touch", K::kBoolean, "Thumbstick Touch"},
                       {kBoth, "input/thumbrest/touch", K::kBoolean, "Thumbrest Touch"},
                       {kBoth, "input/grip/pose", K::kPose, "Grip Pose"},
                       {kBoth, "input/aim/pose", K::kPose, "Aim Pose"},
                       {kBoth, "output/haptic", K::kHaptic, "Haptics"}}});
  return profiles;
}

// Splits "/user/hand/right/input/select/click" into the hand and "input/select/click".
bool split_binding(std::string_view binding, unsigned& hand, std::string_view& rest) {
  for (const unsigned h : {unsigned{kLeft}, unsigned{kRight}}) {
    const std::string_view user = hand_path(h);
    if (binding.size() > user.size() + 1 && binding.substr(0, user.size()) == user &&
        binding[user.size()] == '/') {
      hand = h;
      rest = binding.substr(user.size() + 1);
      return true;
    }
  }
  return false;
}

bool fits(SourceKind kind, XrActionType type) {
  switch (type) {
    case XR_ACTION_TYPE_BOOLEAN_INPUT:
    case XR_ACTION_TYPE_FLOAT_INPUT:
      return kind == K::kBoolean || kind == K::kFloat;  // thresholded or 0/1, per the specification
    case XR_ACTION_TYPE_VECTOR2F_INPUT:
      return kind == K::kVector2f;
    case XR_ACTION_TYPE_POSE_INPUT:
      return kind == K::kPose;
    case XR_ACTION_TYPE_VIBRATION_OUTPUT:
      return kind == K::kHaptic;
    default:
      return false;
  }
}

const Component* exact(const InteractionProfile& profile, unsigned hand, std::string_view rest) {
  for (const Component& c : profile.components) {
    if ((c.hands & hand) != 0 && c.suffix == rest) return &c;
  }
  return nullptr;
}

// The component "<identifier>/<leaf>" for the hand, if the profile has it.
const Component* leaf(const InteractionProfile& profile, unsigned hand, std::string_view identifier,
                      std::string_view leaf_name) {
  for (const Component& c : profile.components) {
    if ((c.hands & hand) == 0 || c.suffix.size() != identifier.size() + 1 + leaf_name.size())
      continue;
    if (c.suffix.substr(0, identifier.size()) == identifier && c.suffix[identifier.size()] == '/' &&
        c.suffix.substr(identifier.size() + 1) == leaf_name) {
      return &c;
    }
  }
  return nullptr;
}

bool is_identifier(const InteractionProfile& profile, unsigned hand, std::string_view rest) {
  for (const Component& c : profile.components) {
    if ((c.hands & hand) != 0 && c.suffix.size() > rest.size() &&
        c.suffix.substr(0, rest.size()) == rest && c.suffix[rest.size()] == '/') {
      return true;
    }
  }
  return false;
}

}  // namespace

const std::vector<InteractionProfile>& known_profiles() {
  static const std::vector<InteractionProfile> profiles = make_profiles();
  return profiles;
}

const InteractionProfile* find_profile(std::string_view path) {
  for (const InteractionProfile& p : known_profiles()) {
    if (p.path == path) return &p;
  }
  return nullptr;
}

bool profile_supports_path(const InteractionProfile& profile, std::string_view binding_path) {
  unsigned hand = 0;
  std::string_view rest;
  if (!split_binding(binding_path, hand, rest)) return false;
  return exact(profile, hand, rest) != nullptr || is_identifier(profile, hand, rest);
}

std::optional<ResolvedSource> resolve_source(const InteractionProfile& profile,
                                             std::string_view binding_path, XrActionType type) {
  unsigned hand = 0;
  std::string_view rest;
  if (!split_binding(binding_path, hand, rest)) return std::nullopt;
  const Component* c = exact(profile, hand, rest);
  if (c == nullptr) {
    // An identifier without component: pick the one the action type reads.
    const std::string_view order_bool[] = {"click", "value", "touch"};
    const std::string_view order_float[] = {"value", "click", "force"};
    const std::string_view order_pose[] = {"pose"};
    const std::string_view* first = nullptr;
    size_t n = 0;
    if (type == XR_ACTION_TYPE_BOOLEAN_INPUT) {
      first = order_bool;
      n = 3;
    } else if (type == XR_ACTION_TYPE_FLOAT_INPUT) {
      first = order_float;
      n = 3;
    } else if (type == XR_ACTION_TYPE_POSE_INPUT) {
      first = order_pose;
      n = 1;
    }
    for (size_t i = 0; i < n && c == nullptr; ++i) c = leaf(profile, hand, rest, first[i]);
  }
  if (c == nullptr || !fits(c->kind, type)) return std::nullopt;
  return ResolvedSource{hand, c};
}

std::string_view hand_path(unsigned hand) {
  return hand == kLeft ? kLeftHand : kRightHand;
}

std::string_view hand_localized(unsigned hand) {
  return hand == kLeft ? "Left Hand" : "Right Hand";
}

}  // namespace cubexr::test_runtime

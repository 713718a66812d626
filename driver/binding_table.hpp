// The application's suggested bindings, per interaction profile: what xrSuggestInteractionProfile
// Bindings said, kept by the layer whether the runtime saw it or not (the cube's own profile is
// unknown to every runtime: the layer keeps it from the runtime and answers it itself).
//
// A later suggestion for the same profile replaces the earlier one, as the OpenXR specification
// says. Paths are kept both as XrPath and as strings (resolved once, at suggestion time), so the
// behaviour can match "/user/hand/right/input/grip/pose" without calling xrPathToString on the
// frame path. Not thread-safe by itself: CubeLayer guards it.
#pragma once

#include <openxr/openxr.h>

#include <string>
#include <vector>

namespace cubexr::driver {

struct SuggestedBinding {
  XrAction action = XR_NULL_HANDLE;
  XrPath binding = XR_NULL_PATH;
  std::string binding_path;  // e.g. "/user/hand/right/input/grip/pose"
};

struct ProfileBindings {
  XrPath profile = XR_NULL_PATH;
  std::string profile_path;  // e.g. "/interaction_profiles/khr/simple_controller"
  std::vector<SuggestedBinding> bindings;
  // The layer kept this suggestion from the runtime (the behaviour answers the profile).
  bool kept_from_runtime = false;
};

class BindingTable {
 public:
  // Replaces the suggestion for profiles.profile.
  void suggest(ProfileBindings profile);

  // nullptr when the application made no suggestion for that profile.
  const ProfileBindings* find(XrPath profile) const;
  const ProfileBindings* find(const std::string& profile_path) const;

  // The binding paths suggested for `action` in `profile` (empty if none).
  std::vector<XrPath> bindings_for(XrPath profile, XrAction action) const;
  // The actions bound to `binding_path` in `profile`.
  std::vector<XrAction> actions_bound_to(XrPath profile, const std::string& binding_path) const;

  // Forgets a destroyed action (its suggestions stay for the other actions).
  void erase_action(XrAction action);

  const std::vector<ProfileBindings>& profiles() const { return profiles_; }
  bool empty() const { return profiles_.empty(); }

 private:
  std::vector<ProfileBindings> profiles_;  // few: a linear search is the fastest map
};

}  // namespace cubexr::driver

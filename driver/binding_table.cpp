#include "driver/binding_table.hpp"

#include <algorithm>

namespace cubexr::driver {

void BindingTable::suggest(ProfileBindings profile) {
  for (ProfileBindings& existing : profiles_) {
    if (existing.profile == profile.profile) {
      existing = std::move(profile);
      return;
    }
  }
  profiles_.push_back(std::move(profile));
}

const ProfileBindings* BindingTable::find(XrPath profile) const {
  for (const ProfileBindings& existing : profiles_) {
    if (existing.profile == profile) return &existing;
  }
  return nullptr;
}

const ProfileBindings* BindingTable::find(const std::string& profile_path) const {
  for (const ProfileBindings& existing : profiles_) {
    if (existing.profile_path == profile_path) return &existing;
  }
  return nullptr;
}

std::vector<XrPath> BindingTable::bindings_for(XrPath profile, XrAction action) const {
  std::vector<XrPath> out;
  if (const ProfileBindings* found = find(profile)) {
    for (const SuggestedBinding& b : found->bindings) {
      if (b.action == action) out.push_back(b.binding);
    }
  }
  return out;
}

std::vector<XrAction> BindingTable::actions_bound_to(XrPath profile,
                                                     const std::string& binding_path) const {
  std::vector<XrAction> out;
  if (const ProfileBindings* found = find(profile)) {
    for (const SuggestedBinding& b : found->bindings) {
      if (b.binding_path == binding_path &&
          std::find(out.begin(), out.end(), b.action) == out.end()) {
        out.push_back(b.action);
      }
    }
  }
  return out;
}

void BindingTable::erase_action(XrAction action) {
  for (ProfileBindings& profile : profiles_) {
    std::erase_if(profile.bindings, [&](const SuggestedBinding& b) { return b.action == action; });
  }
}

}  // namespace cubexr::driver

#include "driver/cube_layer.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "driver/guard.hpp"
#include "driver/layer_log.hpp"

namespace cubexr::driver {

namespace {

std::string bounded_string(const char* text, size_t capacity) {
  return std::string(text, strnlen(text, capacity));
}

}  // namespace

CubeLayer::CubeLayer(InstanceRecord& owner, Registry& registry, std::unique_ptr<LayerHooks> hooks)
    : owner_(owner),
      registry_(registry),
      hooks_(hooks ? std::move(hooks) : std::make_unique<PassThroughHooks>()),
      time_(owner.instance, owner.next.xrConvertTimespecTimeToTimeKHR,
            owner.next.xrConvertTimeToTimespecTimeKHR) {
  guarded("layer hooks", [&] { hooks_->on_layer_ready(*this); });
}

CubeLayer::~CubeLayer() = default;

std::string CubeLayer::path_string(XrPath path) const {
  if (path == XR_NULL_PATH || next().xrPathToString == nullptr) return {};
  uint32_t needed = 0;
  if (XR_FAILED(next().xrPathToString(instance(), path, 0, &needed, nullptr)) || needed == 0) {
    return {};
  }
  std::string text(needed, '\0');
  if (XR_FAILED(next().xrPathToString(instance(), path, needed, &needed, text.data()))) return {};
  text.resize(strnlen(text.c_str(), text.size()));
  return text;
}

// ---- instance --------------------------------------------------------------------------------

XrResult CubeLayer::destroy_instance() noexcept {
  guarded("xrDestroyInstance (hooks)", [&] { hooks_->on_instance_destroying(); });
  return next().xrDestroyInstance(instance());
}

// ---- sessions --------------------------------------------------------------------------------

XrResult CubeLayer::create_session(const XrSessionCreateInfo* info, XrSession* session) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  const XrResult result = next().xrCreateSession(instance(), info, session);
  if (XR_FAILED(result)) return result;
  SessionRecord record;
  const bool recorded = guarded("xrCreateSession", [&] {
    record.handle = *session;
    record.system = info->systemId;
    {
      std::lock_guard lock(state_mutex_);
      sessions_[record.handle] = record;
    }
    registry_.add(record.handle, &owner_);
  });
  if (recorded) guarded("xrCreateSession (hooks)", [&] { hooks_->on_session_created(record); });
  return result;
}

void CubeLayer::forget_session(XrSession session) {
  const auto it = sessions_.find(session);
  if (it == sessions_.end()) return;
  // xrDestroySession destroys the session's spaces with it.
  for (XrSpace space : it->second.spaces) {
    spaces_.erase(space);
    registry_.remove(space);
  }
  sessions_.erase(it);
  registry_.remove(session);
}

XrResult CubeLayer::destroy_session(XrSession session) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  guarded("xrDestroySession (hooks)", [&] { hooks_->on_session_destroying(session); });
  const XrResult result = next().xrDestroySession(session);
  if (XR_SUCCEEDED(result)) {
    guarded("xrDestroySession", [&] {
      std::lock_guard lock(state_mutex_);
      forget_session(session);
    });
  }
  return result;
}

// ---- spaces ----------------------------------------------------------------------------------

XrResult CubeLayer::create_reference_space(XrSession session,
                                           const XrReferenceSpaceCreateInfo* info,
                                           XrSpace* space) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  const XrResult result = next().xrCreateReferenceSpace(session, info, space);
  if (XR_FAILED(result)) return result;
  SpaceRecord record;
  const bool recorded = guarded("xrCreateReferenceSpace", [&] {
    record.handle = *space;
    record.session = session;
    record.kind = SpaceRecord::Kind::kReference;
    record.reference_type = info->referenceSpaceType;
    record.pose = info->poseInReferenceSpace;
    {
      std::lock_guard lock(state_mutex_);
      spaces_[record.handle] = record;
      if (auto it = sessions_.find(session); it != sessions_.end()) {
        it->second.spaces.push_back(record.handle);
      }
    }
    registry_.add(record.handle, &owner_);
  });
  if (recorded)
    guarded("xrCreateReferenceSpace (hooks)", [&] { hooks_->on_space_created(record); });
  return result;
}

XrResult CubeLayer::create_action_space(XrSession session, const XrActionSpaceCreateInfo* info,
                                        XrSpace* space) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  const XrResult result = next().xrCreateActionSpace(session, info, space);
  if (XR_FAILED(result)) return result;
  SpaceRecord record;
  const bool recorded = guarded("xrCreateActionSpace", [&] {
    record.handle = *space;
    record.session = session;
    record.kind = SpaceRecord::Kind::kAction;
    record.action = info->action;
    record.subaction_path = info->subactionPath;
    record.pose = info->poseInActionSpace;
    {
      std::lock_guard lock(state_mutex_);
      spaces_[record.handle] = record;
      if (auto it = sessions_.find(session); it != sessions_.end()) {
        it->second.spaces.push_back(record.handle);
      }
    }
    registry_.add(record.handle, &owner_);
  });
  if (recorded) guarded("xrCreateActionSpace (hooks)", [&] { hooks_->on_space_created(record); });
  return result;
}

XrResult CubeLayer::destroy_space(XrSpace space) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  guarded("xrDestroySpace (hooks)", [&] { hooks_->on_space_destroying(space); });
  const XrResult result = next().xrDestroySpace(space);
  if (XR_SUCCEEDED(result)) {
    guarded("xrDestroySpace", [&] {
      std::lock_guard lock(state_mutex_);
      if (auto it = spaces_.find(space); it != spaces_.end()) {
        if (auto s = sessions_.find(it->second.session); s != sessions_.end()) {
          std::erase(s->second.spaces, space);
        }
        spaces_.erase(it);
      }
      registry_.remove(space);
    });
  }
  return result;
}

// ---- action sets and actions -----------------------------------------------------------------

XrResult CubeLayer::create_action_set(const XrActionSetCreateInfo* info,
                                      XrActionSet* action_set) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  const XrResult result = next().xrCreateActionSet(instance(), info, action_set);
  if (XR_FAILED(result)) return result;
  guarded("xrCreateActionSet", [&] {
    ActionSetRecord record;
    record.handle = *action_set;
    record.name = bounded_string(info->actionSetName, XR_MAX_ACTION_SET_NAME_SIZE);
    record.localized_name =
        bounded_string(info->localizedActionSetName, XR_MAX_LOCALIZED_ACTION_SET_NAME_SIZE);
    record.priority = info->priority;
    {
      std::lock_guard lock(state_mutex_);
      action_sets_[record.handle] = std::move(record);
    }
    registry_.add(*action_set, &owner_);
  });
  return result;
}

XrResult CubeLayer::destroy_action_set(XrActionSet action_set) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  const XrResult result = next().xrDestroyActionSet(action_set);
  if (XR_SUCCEEDED(result)) {
    guarded("xrDestroyActionSet", [&] {
      std::lock_guard lock(state_mutex_);
      // Destroying an action set destroys its actions.
      for (auto it = actions_.begin(); it != actions_.end();) {
        if (it->second.action_set == action_set) {
          bindings_.erase_action(it->first);
          registry_.remove(it->first);
          it = actions_.erase(it);
        } else {
          ++it;
        }
      }
      action_sets_.erase(action_set);
      registry_.remove(action_set);
    });
  }
  return result;
}

XrResult CubeLayer::create_action(XrActionSet action_set, const XrActionCreateInfo* info,
                                  XrAction* action) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  const XrResult result = next().xrCreateAction(action_set, info, action);
  if (XR_FAILED(result)) return result;
  guarded("xrCreateAction", [&] {
    ActionRecord record;
    record.handle = *action;
    record.action_set = action_set;
    record.name = bounded_string(info->actionName, XR_MAX_ACTION_NAME_SIZE);
    record.localized_name =
        bounded_string(info->localizedActionName, XR_MAX_LOCALIZED_ACTION_NAME_SIZE);
    record.type = info->actionType;
    if (info->countSubactionPaths > 0 && info->subactionPaths != nullptr) {
      record.subaction_paths.assign(info->subactionPaths,
                                    info->subactionPaths + info->countSubactionPaths);
    }
    {
      std::lock_guard lock(state_mutex_);
      actions_[record.handle] = std::move(record);
    }
    registry_.add(*action, &owner_);
  });
  return result;
}

XrResult CubeLayer::destroy_action(XrAction action) noexcept {
  std::lock_guard lifecycle(registry_.lifecycle_mutex());
  const XrResult result = next().xrDestroyAction(action);
  if (XR_SUCCEEDED(result)) {
    guarded("xrDestroyAction", [&] {
      std::lock_guard lock(state_mutex_);
      bindings_.erase_action(action);
      actions_.erase(action);
      registry_.remove(action);
    });
  }
  return result;
}

// ---- bindings and attachment -----------------------------------------------------------------

bool CubeLayer::any_session_attached() const {
  return std::any_of(sessions_.begin(), sessions_.end(),
                     [](const auto& entry) { return !entry.second.attached_action_sets.empty(); });
}

XrResult CubeLayer::suggest_interaction_profile_bindings(
    const XrInteractionProfileSuggestedBinding* suggested) noexcept {
  // Read the application's structure only when it is well formed; otherwise the runtime says
  // what is wrong with it, exactly as without the layer.
  const bool readable =
      suggested != nullptr && suggested->type == XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING &&
      (suggested->countSuggestedBindings == 0 || suggested->suggestedBindings != nullptr);
  ProfileBindings profile;
  bool keep = false;
  const bool prepared =
      readable && guarded("xrSuggestInteractionProfileBindings", [&] {
        profile.profile = suggested->interactionProfile;
        profile.profile_path = path_string(suggested->interactionProfile);
        profile.bindings.reserve(suggested->countSuggestedBindings);
        for (uint32_t i = 0; i < suggested->countSuggestedBindings; ++i) {
          const XrActionSuggestedBinding& b = suggested->suggestedBindings[i];
          profile.bindings.push_back({b.action, b.binding, path_string(b.binding)});
        }
        keep = hooks_->keep_from_runtime(profile);
      });
  if (prepared && keep) {
    // The runtime never sees this profile: the layer answers as a runtime would.
    std::lock_guard lock(state_mutex_);
    if (any_session_attached()) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
    profile.kept_from_runtime = true;
    if (guarded("xrSuggestInteractionProfileBindings (keep)",
                [&] { bindings_.suggest(std::move(profile)); })) {
      return XR_SUCCESS;
    }
    // Could not record it: fall through to the runtime, which judges the profile itself.
  }
  const XrResult result = next().xrSuggestInteractionProfileBindings(instance(), suggested);
  if (XR_SUCCEEDED(result) && prepared) {
    guarded("xrSuggestInteractionProfileBindings (record)", [&] {
      std::lock_guard lock(state_mutex_);
      bindings_.suggest(std::move(profile));
    });
  }
  return result;
}

XrResult CubeLayer::attach_session_action_sets(XrSession session,
                                               const XrSessionActionSetsAttachInfo* info) noexcept {
  const XrResult result = next().xrAttachSessionActionSets(session, info);
  if (XR_FAILED(result)) return result;
  SessionRecord copy;
  const bool recorded = guarded("xrAttachSessionActionSets", [&] {
    std::lock_guard lock(state_mutex_);
    auto it = sessions_.find(session);
    if (it == sessions_.end()) return;
    if (info->countActionSets > 0 && info->actionSets != nullptr) {
      it->second.attached_action_sets.assign(info->actionSets,
                                             info->actionSets + info->countActionSets);
    }
    copy = it->second;
  });
  if (recorded && copy.handle != XR_NULL_HANDLE) {
    guarded("xrAttachSessionActionSets (hooks)", [&] { hooks_->on_action_sets_attached(copy); });
  }
  return result;
}

// ---- the frame path --------------------------------------------------------------------------

XrResult CubeLayer::sync_actions(XrSession session, const XrActionsSyncInfo* info) noexcept {
  XrResult result = next().xrSyncActions(session, info);
  if (info != nullptr) {
    guarded("xrSyncActions", [&] { hooks_->after_sync_actions(session, *info, result); });
  }
  return result;
}

namespace {

// The shared shape of the four xrGetActionState* intercepts.
template <typename State, typename Next, typename Hooks>
XrResult get_action_state(const char* where, Next next, Hooks& hooks, XrSession session,
                          const XrActionStateGetInfo* info, State* state) noexcept {
  XrResult result = next(session, info, state);
  if (info != nullptr && state != nullptr) {
    guarded(where, [&] { hooks.after_get_action_state(session, *info, *state, result); });
  }
  return result;
}

}  // namespace

XrResult CubeLayer::get_action_state_boolean(XrSession session, const XrActionStateGetInfo* info,
                                             XrActionStateBoolean* state) noexcept {
  return get_action_state("xrGetActionStateBoolean", next().xrGetActionStateBoolean, *hooks_,
                          session, info, state);
}

XrResult CubeLayer::get_action_state_float(XrSession session, const XrActionStateGetInfo* info,
                                           XrActionStateFloat* state) noexcept {
  return get_action_state("xrGetActionStateFloat", next().xrGetActionStateFloat, *hooks_, session,
                          info, state);
}

XrResult CubeLayer::get_action_state_vector2f(XrSession session, const XrActionStateGetInfo* info,
                                              XrActionStateVector2f* state) noexcept {
  return get_action_state("xrGetActionStateVector2f", next().xrGetActionStateVector2f, *hooks_,
                          session, info, state);
}

XrResult CubeLayer::get_action_state_pose(XrSession session, const XrActionStateGetInfo* info,
                                          XrActionStatePose* state) noexcept {
  return get_action_state("xrGetActionStatePose", next().xrGetActionStatePose, *hooks_, session,
                          info, state);
}

XrResult CubeLayer::locate_space(XrSpace space, XrSpace base_space, XrTime time,
                                 XrSpaceLocation* location) noexcept {
  XrResult result = next().xrLocateSpace(space, base_space, time, location);
  if (location != nullptr) {
    guarded("xrLocateSpace",
            [&] { hooks_->after_locate_space(space, base_space, time, *location, result); });
  }
  return result;
}

XrResult CubeLayer::get_current_interaction_profile(XrSession session, XrPath top_level_user_path,
                                                    XrInteractionProfileState* state) noexcept {
  XrResult result = next().xrGetCurrentInteractionProfile(session, top_level_user_path, state);
  if (state != nullptr) {
    guarded("xrGetCurrentInteractionProfile", [&] {
      hooks_->after_get_current_interaction_profile(session, top_level_user_path, *state, result);
    });
  }
  return result;
}

XrResult CubeLayer::poll_event(XrEventDataBuffer* event) noexcept {
  if (event != nullptr && event->type == XR_TYPE_EVENT_DATA_BUFFER) {
    bool delivered = false;
    guarded("xrPollEvent (hooks)", [&] { delivered = hooks_->next_event(*event); });
    if (delivered) return XR_SUCCESS;
  }
  XrResult result = next().xrPollEvent(instance(), event);
  if (event != nullptr) {
    guarded("xrPollEvent", [&] { hooks_->after_poll_event(*event, result); });
  }
  return result;
}

namespace {

// The two-call idiom of the OpenXR specification for a list the layer assembled.
template <typename T>
XrResult answer_list(const T* items, size_t n, uint32_t capacity, uint32_t* count, T* out) {
  if (count == nullptr) return XR_ERROR_VALIDATION_FAILURE;
  *count = static_cast<uint32_t>(n);
  if (capacity == 0) return XR_SUCCESS;
  if (capacity < n) return XR_ERROR_SIZE_INSUFFICIENT;
  if (out == nullptr) return XR_ERROR_VALIDATION_FAILURE;
  std::copy(items, items + n, out);
  return XR_SUCCESS;
}

}  // namespace

XrResult CubeLayer::enumerate_bound_sources_for_action(
    XrSession session, const XrBoundSourcesForActionEnumerateInfo* info, uint32_t capacity,
    uint32_t* count, XrPath* sources) noexcept {
  // The runtime validates the call (and counts its own sources) first.
  uint32_t runtime_count = 0;
  const XrResult counted =
      next().xrEnumerateBoundSourcesForAction(session, info, 0, &runtime_count, nullptr);
  if (XR_FAILED(counted) || count == nullptr) {
    return next().xrEnumerateBoundSourcesForAction(session, info, capacity, count, sources);
  }
  std::vector<XrPath> answer;
  bool changed = false;
  guarded("xrEnumerateBoundSourcesForAction", [&] {
    std::vector<XrPath> runtime(runtime_count);
    if (runtime_count > 0 &&
        XR_FAILED(next().xrEnumerateBoundSourcesForAction(session, info, runtime_count,
                                                          &runtime_count, runtime.data()))) {
      return;  // the runtime's own answer below
    }
    runtime.resize(runtime_count);
    changed = hooks_->bound_sources(session, info->action, runtime, answer);
  });
  if (!changed) {
    return next().xrEnumerateBoundSourcesForAction(session, info, capacity, count, sources);
  }
  return answer_list(answer.data(), answer.size(), capacity, count, sources);
}

XrResult CubeLayer::get_input_source_localized_name(XrSession session,
                                                    const XrInputSourceLocalizedNameGetInfo* info,
                                                    uint32_t capacity, uint32_t* count,
                                                    char* buffer) noexcept {
  std::string name;
  bool ours = false;
  if (info != nullptr && info->type == XR_TYPE_INPUT_SOURCE_LOCALIZED_NAME_GET_INFO &&
      info->whichComponents != 0 && count != nullptr) {
    guarded("xrGetInputSourceLocalizedName",
            [&] { ours = hooks_->input_source_name(session, *info, name); });
  }
  if (!ours) {
    return next().xrGetInputSourceLocalizedName(session, info, capacity, count, buffer);
  }
  return answer_list(name.c_str(), name.size() + 1, capacity, count, buffer);
}

// ---- bookkeeping queries ---------------------------------------------------------------------

std::optional<SessionRecord> CubeLayer::session(XrSession handle) const {
  std::lock_guard lock(state_mutex_);
  auto it = sessions_.find(handle);
  if (it == sessions_.end()) return std::nullopt;
  return it->second;
}

std::optional<SpaceRecord> CubeLayer::space(XrSpace handle) const {
  std::lock_guard lock(state_mutex_);
  auto it = spaces_.find(handle);
  if (it == spaces_.end()) return std::nullopt;
  return it->second;
}

std::optional<ActionSetRecord> CubeLayer::action_set(XrActionSet handle) const {
  std::lock_guard lock(state_mutex_);
  auto it = action_sets_.find(handle);
  if (it == action_sets_.end()) return std::nullopt;
  return it->second;
}

std::optional<ActionRecord> CubeLayer::action(XrAction handle) const {
  std::lock_guard lock(state_mutex_);
  auto it = actions_.find(handle);
  if (it == actions_.end()) return std::nullopt;
  return it->second;
}

std::vector<XrSession> CubeLayer::sessions() const {
  std::lock_guard lock(state_mutex_);
  std::vector<XrSession> out;
  out.reserve(sessions_.size());
  for (const auto& entry : sessions_) out.push_back(entry.first);
  return out;
}

std::vector<ActionRecord> CubeLayer::actions_of(XrActionSet action_set) const {
  std::lock_guard lock(state_mutex_);
  std::vector<ActionRecord> out;
  for (const auto& entry : actions_) {
    if (entry.second.action_set == action_set) out.push_back(entry.second);
  }
  return out;
}

BindingTable CubeLayer::bindings() const {
  std::lock_guard lock(state_mutex_);
  return bindings_;
}

}  // namespace cubexr::driver

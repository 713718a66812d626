// Action sets, actions, suggested bindings, attachment, xrSyncActions and the action-state queries.
// Bindings are fixed at attach time: the runtime's device is a khr/simple_controller, so only the
// application's suggestions for that profile become active (suggestions for the other known
// profiles are validated and kept, but no device reads them). The interaction profile becomes
// current, with XrEventDataInteractionProfileChanged, at the first xrSyncActions after attach.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "tests/runtime/api.hpp"
#include "tests/runtime/guard.hpp"
#include "tests/runtime/handles.hpp"
#include "tests/runtime/host_clock.hpp"
#include "tests/runtime/session_events.hpp"
#include "tests/runtime/simulated_controller.hpp"

namespace cubexr::test_runtime {
namespace {

// A float source read by a boolean action counts as pressed from this value on.
constexpr float kBooleanThreshold = 0.5f;

XrResult check_name(const char* name, size_t capacity) {
  const size_t n = ::strnlen(name, capacity);
  if (n == capacity || !is_well_formed_name(std::string_view(name, n)))
    return XR_ERROR_PATH_FORMAT_INVALID;
  return XR_SUCCESS;
}

XrResult check_localized(const char* name, size_t capacity) {
  const size_t n = ::strnlen(name, capacity);
  if (n == 0 || n == capacity) return XR_ERROR_LOCALIZED_NAME_INVALID;
  return XR_SUCCESS;
}

bool is_action_type(XrActionType t) {
  return t == XR_ACTION_TYPE_BOOLEAN_INPUT || t == XR_ACTION_TYPE_FLOAT_INPUT ||
         t == XR_ACTION_TYPE_VECTOR2F_INPUT || t == XR_ACTION_TYPE_POSE_INPUT ||
         t == XR_ACTION_TYPE_VIBRATION_OUTPUT;
}

bool contains(const std::vector<XrActionSet>& sets, XrActionSet s) {
  return std::find(sets.begin(), sets.end(), s) != sets.end();
}

// The checks shared by every per-action query on a session: a live action of the session's
// instance, whose set is attached to the session, and a subaction path the action declared.
XrResult check_session_action(const SessionObj& session, XrAction handle, XrPath subaction,
                              const ActionObj** out) {
  Registry& r = registry();
  const ActionObj* action = r.action(handle);
  if (action == nullptr || action->instance != session.instance) return XR_ERROR_HANDLE_INVALID;
  if (!contains(session.attached, action->action_set)) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
  if (subaction != XR_NULL_PATH) {
    if (r.instance(session.instance)->paths.lookup(subaction) == nullptr)
      return XR_ERROR_PATH_INVALID;
    const auto& subs = action->subaction_paths;
    if (std::find(subs.begin(), subs.end(), subaction) == subs.end())
      return XR_ERROR_PATH_UNSUPPORTED;
  }
  *out = action;
  return XR_SUCCESS;
}

const ActionStateSnapshot& snapshot_of(const SessionObj& session, XrAction action,
                                       XrPath subaction) {
  static const ActionStateSnapshot kInactive;
  const auto a = session.action_states.find(handle_value(action));
  if (a == session.action_states.end()) return kInactive;
  const auto s = a->second.find(subaction);
  return s == a->second.end() ? kInactive : s->second;
}

// The value of one action for one subaction filter, read from its active bindings at `now`.
ActionStateSnapshot evaluate(const InstanceObj& inst, const SessionObj& session,
                             const ActionObj& action, const std::string* subaction_filter,
                             const std::vector<std::string>& active_hands, XrTime now) {
  ActionStateSnapshot out;
  if (session.bound_profile == nullptr) return out;
  float best = 0.0f;
  for (const ActiveBinding& b : session.bindings) {
    if (b.action != action.handle) continue;
    const std::string_view hand = hand_path(b.source.hand);
    if (subaction_filter != nullptr && *subaction_filter != hand) continue;
    if (!active_hands.empty() &&
        std::find(active_hands.begin(), active_hands.end(), hand) == active_hands.end())
      continue;
    const Component& c = *b.source.component;
    if (action.type == XR_ACTION_TYPE_POSE_INPUT) {
      if (!pose_in_stage(inst, *session.bound_profile, b.source.hand, c)) continue;
      if (!out.active) {  // the first suggested pose binding wins
        out.active = true;
        out.pose_component = &c;
        out.pose_hand = b.source.hand;
      }
      continue;
    }
    if (action.type == XR_ACTION_TYPE_VIBRATION_OUTPUT ||
        action.type == XR_ACTION_TYPE_VECTOR2F_INPUT) {
      // The simulated controller has a haptic output but no 2-D input; neither has a state to read.
      if (action.type == XR_ACTION_TYPE_VIBRATION_OUTPUT && c.kind == SourceKind::kHaptic &&
          session.bound_profile->path == kSimpleController && b.source.hand == kRight) {
        out.active = true;
      }
      continue;
    }
    const SourceSample sample = sample_source(inst, *session.bound_profile, b.source.hand, c, now);
    if (!sample.present) continue;
    out.active = true;
    out.last_change = std::max(out.last_change, sample.last_change);
    best = std::max(best, std::abs(sample.value));  // several sources: the largest magnitude wins
  }
  out.float_value = best;
  out.bool_value = best >= kBooleanThreshold;
  return out;
}

bool same_value(const ActionStateSnapshot& a, const ActionStateSnapshot& b, XrActionType type) {
  switch (type) {
    case XR_ACTION_TYPE_BOOLEAN_INPUT:
      return a.bool_value == b.bool_value;
    case XR_ACTION_TYPE_FLOAT_INPUT:
      return a.float_value == b.float_value;
    case XR_ACTION_TYPE_VECTOR2F_INPUT:
      return a.vector_value.x == b.vector_value.x && a.vector_value.y == b.vector_value.y;
    default:
      return true;
  }
}

}  // namespace

XRAPI_ATTR XrResult XRAPI_CALL create_action_set(XrInstance instance,
                                                 const XrActionSetCreateInfo* createInfo,
                                                 XrActionSet* actionSet) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    Registry& r = registry();
    if (r.instance(instance) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(createInfo, XR_TYPE_ACTION_SET_CREATE_INFO) || actionSet == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (const XrResult e = check_name(createInfo->actionSetName, XR_MAX_ACTION_SET_NAME_SIZE);
        e != XR_SUCCESS)
      return e;
    if (const XrResult e = check_localized(createInfo->localizedActionSetName,
                                           XR_MAX_LOCALIZED_ACTION_SET_NAME_SIZE);
        e != XR_SUCCESS) {
      return e;
    }
    for (const ActionSetObj* other : r.action_sets_of(instance)) {
      if (other->name == createInfo->actionSetName) return XR_ERROR_NAME_DUPLICATED;
      if (other->localized == createInfo->localizedActionSetName)
        return XR_ERROR_LOCALIZED_NAME_DUPLICATED;
    }
    ActionSetObj& set = r.add_action_set();
    set.instance = instance;
    set.name = createInfo->actionSetName;
    set.localized = createInfo->localizedActionSetName;
    set.priority = createInfo->priority;
    *actionSet = set.handle;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL destroy_action_set(XrActionSet actionSet) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().action_set(actionSet) == nullptr) return XR_ERROR_HANDLE_INVALID;
    registry().destroy_action_set(actionSet);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL create_action(XrActionSet actionSet,
                                             const XrActionCreateInfo* createInfo,
                                             XrAction* action) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    Registry& r = registry();
    ActionSetObj* set = r.action_set(actionSet);
    if (set == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(createInfo, XR_TYPE_ACTION_CREATE_INFO) || action == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (!is_action_type(createInfo->actionType)) return XR_ERROR_VALIDATION_FAILURE;
    if (createInfo->countSubactionPaths > 0 && createInfo->subactionPaths == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (set->attached) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
    if (const XrResult e = check_name(createInfo->actionName, XR_MAX_ACTION_NAME_SIZE);
        e != XR_SUCCESS)
      return e;
    if (const XrResult e =
            check_localized(createInfo->localizedActionName, XR_MAX_LOCALIZED_ACTION_NAME_SIZE);
        e != XR_SUCCESS) {
      return e;
    }
    const PathTable& paths = r.instance(set->instance)->paths;
    std::vector<XrPath> subs;
    for (uint32_t i = 0; i < createInfo->countSubactionPaths; ++i) {
      const XrPath p = createInfo->subactionPaths[i];
      const std::string* text = paths.lookup(p);
      if (text == nullptr) return XR_ERROR_PATH_INVALID;
      if (!is_top_level_user_path(*text)) return XR_ERROR_PATH_UNSUPPORTED;
      if (std::find(subs.begin(), subs.end(), p) != subs.end())
        return XR_ERROR_PATH_UNSUPPORTED;  // listed twice
      subs.push_back(p);
    }
    for (const XrAction other_handle : set->actions) {
      const ActionObj* other = r.action(other_handle);
      if (other->name == createInfo->actionName) return XR_ERROR_NAME_DUPLICATED;
      if (other->localized == createInfo->localizedActionName)
        return XR_ERROR_LOCALIZED_NAME_DUPLICATED;
    }
    ActionObj& a = r.add_action();
    a.instance = set->instance;
    a.action_set = actionSet;
    a.name = createInfo->actionName;
    a.localized = createInfo->localizedActionName;
    a.type = createInfo->actionType;
    a.subaction_paths = std::move(subs);
    set->actions.push_back(a.handle);
    *action = a.handle;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL destroy_action(XrAction action) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().action(action) == nullptr) return XR_ERROR_HANDLE_INVALID;
    registry().destroy_action(action);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL suggest_interaction_profile_bindings(
    XrInstance instance, const XrInteractionProfileSuggestedBinding* suggestedBindings) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    Registry& r = registry();
    InstanceObj* inst = r.instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(suggestedBindings, XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING))
      return XR_ERROR_VALIDATION_FAILURE;
    if (suggestedBindings->countSuggestedBindings == 0 ||
        suggestedBindings->suggestedBindings == nullptr) {
      return XR_ERROR_VALIDATION_FAILURE;
    }
    const std::string* profile_path = inst->paths.lookup(suggestedBindings->interactionProfile);
    if (profile_path == nullptr) return XR_ERROR_PATH_INVALID;
    const InteractionProfile* profile = find_profile(*profile_path);
    if (profile == nullptr)
      return XR_ERROR_PATH_UNSUPPORTED;  // a profile this runtime does not know
    std::vector<SuggestedBinding> accepted;
    bool any_attached = false;
    for (uint32_t i = 0; i < suggestedBindings->countSuggestedBindings; ++i) {
      const XrActionSuggestedBinding& b = suggestedBindings->suggestedBindings[i];
      const ActionObj* action = r.action(b.action);
      if (action == nullptr || action->instance != instance) return XR_ERROR_HANDLE_INVALID;
      const std::string* binding = inst->paths.lookup(b.binding);
      if (binding == nullptr) return XR_ERROR_PATH_INVALID;
      if (!profile_supports_path(*profile, *binding)) return XR_ERROR_PATH_UNSUPPORTED;
      if (!action->subaction_paths.empty()) {
        // A binding must lie below one of the action's subaction paths.
        bool below = false;
        for (const XrPath sub : action->subaction_paths) {
          const std::string& s = *inst->paths.lookup(sub);
          below = below || (binding->size() > s.size() && binding->compare(0, s.size(), s) == 0 &&
                            (*binding)[s.size()] == '/');
        }
        if (!below) return XR_ERROR_PATH_UNSUPPORTED;
      }
      any_attached = any_attached || r.action_set(action->action_set)->attached;
      accepted.push_back({b.action, b.binding});
    }
    if (any_attached) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
    inst->suggested[profile] = std::move(accepted);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL
attach_session_action_sets(XrSession session, const XrSessionActionSetsAttachInfo* attachInfo) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    Registry& r = registry();
    SessionObj* s = r.session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(attachInfo, XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO))
      return XR_ERROR_VALIDATION_FAILURE;
    if (attachInfo->countActionSets == 0 || attachInfo->actionSets == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    std::vector<XrActionSet> sets;
    for (uint32_t i = 0; i < attachInfo->countActionSets; ++i) {
      const ActionSetObj* set = r.action_set(attachInfo->actionSets[i]);
      if (set == nullptr || set->instance != s->instance) return XR_ERROR_HANDLE_INVALID;
      if (!contains(sets, set->handle)) sets.push_back(set->handle);
    }
    if (!s->attached.empty()) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
    InstanceObj& inst = *r.instance(s->instance);
    s->attached = sets;
    for (const XrActionSet h : sets) r.action_set(h)->attached = true;
    // Fix the bindings now: the device is a simple controller.
    const InteractionProfile* simple = find_profile(kSimpleController);
    const auto suggestion = inst.suggested.find(simple);
    s->bindings.clear();
    if (suggestion != inst.suggested.end()) {
      for (const SuggestedBinding& b : suggestion->second) {
        const ActionObj* action = r.action(b.action);
        if (action == nullptr || !contains(sets, action->action_set)) continue;
        const auto source = resolve_source(*simple, *inst.paths.lookup(b.path), action->type);
        if (source) s->bindings.push_back({b.action, b.path, *source});
      }
    }
    s->bound_profile = s->bindings.empty() ? nullptr : simple;
    for (const XrActionSet h : sets) {
      for (const XrAction a : r.action_set(h)->actions) {
        auto& states = s->action_states[handle_value(a)];
        states[XR_NULL_PATH] = {};
        for (const XrPath sub : r.action(a)->subaction_paths) states[sub] = {};
      }
    }
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL get_current_interaction_profile(
    XrSession session, XrPath topLevelUserPath, XrInteractionProfileState* interactionProfile) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(interactionProfile, XR_TYPE_INTERACTION_PROFILE_STATE))
      return XR_ERROR_VALIDATION_FAILURE;
    InstanceObj& inst = *registry().instance(s->instance);
    const std::string* user = inst.paths.lookup(topLevelUserPath);
    if (user == nullptr) return XR_ERROR_PATH_INVALID;
    if (!is_top_level_user_path(*user)) return XR_ERROR_PATH_UNSUPPORTED;
    if (s->attached.empty()) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
    const bool has_profile =
        s->profile_reported && s->bound_profile != nullptr && *user == kRightHand;
    interactionProfile->interactionProfile =
        has_profile ? inst.paths.intern(s->bound_profile->path) : XR_NULL_PATH;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL sync_actions(XrSession session, const XrActionsSyncInfo* syncInfo) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    Registry& r = registry();
    SessionObj* s = r.session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(syncInfo, XR_TYPE_ACTIONS_SYNC_INFO)) return XR_ERROR_VALIDATION_FAILURE;
    if (syncInfo->countActiveActionSets > 0 && syncInfo->activeActionSets == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    InstanceObj& inst = *r.instance(s->instance);
    // Which sets are active, and for which hands (empty: all).
    std::map<XrActionSet, std::vector<std::string>> active;
    for (uint32_t i = 0; i < syncInfo->countActiveActionSets; ++i) {
      const XrActiveActionSet& a = syncInfo->activeActionSets[i];
      const ActionSetObj* set = r.action_set(a.actionSet);
      if (set == nullptr || set->instance != s->instance) return XR_ERROR_HANDLE_INVALID;
      if (!contains(s->attached, a.actionSet)) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
      auto& hands = active[a.actionSet];
      if (a.subactionPath == XR_NULL_PATH) {
        hands.assign(1, std::string());  // marker: every hand
        continue;
      }
      const std::string* text = inst.paths.lookup(a.subactionPath);
      if (text == nullptr) return XR_ERROR_PATH_INVALID;
      bool declared = false;
      for (const XrAction h : set->actions) {
        const auto& subs = r.action(h)->subaction_paths;
        declared = declared || std::find(subs.begin(), subs.end(), a.subactionPath) != subs.end();
      }
      if (!is_top_level_user_path(*text) || !declared) return XR_ERROR_PATH_UNSUPPORTED;
      if (hands.empty() || !hands.front().empty()) hands.push_back(*text);
    }
    if (s->attached.empty()) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
    if (!s->profile_reported) {
      s->profile_reported = true;
      if (s->bound_profile != nullptr) queue_interaction_profile_changed(inst, *s);
    }
    const bool focused = s->state == XR_SESSION_STATE_FOCUSED;
    const XrTime now = xr_now(inst.params.time_offset_ns);
    for (auto& [action_id, states] : s->action_states) {
      const ActionObj* action =
          r.action(reinterpret_cast<XrAction>(static_cast<uintptr_t>(action_id)));
      if (action == nullptr) continue;
      const auto set_entry = active.find(action->action_set);
      std::vector<std::string> hands;
      if (set_entry != active.end() && !set_entry->second.front().empty())
        hands = set_entry->second;
      for (auto& [sub, snapshot] : states) {
        ActionStateSnapshot next;
        if (focused && set_entry != active.end()) {
          next = evaluate(inst, *s, *action, sub == XR_NULL_PATH ? nullptr : inst.paths.lookup(sub),
                          hands, now);
        }
        if (next.active) {
          next.changed = snapshot.active && !same_value(snapshot, next, action->type);
          if (snapshot.active && !next.changed) next.last_change = snapshot.last_change;
        } else {
          next.last_change = 0;
        }
        snapshot = next;
      }
    }
    return focused ? XR_SUCCESS : XR_SESSION_NOT_FOCUSED;
  });
}

namespace {
// The checks every xrGetActionState* makes (handles, structure types, the action's session and
// type), then `fill(snapshot)` under the registry lock.
template <typename State, typename Fill>
XrResult get_action_state(XrSession session, const XrActionStateGetInfo* getInfo, State* state,
                          XrStructureType state_type, XrActionType action_type, Fill fill) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(getInfo, XR_TYPE_ACTION_STATE_GET_INFO) || !has_type(state, state_type)) {
      return XR_ERROR_VALIDATION_FAILURE;
    }
    const ActionObj* action = nullptr;
    if (const XrResult e =
            check_session_action(*s, getInfo->action, getInfo->subactionPath, &action);
        e != XR_SUCCESS) {
      return e;
    }
    if (action->type != action_type) return XR_ERROR_ACTION_TYPE_MISMATCH;
    const ActionStateSnapshot& snap = snapshot_of(*s, getInfo->action, getInfo->subactionPath);
    state->isActive = snap.active ? XR_TRUE : XR_FALSE;
    fill(snap);
    return XR_SUCCESS;
  });
}

// The value, changedSinceLastSync and lastChangeTime of the boolean, float and 2-D states.
template <typename State, typename Value>
void set_changed(State* state, const ActionStateSnapshot& snap, Value value) {
  state->currentState = value;
  state->changedSinceLastSync = snap.changed ? XR_TRUE : XR_FALSE;
  state->lastChangeTime = snap.last_change;
}
}  // namespace

XRAPI_ATTR XrResult XRAPI_CALL get_action_state_boolean(XrSession session,
                                                        const XrActionStateGetInfo* getInfo,
                                                        XrActionStateBoolean* state) {
  return get_action_state(session, getInfo, state, XR_TYPE_ACTION_STATE_BOOLEAN,
                          XR_ACTION_TYPE_BOOLEAN_INPUT, [&](const ActionStateSnapshot& snap) {
                            set_changed(state, snap, snap.bool_value ? XR_TRUE : XR_FALSE);
                          });
}

XRAPI_ATTR XrResult XRAPI_CALL get_action_state_float(XrSession session,
                                                      const XrActionStateGetInfo* getInfo,
                                                      XrActionStateFloat* state) {
  return get_action_state(session, getInfo, state, XR_TYPE_ACTION_STATE_FLOAT,
                          XR_ACTION_TYPE_FLOAT_INPUT, [&](const ActionStateSnapshot& snap) {
                            set_changed(state, snap, snap.float_value);
                          });
}

XRAPI_ATTR XrResult XRAPI_CALL get_action_state_vector2f(XrSession session,
                                                         const XrActionStateGetInfo* getInfo,
                                                         XrActionStateVector2f* state) {
  return get_action_state(session, getInfo, state, XR_TYPE_ACTION_STATE_VECTOR2F,
                          XR_ACTION_TYPE_VECTOR2F_INPUT, [&](const ActionStateSnapshot& snap) {
                            set_changed(state, snap, snap.vector_value);
                          });
}

XRAPI_ATTR XrResult XRAPI_CALL get_action_state_pose(XrSession session,
                                                     const XrActionStateGetInfo* getInfo,
                                                     XrActionStatePose* state) {
  return get_action_state(session, getInfo, state, XR_TYPE_ACTION_STATE_POSE,
                          XR_ACTION_TYPE_POSE_INPUT, [](const ActionStateSnapshot&) {});
}

XRAPI_ATTR XrResult XRAPI_CALL enumerate_bound_sources_for_action(
    XrSession session, const XrBoundSourcesForActionEnumerateInfo* enumerateInfo,
    uint32_t sourceCapacityInput, uint32_t* sourceCountOutput, XrPath* sources) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(enumerateInfo, XR_TYPE_BOUND_SOURCES_FOR_ACTION_ENUMERATE_INFO))
      return XR_ERROR_VALIDATION_FAILURE;
    const ActionObj* action = nullptr;
    if (const XrResult e = check_session_action(*s, enumerateInfo->action, XR_NULL_PATH, &action);
        e != XR_SUCCESS) {
      return e;
    }
    InstanceObj& inst = *registry().instance(s->instance);
    std::vector<XrPath> out;
    if (s->profile_reported && s->bound_profile != nullptr) {
      for (const ActiveBinding& b : s->bindings) {
        if (b.action != action->handle || b.source.hand != kRight)
          continue;  // only the right hand has a device
        std::string full(hand_path(b.source.hand));
        full += '/';
        full += b.source.component->suffix;
        const XrPath p = inst.paths.intern(full);
        if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
      }
    }
    return write_array(out, sourceCapacityInput, sourceCountOutput, sources);
  });
}

XRAPI_ATTR XrResult XRAPI_CALL get_input_source_localized_name(
    XrSession session, const XrInputSourceLocalizedNameGetInfo* getInfo,
    uint32_t bufferCapacityInput, uint32_t* bufferCountOutput, char* buffer) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(getInfo, XR_TYPE_INPUT_SOURCE_LOCALIZED_NAME_GET_INFO))
      return XR_ERROR_VALIDATION_FAILURE;
    constexpr XrInputSourceLocalizedNameFlags kAll =
        XR_INPUT_SOURCE_LOCALIZED_NAME_USER_PATH_BIT |
        XR_INPUT_SOURCE_LOCALIZED_NAME_INTERACTION_PROFILE_BIT |
        XR_INPUT_SOURCE_LOCALIZED_NAME_COMPONENT_BIT;
    if (getInfo->whichComponents == 0 || (getInfo->whichComponents & ~kAll) != 0)
      return XR_ERROR_VALIDATION_FAILURE;
    if (s->attached.empty()) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
    const InstanceObj& inst = *registry().instance(s->instance);
    const std::string* source = inst.paths.lookup(getInfo->sourcePath);
    if (source == nullptr) return XR_ERROR_PATH_INVALID;
    // A source is a bound component path: "<hand>/<component>" of the current profile.
    const InteractionProfile* profile = s->profile_reported ? s->bound_profile : nullptr;
    const Component* component = nullptr;
    unsigned hand = 0;
    if (profile != nullptr) {
      for (const unsigned h : {unsigned{kLeft}, unsigned{kRight}}) {
        const std::string_view user = hand_path(h);
        if (source->size() <= user.size() + 1 || source->compare(0, user.size(), user) != 0 ||
            (*source)[user.size()] != '/') {
          continue;
        }
        const std::string_view rest = std::string_view(*source).substr(user.size() + 1);
        for (const Component& c : profile->components) {
          if ((c.hands & h) != 0 && c.suffix == rest) {
            component = &c;
            hand = h;
          }
        }
      }
    }
    if (component == nullptr) return XR_ERROR_PATH_UNSUPPORTED;
    std::string name;
    const auto append = [&name](std::string_view part) {
      if (!name.empty()) name += ' ';
      name += part;
    };
    if (getInfo->whichComponents & XR_INPUT_SOURCE_LOCALIZED_NAME_USER_PATH_BIT)
      append(hand_localized(hand));
    if (getInfo->whichComponents & XR_INPUT_SOURCE_LOCALIZED_NAME_INTERACTION_PROFILE_BIT)
      append(profile->localized);
    if (getInfo->whichComponents & XR_INPUT_SOURCE_LOCALIZED_NAME_COMPONENT_BIT)
      append(component->localized);
    return write_string(name, bufferCapacityInput, bufferCountOutput, buffer);
  });
}

XRAPI_ATTR XrResult XRAPI_CALL apply_haptic_feedback(XrSession session,
                                                     const XrHapticActionInfo* hapticActionInfo,
                                                     const XrHapticBaseHeader* hapticFeedback) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(hapticActionInfo, XR_TYPE_HAPTIC_ACTION_INFO) ||
        !has_type(hapticFeedback, XR_TYPE_HAPTIC_VIBRATION)) {
      return XR_ERROR_VALIDATION_FAILURE;
    }
    const ActionObj* action = nullptr;
    if (const XrResult e = check_session_action(*s, hapticActionInfo->action,
                                                hapticActionInfo->subactionPath, &action);
        e != XR_SUCCESS) {
      return e;
    }
    if (action->type != XR_ACTION_TYPE_VIBRATION_OUTPUT) return XR_ERROR_ACTION_TYPE_MISMATCH;
    // The simulated controller's motor does nothing observable.
    return s->state == XR_SESSION_STATE_FOCUSED ? XR_SUCCESS : XR_SESSION_NOT_FOCUSED;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL stop_haptic_feedback(XrSession session,
                                                    const XrHapticActionInfo* hapticActionInfo) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(hapticActionInfo, XR_TYPE_HAPTIC_ACTION_INFO)) return XR_ERROR_VALIDATION_FAILURE;
    const ActionObj* action = nullptr;
    if (const XrResult e = check_session_action(*s, hapticActionInfo->action,
                                                hapticActionInfo->subactionPath, &action);
        e != XR_SUCCESS) {
      return e;
    }
    if (action->type != XR_ACTION_TYPE_VIBRATION_OUTPUT) return XR_ERROR_ACTION_TYPE_MISMATCH;
    return s->state == XR_SESSION_STATE_FOCUSED ? XR_SUCCESS : XR_SESSION_NOT_FOCUSED;
  });
}

}  // namespace cubexr::test_runtime

#include "driver/intercepts.hpp"

#include <cstring>

#include "driver/cube_layer.hpp"
#include "driver/layer_log.hpp"

namespace cubexr::driver {

namespace {

// The owner's CubeLayer answers; a handle the layer has not seen (the application's mistake)
// goes down unchanged through the latest instance's chain, so that a validation layer below and
// the runtime judge it as they would without the layer.
#define CUBEXR_FORWARD(lookup, call, name, ...)                             \
  Registry& registry = Registry::get();                                     \
  if (InstanceRecord* record = registry.lookup) return record->layer->call; \
  InstanceRecord* fallback = registry.latest_instance();                    \
  if (fallback == nullptr || fallback->next.name == nullptr) {              \
    return XR_ERROR_HANDLE_INVALID;                                         \
  }                                                                         \
  return fallback->next.name(__VA_ARGS__)

XrResult XRAPI_CALL intercept_xrDestroyInstance(XrInstance instance) noexcept {
  Registry& registry = Registry::get();
  std::lock_guard lifecycle(registry.lifecycle_mutex());
  InstanceRecord* record = registry.instance(instance);
  if (record == nullptr) return XR_ERROR_HANDLE_INVALID;
  const XrResult result = record->layer->destroy_instance();
  if (XR_SUCCEEDED(result)) {
    std::unique_ptr<InstanceRecord> owned = registry.remove_instance(instance);
    try {
      layer_log().debug("instance {} destroyed", static_cast<const void*>(instance));
    } catch (...) {
    }
  }
  return result;
}

XrResult XRAPI_CALL intercept_xrCreateSession(XrInstance instance, const XrSessionCreateInfo* info,
                                              XrSession* session) noexcept {
  CUBEXR_FORWARD(instance(instance), create_session(info, session), xrCreateSession, instance, info,
                 session);
}
XrResult XRAPI_CALL intercept_xrDestroySession(XrSession session) noexcept {
  CUBEXR_FORWARD(owner(session), destroy_session(session), xrDestroySession, session);
}
XrResult XRAPI_CALL intercept_xrCreateReferenceSpace(XrSession session,
                                                     const XrReferenceSpaceCreateInfo* info,
                                                     XrSpace* space) noexcept {
  CUBEXR_FORWARD(owner(session), create_reference_space(session, info, space),
                 xrCreateReferenceSpace, session, info, space);
}
XrResult XRAPI_CALL intercept_xrCreateActionSpace(XrSession session,
                                                  const XrActionSpaceCreateInfo* info,
                                                  XrSpace* space) noexcept {
  CUBEXR_FORWARD(owner(session), create_action_space(session, info, space), xrCreateActionSpace,
                 session, info, space);
}
XrResult XRAPI_CALL intercept_xrDestroySpace(XrSpace space) noexcept {
  CUBEXR_FORWARD(owner(space), destroy_space(space), xrDestroySpace, space);
}
XrResult XRAPI_CALL intercept_xrCreateActionSet(XrInstance instance,
                                                const XrActionSetCreateInfo* info,
                                                XrActionSet* action_set) noexcept {
  CUBEXR_FORWARD(instance(instance), create_action_set(info, action_set), xrCreateActionSet,
                 instance, info, action_set);
}
XrResult XRAPI_CALL intercept_xrDestroyActionSet(XrActionSet action_set) noexcept {
  CUBEXR_FORWARD(owner(action_set), destroy_action_set(action_set), xrDestroyActionSet, action_set);
}
XrResult XRAPI_CALL intercept_xrCreateAction(XrActionSet action_set, const XrActionCreateInfo* info,
                                             XrAction* action) noexcept {
  CUBEXR_FORWARD(owner(action_set), create_action(action_set, info, action), xrCreateAction,
                 action_set, info, action);
}
XrResult XRAPI_CALL intercept_xrDestroyAction(XrAction action) noexcept {
  CUBEXR_FORWARD(owner(action), destroy_action(action), xrDestroyAction, action);
}
XrResult XRAPI_CALL intercept_xrSuggestInteractionProfileBindings(
    XrInstance instance, const XrInteractionProfileSuggestedBinding* suggested) noexcept {
  CUBEXR_FORWARD(instance(instance), suggest_interaction_profile_bindings(suggested),
                 xrSuggestInteractionProfileBindings, instance, suggested);
}
XrResult XRAPI_CALL intercept_xrAttachSessionActionSets(
    XrSession session, const XrSessionActionSetsAttachInfo* info) noexcept {
  CUBEXR_FORWARD(owner(session), attach_session_action_sets(session, info),
                 xrAttachSessionActionSets, session, info);
}
XrResult XRAPI_CALL intercept_xrSyncActions(XrSession session,
                                            const XrActionsSyncInfo* info) noexcept {
  CUBEXR_FORWARD(owner(session), sync_actions(session, info), xrSyncActions, session, info);
}
XrResult XRAPI_CALL intercept_xrGetActionStateBoolean(XrSession session,
                                                      const XrActionStateGetInfo* info,
                                                      XrActionStateBoolean* state) noexcept {
  CUBEXR_FORWARD(owner(session), get_action_state_boolean(session, info, state),
                 xrGetActionStateBoolean, session, info, state);
}
XrResult XRAPI_CALL intercept_xrGetActionStateFloat(XrSession session,
                                                    const XrActionStateGetInfo* info,
                                                    XrActionStateFloat* state) noexcept {
  CUBEXR_FORWARD(owner(session), get_action_state_float(session, info, state),
                 xrGetActionStateFloat, session, info, state);
}
XrResult XRAPI_CALL intercept_xrGetActionStateVector2f(XrSession session,
                                                       const XrActionStateGetInfo* info,
                                                       XrActionStateVector2f* state) noexcept {
  CUBEXR_FORWARD(owner(session), get_action_state_vector2f(session, info, state),
                 xrGetActionStateVector2f, session, info, state);
}
XrResult XRAPI_CALL intercept_xrGetActionStatePose(XrSession session,
                                                   const XrActionStateGetInfo* info,
                                                   XrActionStatePose* state) noexcept {
  CUBEXR_FORWARD(owner(session), get_action_state_pose(session, info, state), xrGetActionStatePose,
                 session, info, state);
}
XrResult XRAPI_CALL intercept_xrLocateSpace(XrSpace space, XrSpace base_space, XrTime time,
                                            XrSpaceLocation* location) noexcept {
  CUBEXR_FORWARD(owner(space), locate_space(space, base_space, time, location), xrLocateSpace,
                 space, base_space, time, location);
}
XrResult XRAPI_CALL intercept_xrGetCurrentInteractionProfile(
    XrSession session, XrPath top_level_user_path, XrInteractionProfileState* state) noexcept {
  CUBEXR_FORWARD(owner(session),
                 get_current_interaction_profile(session, top_level_user_path, state),
                 xrGetCurrentInteractionProfile, session, top_level_user_path, state);
}
XrResult XRAPI_CALL intercept_xrPollEvent(XrInstance instance, XrEventDataBuffer* event) noexcept {
  CUBEXR_FORWARD(instance(instance), poll_event(event), xrPollEvent, instance, event);
}

XrResult XRAPI_CALL intercept_xrEnumerateBoundSourcesForAction(
    XrSession session, const XrBoundSourcesForActionEnumerateInfo* info, uint32_t capacity,
    uint32_t* count, XrPath* sources) noexcept {
  CUBEXR_FORWARD(owner(session),
                 enumerate_bound_sources_for_action(session, info, capacity, count, sources),
                 xrEnumerateBoundSourcesForAction, session, info, capacity, count, sources);
}
XrResult XRAPI_CALL intercept_xrGetInputSourceLocalizedName(
    XrSession session, const XrInputSourceLocalizedNameGetInfo* info, uint32_t capacity,
    uint32_t* count, char* buffer) noexcept {
  CUBEXR_FORWARD(owner(session),
                 get_input_source_localized_name(session, info, capacity, count, buffer),
                 xrGetInputSourceLocalizedName, session, info, capacity, count, buffer);
}

#undef CUBEXR_FORWARD

struct Intercept {
  const char* name;
  PFN_xrVoidFunction function;
  bool (*available)(const DispatchTable& next);
};

#define CUBEXR_INTERCEPT(name)                                         \
  Intercept {                                                          \
#name, reinterpret_cast < PFN_xrVoidFunction>(&intercept_##name),  \
        [](const DispatchTable& next) { return next.name != nullptr; } \
  }

const Intercept kIntercepts[] = {
    CUBEXR_INTERCEPT(xrDestroyInstance),
    CUBEXR_INTERCEPT(xrCreateSession),
    CUBEXR_INTERCEPT(xrDestroySession),
    CUBEXR_INTERCEPT(xrCreateReferenceSpace),
    CUBEXR_INTERCEPT(xrCreateActionSpace),
    CUBEXR_INTERCEPT(xrDestroySpace),
    CUBEXR_INTERCEPT(xrCreateActionSet),
    CUBEXR_INTERCEPT(xrDestroyActionSet),
    CUBEXR_INTERCEPT(xrCreateAction),
    CUBEXR_INTERCEPT(xrDestroyAction),
    CUBEXR_INTERCEPT(xrSuggestInteractionProfileBindings),
    CUBEXR_INTERCEPT(xrAttachSessionActionSets),
    CUBEXR_INTERCEPT(xrSyncActions),
    CUBEXR_INTERCEPT(xrGetActionStateBoolean),
    CUBEXR_INTERCEPT(xrGetActionStateFloat),
    CUBEXR_INTERCEPT(xrGetActionStateVector2f),
    CUBEXR_INTERCEPT(xrGetActionStatePose),
    CUBEXR_INTERCEPT(xrLocateSpace),
    CUBEXR_INTERCEPT(xrGetCurrentInteractionProfile),
    CUBEXR_INTERCEPT(xrPollEvent),
    CUBEXR_INTERCEPT(xrEnumerateBoundSourcesForAction),
    CUBEXR_INTERCEPT(xrGetInputSourceLocalizedName),
};

#undef CUBEXR_INTERCEPT

const Intercept* find_entry(const char* name) noexcept {
  for (const Intercept& entry : kIntercepts) {
    if (std::strcmp(entry.name, name) == 0) return &entry;
  }
  return nullptr;
}

}  // namespace

PFN_xrVoidFunction find_intercept(const char* name, const DispatchTable& next) noexcept {
  if (name == nullptr) return nullptr;
  const Intercept* entry = find_entry(name);
  return (entry != nullptr && entry->available(next)) ? entry->function : nullptr;
}

bool is_intercepted(const char* name) noexcept {
  return name != nullptr && find_entry(name) != nullptr;
}

}  // namespace cubexr::driver

// Session lifecycle: IDLE -> READY at creation; SYNCHRONIZED -> VISIBLE -> FOCUSED at
// xrBeginSession (a headless session has nothing to wait for); VISIBLE -> SYNCHRONIZED -> STOPPING
// at xrRequestExitSession; IDLE -> EXITING at xrEndSession. Every transition is an event.
#include "tests/runtime/api.hpp"
#include "tests/runtime/guard.hpp"
#include "tests/runtime/handles.hpp"
#include "tests/runtime/host_clock.hpp"
#include "tests/runtime/session_events.hpp"

namespace cubexr::test_runtime {
namespace {

// Bound on queued events; past it the oldest are dropped and reported as XrEventDataEventsLost.
constexpr size_t kMaxQueuedEvents = 256;

void push_event(InstanceObj& instance, const XrEventDataBuffer& event) {
  if (instance.events.size() >= kMaxQueuedEvents) {
    instance.events.pop_front();
    ++instance.lost_events;
  }
  instance.events.push_back(event);
}

}  // namespace

void change_state(InstanceObj& instance, SessionObj& session, XrSessionState state) {
  session.state = state;
  XrEventDataBuffer buffer{};
  auto& e = reinterpret_cast<XrEventDataSessionStateChanged&>(buffer);
  e.type = XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED;
  e.next = nullptr;
  e.session = session.handle;
  e.state = state;
  e.time = xr_now(instance.params.time_offset_ns);
  push_event(instance, buffer);
}

void queue_interaction_profile_changed(InstanceObj& instance, const SessionObj& session) {
  XrEventDataBuffer buffer{};
  auto& e = reinterpret_cast<XrEventDataInteractionProfileChanged&>(buffer);
  e.type = XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED;
  e.next = nullptr;
  e.session = session.handle;
  push_event(instance, buffer);
}

XRAPI_ATTR XrResult XRAPI_CALL create_session(XrInstance instance,
                                              const XrSessionCreateInfo* createInfo,
                                              XrSession* session) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    InstanceObj* inst = registry().instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(createInfo, XR_TYPE_SESSION_CREATE_INFO) || session == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (createInfo->createFlags != 0) return XR_ERROR_VALIDATION_FAILURE;
    if (createInfo->systemId != kSystemId) return XR_ERROR_SYSTEM_INVALID;
    // No graphics API is offered: only headless sessions exist, and only with XR_MND_headless.
    if (!inst->headless_enabled) return XR_ERROR_GRAPHICS_DEVICE_INVALID;
    SessionObj& s = registry().add_session();
    s.instance = instance;
    s.headless = true;
    change_state(*inst, s, XR_SESSION_STATE_IDLE);
    change_state(*inst, s, XR_SESSION_STATE_READY);
    *session = s.handle;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL destroy_session(XrSession session) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().session(session) == nullptr) return XR_ERROR_HANDLE_INVALID;
    registry().destroy_session(session);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL begin_session(XrSession session,
                                             const XrSessionBeginInfo* beginInfo) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(beginInfo, XR_TYPE_SESSION_BEGIN_INFO)) return XR_ERROR_VALIDATION_FAILURE;
    if (s->running) return XR_ERROR_SESSION_RUNNING;
    if (s->state != XR_SESSION_STATE_READY) return XR_ERROR_SESSION_NOT_READY;
    // XR_MND_headless: primaryViewConfigurationType is ignored for a headless session.
    InstanceObj& inst = *registry().instance(s->instance);
    s->running = true;
    s->waited_frames = 0;
    s->frame_begun = false;
    s->next_display_time = 0;
    change_state(inst, *s, XR_SESSION_STATE_SYNCHRONIZED);
    change_state(inst, *s, XR_SESSION_STATE_VISIBLE);
    change_state(inst, *s, XR_SESSION_STATE_FOCUSED);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL request_exit_session(XrSession session) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
    InstanceObj& inst = *registry().instance(s->instance);
    s->exit_requested = true;
    if (s->state == XR_SESSION_STATE_FOCUSED) change_state(inst, *s, XR_SESSION_STATE_VISIBLE);
    if (s->state == XR_SESSION_STATE_VISIBLE) change_state(inst, *s, XR_SESSION_STATE_SYNCHRONIZED);
    if (s->state == XR_SESSION_STATE_SYNCHRONIZED)
      change_state(inst, *s, XR_SESSION_STATE_STOPPING);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL end_session(XrSession session) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
    if (s->state != XR_SESSION_STATE_STOPPING) return XR_ERROR_SESSION_NOT_STOPPING;
    InstanceObj& inst = *registry().instance(s->instance);
    s->running = false;
    s->waited_frames = 0;
    s->frame_begun = false;
    change_state(inst, *s, XR_SESSION_STATE_IDLE);
    // The runtime stops a session only when asked to, so the session always goes on to EXITING.
    if (s->exit_requested) {
      change_state(inst, *s, XR_SESSION_STATE_EXITING);
    } else {
      change_state(inst, *s, XR_SESSION_STATE_READY);
    }
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL poll_event(XrInstance instance, XrEventDataBuffer* eventData) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    InstanceObj* inst = registry().instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(eventData, XR_TYPE_EVENT_DATA_BUFFER)) return XR_ERROR_VALIDATION_FAILURE;
    if (inst->lost_events > 0) {
      XrEventDataBuffer buffer{};
      auto& e = reinterpret_cast<XrEventDataEventsLost&>(buffer);
      e.type = XR_TYPE_EVENT_DATA_EVENTS_LOST;
      e.next = nullptr;
      e.lostEventCount = inst->lost_events;
      inst->lost_events = 0;
      *eventData = buffer;
      return XR_SUCCESS;
    }
    if (inst->events.empty()) return XR_EVENT_UNAVAILABLE;
    *eventData = inst->events.front();
    inst->events.pop_front();
    return XR_SUCCESS;
  });
}

}  // namespace cubexr::test_runtime

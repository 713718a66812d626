#include "tests/runtime/handles.hpp"

#include <algorithm>

#include "tests/runtime/host_clock.hpp"

namespace cubexr::test_runtime {

Registry& registry() {
  static Registry r;  // lives until the library is unloaded
  return r;
}

// The loader unloads the runtime with the last instance and loads it afresh for the next one, so
// the counter starts from the clock: handles of an earlier load are not handed out again.
Registry::Registry()
    : next_id_((static_cast<uint64_t>(monotonic_ns()) & 0xFFFF'FFFFull) << 16 | 0x1000) {}

std::vector<SessionObj*> Registry::sessions_of(XrInstance h) {
  std::vector<SessionObj*> out;
  for (auto& [id, s] : sessions_) {
    if (s->instance == h) out.push_back(s.get());
  }
  return out;
}

std::vector<ActionSetObj*> Registry::action_sets_of(XrInstance h) {
  std::vector<ActionSetObj*> out;
  for (auto& [id, a] : action_sets_) {
    if (a->instance == h) out.push_back(a.get());
  }
  return out;
}

void Registry::destroy_instance(XrInstance h) {
  std::vector<XrSession> sessions;
  for (auto& [id, s] : sessions_) {
    if (s->instance == h) sessions.push_back(s->handle);
  }
  for (XrSession s : sessions) destroy_session(s);
  std::vector<XrActionSet> sets;
  for (auto& [id, a] : action_sets_) {
    if (a->instance == h) sets.push_back(a->handle);
  }
  for (XrActionSet a : sets) destroy_action_set(a);
  instances_.erase(handle_value(h));
}

void Registry::destroy_session(XrSession h) {
  SessionObj* s = session(h);
  if (s == nullptr) return;
  // No event may refer to a destroyed session.
  if (InstanceObj* inst = instance(s->instance)) {
    auto& q = inst->events;
    q.erase(
        std::remove_if(
            q.begin(), q.end(),
            [h](const XrEventDataBuffer& e) {
              if (e.type == XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED) {
                return reinterpret_cast<const XrEventDataSessionStateChanged&>(e).session == h;
              }
              if (e.type == XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED) {
                return reinterpret_cast<const XrEventDataInteractionProfileChanged&>(e).session ==
                       h;
              }
              return false;
            }),
        q.end());
  }
  for (auto it = spaces_.begin(); it != spaces_.end();) {
    it = it->second->session == h ? spaces_.erase(it) : std::next(it);
  }
  sessions_.erase(handle_value(h));
}

void Registry::destroy_action_set(XrActionSet h) {
  ActionSetObj* set = action_set(h);
  if (set == nullptr) return;
  for (XrAction a : set->actions) actions_.erase(handle_value(a));
  action_sets_.erase(handle_value(h));
}

void Registry::destroy_action(XrAction h) {
  ActionObj* a = action(h);
  if (a == nullptr) return;
  if (ActionSetObj* set = action_set(a->action_set)) {
    set->actions.erase(std::remove(set->actions.begin(), set->actions.end(), h),
                       set->actions.end());
  }
  actions_.erase(handle_value(h));
}

}  // namespace cubexr::test_runtime

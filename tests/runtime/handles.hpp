// The runtime's objects and the registry that hands out and validates their handles. Handles are
// never pointers: each is a fresh integer looked up in a per-type map, so a stale, foreign or
// garbage handle is XR_ERROR_HANDLE_INVALID rather than a crash. One mutex guards everything
// (a test runtime needs correctness, not scalability); every entry point takes it once.
#pragma once

#include <openxr/openxr.h>

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "tests/runtime/interaction_profiles.hpp"
#include "tests/runtime/params.hpp"
#include "tests/runtime/paths.hpp"

namespace cubexr::test_runtime {

inline constexpr XrSystemId kSystemId = 1;

struct SuggestedBinding {
  XrAction action;
  XrPath path;
};

struct InstanceObj {
  XrInstance handle = XR_NULL_HANDLE;
  Params params;
  bool headless_enabled = false;
  bool timespec_enabled = false;
  int64_t created_ns = 0;  // host clock; the select toggle's phase starts here
  PathTable paths;
  std::deque<XrEventDataBuffer> events;
  uint32_t lost_events = 0;  // dropped because the queue was full; reported by xrPollEvent
  // The latest suggestion per known profile (a new suggestion replaces the old one).
  std::map<const InteractionProfile*, std::vector<SuggestedBinding>> suggested;
};

// One action's state as of the last xrSyncActions, for one subaction path (XR_NULL_PATH = all).
struct ActionStateSnapshot {
  bool active = false;
  bool bool_value = false;
  float float_value = 0.0f;
  XrVector2f vector_value{0.0f, 0.0f};
  bool changed = false;
  XrTime last_change = 0;
  // Pose actions: the source an action space follows.
  const Component* pose_component = nullptr;
  unsigned pose_hand = 0;
};

struct ActiveBinding {
  XrAction action;
  XrPath path;  // the suggested path, as the application spelled it
  ResolvedSource source;
};

struct SessionObj {
  XrSession handle = XR_NULL_HANDLE;
  XrInstance instance = XR_NULL_HANDLE;
  bool headless = true;
  XrSessionState state = XR_SESSION_STATE_UNKNOWN;
  bool running = false;
  bool exit_requested = false;
  // Frame loop: xrWaitFrame calls not yet followed by xrBeginFrame, and a begun frame.
  int waited_frames = 0;
  bool frame_begun = false;
  XrTime next_display_time = 0;  // 0 until the first xrWaitFrame
  // Actions.
  std::vector<XrActionSet> attached;
  const InteractionProfile* bound_profile = nullptr;  // chosen at attach
  bool profile_reported = false;                      // becomes current at the first xrSyncActions
  std::vector<ActiveBinding> bindings;
  std::unordered_map<uint64_t, std::map<XrPath, ActionStateSnapshot>> action_states;
};

struct ActionSetObj {
  XrActionSet handle = XR_NULL_HANDLE;
  XrInstance instance = XR_NULL_HANDLE;
  std::string name;
  std::string localized;
  uint32_t priority = 0;
  bool attached = false;  // to any session: then it is immutable
  std::vector<XrAction> actions;
};

struct ActionObj {
  XrAction handle = XR_NULL_HANDLE;
  XrInstance instance = XR_NULL_HANDLE;
  XrActionSet action_set = XR_NULL_HANDLE;
  std::string name;
  std::string localized;
  XrActionType type = XR_ACTION_TYPE_BOOLEAN_INPUT;
  std::vector<XrPath> subaction_paths;
};

struct SpaceObj {
  XrSpace handle = XR_NULL_HANDLE;
  XrSession session = XR_NULL_HANDLE;
  bool is_action_space = false;
  XrReferenceSpaceType reference = XR_REFERENCE_SPACE_TYPE_STAGE;
  XrAction action = XR_NULL_HANDLE;
  XrPath subaction = XR_NULL_PATH;
  XrPosef offset{{0.0f, 0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}};
};

template <typename Handle>
uint64_t handle_value(Handle h) {
  return static_cast<uint64_t>(reinterpret_cast<uintptr_t>(h));
}

class Registry {
 public:
  Registry();
  std::mutex mutex;

  InstanceObj* instance(XrInstance h) { return find(instances_, h); }
  SessionObj* session(XrSession h) { return find(sessions_, h); }
  ActionSetObj* action_set(XrActionSet h) { return find(action_sets_, h); }
  ActionObj* action(XrAction h) { return find(actions_, h); }
  SpaceObj* space(XrSpace h) { return find(spaces_, h); }

  InstanceObj& add_instance() { return add<XrInstance>(instances_); }
  SessionObj& add_session() { return add<XrSession>(sessions_); }
  ActionSetObj& add_action_set() { return add<XrActionSet>(action_sets_); }
  ActionObj& add_action() { return add<XrAction>(actions_); }
  SpaceObj& add_space() { return add<XrSpace>(spaces_); }

  // Destruction cascades to children, as the specification's handle hierarchy requires.
  void destroy_instance(XrInstance h);
  void destroy_session(XrSession h);
  void destroy_action_set(XrActionSet h);
  void destroy_action(XrAction h);
  void destroy_space(XrSpace h) { spaces_.erase(handle_value(h)); }

  std::vector<SessionObj*> sessions_of(XrInstance h);
  std::vector<ActionSetObj*> action_sets_of(XrInstance h);

 private:
  template <typename Obj, typename Handle>
  static Obj* find(std::unordered_map<uint64_t, std::unique_ptr<Obj>>& map, Handle h) {
    const auto it = map.find(handle_value(h));
    return it == map.end() ? nullptr : it->second.get();
  }
  template <typename Handle, typename Obj>
  Obj& add(std::unordered_map<uint64_t, std::unique_ptr<Obj>>& map) {
    const uint64_t id = next_id_++;
    auto obj = std::make_unique<Obj>();
    obj->handle = reinterpret_cast<Handle>(static_cast<uintptr_t>(id));
    Obj& ref = *obj;
    map.emplace(id, std::move(obj));
    return ref;
  }

  uint64_t next_id_;  // never reused, so a destroyed handle stays invalid
  std::unordered_map<uint64_t, std::unique_ptr<InstanceObj>> instances_;
  std::unordered_map<uint64_t, std::unique_ptr<SessionObj>> sessions_;
  std::unordered_map<uint64_t, std::unique_ptr<ActionSetObj>> action_sets_;
  std::unordered_map<uint64_t, std::unique_ptr<ActionObj>> actions_;
  std::unordered_map<uint64_t, std::unique_ptr<SpaceObj>> spaces_;
};

Registry& registry();

}  // namespace cubexr::test_runtime

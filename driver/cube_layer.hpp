// The layer's behaviour object, one per XrInstance: the intercepted calls with the bookkeeping
// the cube's profile and emulation need (sessions, spaces, action sets, actions, the
// application's suggested bindings, attachments), and the LayerHooks that decide what the
// application sees. Every method is noexcept and has the OpenXR function's meaning: it calls
// the next layer (through the instance's DispatchTable), records what succeeded, and lets the
// hooks change the answer; the layer's own failures are logged and leave the runtime's answer.
//
// Threads: the frame-path methods (sync_actions, get_action_state_*, locate_space) take no lock
// and allocate nothing; the rest (handle creation and destruction, suggestions, attachment) are
// cold and take state_mutex_. Creation and destruction also hold the Registry's lifecycle mutex
// across the call down (dispatch.hpp).
#pragma once

#include <openxr/openxr.h>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "driver/binding_table.hpp"
#include "driver/dispatch.hpp"
#include "driver/handle_records.hpp"
#include "driver/layer_hooks.hpp"
#include "driver/time_converter.hpp"

namespace cubexr::driver {

class CubeLayer {
 public:
  // `owner` is the InstanceRecord that owns this object (its instance handle and dispatch table
  // are final); `registry` is where child handles are registered.
  CubeLayer(InstanceRecord& owner, Registry& registry, std::unique_ptr<LayerHooks> hooks);
  ~CubeLayer();
  CubeLayer(const CubeLayer&) = delete;
  CubeLayer& operator=(const CubeLayer&) = delete;

  // Intercepts (the OpenXR signatures minus the owning handle where it is implied).
  XrResult destroy_instance() noexcept;
  XrResult create_session(const XrSessionCreateInfo* info, XrSession* session) noexcept;
  XrResult destroy_session(XrSession session) noexcept;
  XrResult create_reference_space(XrSession session, const XrReferenceSpaceCreateInfo* info,
                                  XrSpace* space) noexcept;
  XrResult create_action_space(XrSession session, const XrActionSpaceCreateInfo* info,
                               XrSpace* space) noexcept;
  XrResult destroy_space(XrSpace space) noexcept;
  XrResult create_action_set(const XrActionSetCreateInfo* info, XrActionSet* action_set) noexcept;
  XrResult destroy_action_set(XrActionSet action_set) noexcept;
  XrResult create_action(XrActionSet action_set, const XrActionCreateInfo* info,
                         XrAction* action) noexcept;
  XrResult destroy_action(XrAction action) noexcept;
  XrResult suggest_interaction_profile_bindings(
      const XrInteractionProfileSuggestedBinding* suggested) noexcept;
  XrResult attach_session_action_sets(XrSession session,
                                      const XrSessionActionSetsAttachInfo* info) noexcept;
  XrResult sync_actions(XrSession session, const XrActionsSyncInfo* info) noexcept;
  XrResult get_action_state_boolean(XrSession session, const XrActionStateGetInfo* info,
                                    XrActionStateBoolean* state) noexcept;
  XrResult get_action_state_float(XrSession session, const XrActionStateGetInfo* info,
                                  XrActionStateFloat* state) noexcept;
  XrResult get_action_state_vector2f(XrSession session, const XrActionStateGetInfo* info,
                                     XrActionStateVector2f* state) noexcept;
  XrResult get_action_state_pose(XrSession session, const XrActionStateGetInfo* info,
                                 XrActionStatePose* state) noexcept;
  XrResult locate_space(XrSpace space, XrSpace base_space, XrTime time,
                        XrSpaceLocation* location) noexcept;
  XrResult get_current_interaction_profile(XrSession session, XrPath top_level_user_path,
                                           XrInteractionProfileState* state) noexcept;
  XrResult poll_event(XrEventDataBuffer* event) noexcept;
  XrResult enumerate_bound_sources_for_action(XrSession session,
                                              const XrBoundSourcesForActionEnumerateInfo* info,
                                              uint32_t capacity, uint32_t* count,
                                              XrPath* sources) noexcept;
  XrResult get_input_source_localized_name(XrSession session,
                                           const XrInputSourceLocalizedNameGetInfo* info,
                                           uint32_t capacity, uint32_t* count,
                                           char* buffer) noexcept;

  // Bookkeeping, for the hooks and the tests: copies, any thread.
  std::optional<SessionRecord> session(XrSession handle) const;
  std::optional<SpaceRecord> space(XrSpace handle) const;
  std::optional<ActionSetRecord> action_set(XrActionSet handle) const;
  std::optional<ActionRecord> action(XrAction handle) const;
  std::vector<XrSession> sessions() const;
  std::vector<ActionRecord> actions_of(XrActionSet action_set) const;
  BindingTable bindings() const;

  XrInstance instance() const { return owner_.instance; }
  const DispatchTable& next() const { return owner_.next; }
  const TimeConverter& time() const { return time_; }
  const LayerHooks& hooks() const { return *hooks_; }
  // The string of an XrPath through the next layer; empty when it cannot be resolved.
  std::string path_string(XrPath path) const;

 private:
  void forget_session(XrSession session);  // under state_mutex_
  bool any_session_attached() const;       // under state_mutex_

  InstanceRecord& owner_;
  Registry& registry_;
  std::unique_ptr<LayerHooks> hooks_;
  TimeConverter time_;

  mutable std::mutex state_mutex_;
  std::unordered_map<XrSession, SessionRecord> sessions_;
  std::unordered_map<XrSpace, SpaceRecord> spaces_;
  std::unordered_map<XrActionSet, ActionSetRecord> action_sets_;
  std::unordered_map<XrAction, ActionRecord> actions_;
  BindingTable bindings_;
};

}  // namespace cubexr::driver

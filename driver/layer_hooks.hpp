// The behaviour's plug: what CubeLayer calls around the calls it intercepts. The layer keeps
// the boilerplate (dispatch, bookkeeping, exception barrier, validation of what it reads); the
// hooks decide what the application sees. PassThroughHooks changes nothing: the layer then is
// invisible, which is what it must be without a configuration or a device.
//
// Contract for every hook:
//  * it runs inside the layer's exception barrier: a throw is logged and the call behaves as if
//    the hook had not been there (the runtime's answer stands);
//  * "after_*" hooks see the runtime's result and output and may change both (e.g. answer the
//    cube's actions, which the runtime never heard of); the output structures are the
//    application's own, already checked for their structure type by the runtime;
//  * hooks are called on the application's threads, possibly several at once (OpenXR lets an
//    application locate spaces on one thread while it syncs actions on another): they guard
//    their own state;
//  * hooks on the frame path (after_sync_actions, after_get_action_state, after_locate_space)
//    must not block or allocate.
#pragma once

#include <openxr/openxr.h>

#include <string>
#include <vector>

#include "driver/binding_table.hpp"
#include "driver/handle_records.hpp"

namespace cubexr::driver {

class CubeLayer;

class LayerHooks {
 public:
  virtual ~LayerHooks() = default;
  virtual const char* name() const = 0;

  // Once, when the CubeLayer that calls these hooks is complete: the bookkeeping, the next
  // layer's dispatch table and the time conversion are reached through it.
  virtual void on_layer_ready(CubeLayer& /*layer*/) {}

  // Before a suggestion goes down: true keeps it from the runtime (the layer answers XR_SUCCESS
  // and records it as kept_from_runtime): a profile the behaviour answers itself.
  virtual bool keep_from_runtime(const ProfileBindings& /*suggestion*/) { return false; }

  // Handles that have been created (after the runtime succeeded) or are about to go.
  virtual void on_session_created(const SessionRecord& /*session*/) {}
  virtual void on_session_destroying(XrSession /*session*/) {}
  virtual void on_space_created(const SpaceRecord& /*space*/) {}
  virtual void on_space_destroying(XrSpace /*space*/) {}
  virtual void on_action_sets_attached(const SessionRecord& /*session*/) {}
  virtual void on_instance_destroying() {}

  // The frame path.
  virtual void after_sync_actions(XrSession /*session*/, const XrActionsSyncInfo& /*info*/,
                                  XrResult& /*result*/) {}
  virtual void after_get_action_state(XrSession /*session*/, const XrActionStateGetInfo& /*info*/,
                                      XrActionStateBoolean& /*state*/, XrResult& /*result*/) {}
  virtual void after_get_action_state(XrSession /*session*/, const XrActionStateGetInfo& /*info*/,
                                      XrActionStateFloat& /*state*/, XrResult& /*result*/) {}
  virtual void after_get_action_state(XrSession /*session*/, const XrActionStateGetInfo& /*info*/,
                                      XrActionStateVector2f& /*state*/, XrResult& /*result*/) {}
  virtual void after_get_action_state(XrSession /*session*/, const XrActionStateGetInfo& /*info*/,
                                      XrActionStatePose& /*state*/, XrResult& /*result*/) {}
  virtual void after_locate_space(XrSpace /*space*/, XrSpace /*base_space*/, XrTime /*time*/,
                                  XrSpaceLocation& /*location*/, XrResult& /*result*/) {}

  virtual void after_get_current_interaction_profile(XrSession /*session*/,
                                                     XrPath /*top_level_user_path*/,
                                                     XrInteractionProfileState& /*state*/,
                                                     XrResult& /*result*/) {}

  // Cold path. The sources of `action` given the runtime's: true when the behaviour changes
  // them (`sources` is then the whole answer); false: the runtime's answer stands.
  virtual bool bound_sources(XrSession /*session*/, XrAction /*action*/,
                             const std::vector<XrPath>& /*runtime_sources*/,
                             std::vector<XrPath>& /*sources*/) {
    return false;
  }
  // Cold path. The name of a source the behaviour answers (one of its bound sources); false:
  // the runtime names it.
  virtual bool input_source_name(XrSession /*session*/,
                                 const XrInputSourceLocalizedNameGetInfo& /*info*/,
                                 std::string& /*name*/) {
    return false;
  }

  // Before xrPollEvent goes down: true when the behaviour delivers an event of its own (e.g.
  // XrEventDataInteractionProfileChanged) in `event`; the runtime's events wait for the next
  // poll.
  virtual bool next_event(XrEventDataBuffer& /*event*/) { return false; }
  // The runtime's event (result XR_SUCCESS) or XR_EVENT_UNAVAILABLE.
  virtual void after_poll_event(XrEventDataBuffer& /*event*/, XrResult& /*result*/) {}
};

class PassThroughHooks final : public LayerHooks {
 public:
  const char* name() const override { return "pass-through"; }
};

}  // namespace cubexr::driver

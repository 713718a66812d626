// The instance's event queue and the session state machine, shared by session.cpp (which owns
// them) and the action code (which announces interaction profile changes).
#pragma once

#include "tests/runtime/handles.hpp"

namespace cubexr::test_runtime {

// Moves the session to a new state and queues the XrEventDataSessionStateChanged for it.
void change_state(InstanceObj& instance, SessionObj& session, XrSessionState state);
void queue_interaction_profile_changed(InstanceObj& instance, const SessionObj& session);

}  // namespace cubexr::test_runtime

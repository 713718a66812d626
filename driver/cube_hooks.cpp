#include "driver/cube_hooks.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "driver/cube_layer.hpp"
#include "driver/layer_log.hpp"

namespace cubexr::driver {

// One cube-answered action of a session: what answers it and its state as of the last sync
// (written by xrSyncActions, read by xrGetActionState* on any thread: atomics).
struct CubeHooks::Slot {
  XrAction action = XR_NULL_HANDLE;
  XrActionSet action_set = XR_NULL_HANDLE;
  XrPath binding = XR_NULL_PATH;  // the suggested binding that answers it (its bound source)
  CubeInput input = CubeInput::kGripPose;
  ActionKind kind = ActionKind::kOther;
  std::atomic<bool> active{false};
  std::atomic<bool> changed{false};
  std::atomic<float> value{0.0f};
  std::atomic<XrTime> last_change_time{0};
};

// Built once at attach, immutable afterwards (its slots' states change, not the table).
struct CubeHooks::SessionBindings {
  XrPath profile = XR_NULL_PATH;  // the profile the cube answers
  bool cube_profile = false;      // ... is the cube's own (else an emulated one)
  std::vector<std::unique_ptr<Slot>> slots;
};

struct CubeHooks::SessionState {
  XrSession session = XR_NULL_HANDLE;
  // S, created by the layer below the application.
  XrSpace registration_space = XR_NULL_HANDLE;
  std::unique_ptr<SessionBindings> owned_bindings;
  std::atomic<const SessionBindings*> bindings{nullptr};
  // The cube was present at the last sync; a change raises the profile-changed event.
  std::atomic<bool> present{false};
  // The cube has been present in this session. Until then it is a missing device: the runtime's
  // answers stand, also for actions bound to the cube's own profile, so that the application
  // keeps its real controllers; once seen, a lost cube makes its own profile's actions inactive
  // (the user holds it; it is coming back).
  std::atomic<bool> seen{false};
  std::atomic<bool> profile_event_pending{false};
};

bool CubeHooks::cube_answers(const SessionState& s, bool cube_profile, bool present) {
  return present || (cube_profile && s.seen.load(std::memory_order_acquire));
}

struct CubeHooks::CubeSpace {
  SessionState* session = nullptr;
  CubeInput input = CubeInput::kGripPose;
  bool cube_profile = false;
  Eigen::Isometry3d T_B_X = Eigen::Isometry3d::Identity();  // poseInActionSpace
};

namespace {

ActionKind kind_of(XrActionType type) {
  switch (type) {
    case XR_ACTION_TYPE_BOOLEAN_INPUT:
      return ActionKind::kBoolean;
    case XR_ACTION_TYPE_FLOAT_INPUT:
      return ActionKind::kFloat;
    case XR_ACTION_TYPE_POSE_INPUT:
      return ActionKind::kPose;
    default:
      return ActionKind::kOther;
  }
}

Eigen::Isometry3d to_isometry(const XrPosef& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond q(pose.orientation.w, pose.orientation.x, pose.orientation.y,
                             pose.orientation.z);
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

XrPosef to_pose(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  XrPosef pose;
  pose.orientation = {static_cast<float>(q.x()), static_cast<float>(q.y()),
                      static_cast<float>(q.z()), static_cast<float>(q.w())};
  pose.position = {static_cast<float>(T.translation().x()), static_cast<float>(T.translation().y()),
                   static_cast<float>(T.translation().z())};
  return pose;
}

XrVector3f to_vector(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

XrSpaceVelocity* find_velocity(XrSpaceLocation& location) {
  for (auto* s = static_cast<XrBaseOutStructure*>(location.next); s != nullptr; s = s->next) {
    if (s->type == XR_TYPE_SPACE_VELOCITY) return reinterpret_cast<XrSpaceVelocity*>(s);
  }
  return nullptr;
}

constexpr XrSpaceLocationFlags kOrientationFlags =
    XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT;
constexpr XrSpaceLocationFlags kPositionFlags =
    XR_SPACE_LOCATION_POSITION_VALID_BIT | XR_SPACE_LOCATION_POSITION_TRACKED_BIT;

// Flags of a composed pose: valid and tracked only where both parts are.
XrSpaceLocationFlags compose_flags(XrSpaceLocationFlags a, XrSpaceLocationFlags b) {
  XrSpaceLocationFlags out = a & b & kOrientationFlags;
  // A position needs both positions and the orientation of the outer part.
  if ((a & XR_SPACE_LOCATION_POSITION_VALID_BIT) && (b & XR_SPACE_LOCATION_POSITION_VALID_BIT)) {
    out |= a & b & kPositionFlags;
  }
  return out;
}

}  // namespace

Eigen::Matrix3d R_S_W_without_camera() {
  Eigen::Matrix3d R;  // columns: W's x, y, z in S
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitY();
  return R;
}

XrSpaceLocationFlags CubeHooks::cube_flags(const tracker::PoseSnapshot& s) const {
  if (!cube_present(s)) return 0;
  XrSpaceLocationFlags flags = XR_SPACE_LOCATION_ORIENTATION_VALID_BIT;
  if (s.orientation_tracked) flags |= XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT;
  if (!params_.camera) {
    // The configured place: valid (an application can draw the cube there), never tracked.
    return flags | XR_SPACE_LOCATION_POSITION_VALID_BIT;
  }
  // With a camera nothing is known in S before the world's placement in the camera frame.
  if (!s.world_aligned || !s.heading_from_camera) return 0;
  if (s.position_valid) {
    flags |= XR_SPACE_LOCATION_POSITION_VALID_BIT;
    if (s.position_tracked) flags |= XR_SPACE_LOCATION_POSITION_TRACKED_BIT;
  }
  return flags;
}

Eigen::Matrix3d CubeHooks::R_S_W(const tracker::PoseSnapshot& s) const {
  if (!params_.camera) return R_S_W_without_camera();
  return params_.T_S_C.rotation() * s.T_C_W().rotation();
}

Eigen::Isometry3d CubeHooks::T_S_B(const tracker::PoseSnapshot& s) const {
  if (params_.camera) return params_.T_S_C * s.T_C_W() * s.T_W_B();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_S_W_without_camera() * s.q_W_B_quat().normalized().toRotationMatrix();
  T.translation() = params_.p_S_without_camera;
  return T;
}

CubeHooks::CubeHooks(CubeHooksParams params, std::shared_ptr<const CubeSource> source)
    : params_(std::move(params)), source_(std::move(source)) {}

CubeHooks::~CubeHooks() {
  on_instance_destroying();
}

void CubeHooks::on_layer_ready(CubeLayer& layer) {
  layer_ = &layer;
  const DispatchTable& next = layer.next();
  if (next.xrStringToPath == nullptr) return;
  next.xrStringToPath(layer.instance(), params_.hand_path.c_str(), &hand_path_);
  next.xrStringToPath(layer.instance(), kCubeProfilePath, &cube_profile_path_);
}

bool CubeHooks::keep_from_runtime(const ProfileBindings& suggestion) {
  return is_cube_profile(suggestion.profile_path);
}

// ---- sessions ---------------------------------------------------------------------------------

void CubeHooks::on_session_created(const SessionRecord& session) {
  if (layer_ == nullptr) return;
  auto state = std::make_unique<SessionState>();
  state->session = session.handle;
  const DispatchTable& next = layer_->next();
  XrReferenceSpaceCreateInfo info{};
  info.type = XR_TYPE_REFERENCE_SPACE_CREATE_INFO;
  info.referenceSpaceType = params_.registration_space;
  info.poseInReferenceSpace = {{0.0f, 0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}};
  XrResult r = next.xrCreateReferenceSpace(session.handle, &info, &state->registration_space);
  if (XR_FAILED(r)) {
    // STAGE is optional in OpenXR: LOCAL is always there (the registration then is in LOCAL).
    layer_log().warn(
        "session {}: the registration space ({}) is not supported ({}); the camera "
        "is placed in LOCAL instead",
        static_cast<const void*>(session.handle), static_cast<int>(params_.registration_space),
        static_cast<int>(r));
    info.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_LOCAL;
    r = next.xrCreateReferenceSpace(session.handle, &info, &state->registration_space);
    if (XR_FAILED(r)) {
      layer_log().error("session {}: no LOCAL space ({}); the cube is not located",
                        static_cast<const void*>(session.handle), static_cast<int>(r));
      state->registration_space = XR_NULL_HANDLE;
    }
  }
  std::lock_guard lock(mutex_);
  session_list_.push_back(state.get());
  sessions_.insert(session.handle, state.get());
  state.release();
}

void CubeHooks::destroy_session_state(SessionState* state) {
  // Under mutex_: the session's spaces go with it.
  for (auto it = space_list_.begin(); it != space_list_.end();) {
    if (it->second->session == state) {
      spaces_.erase(it->first);
      delete it->second;
      it = space_list_.erase(it);
    } else {
      ++it;
    }
  }
  sessions_.erase(state->session);
  if (state->registration_space != XR_NULL_HANDLE && layer_ != nullptr) {
    layer_->next().xrDestroySpace(state->registration_space);
  }
  delete state;
}

void CubeHooks::on_session_destroying(XrSession session) {
  std::lock_guard lock(mutex_);
  auto it = std::find_if(session_list_.begin(), session_list_.end(),
                         [&](const SessionState* s) { return s->session == session; });
  if (it == session_list_.end()) return;
  SessionState* state = *it;
  session_list_.erase(it);
  destroy_session_state(state);
}

void CubeHooks::on_instance_destroying() {
  std::lock_guard lock(mutex_);
  for (SessionState* state : session_list_) destroy_session_state(state);
  session_list_.clear();
}

void CubeHooks::on_action_sets_attached(const SessionRecord& session) {
  if (layer_ == nullptr) return;
  SessionState* state = sessions_.find(session.handle);
  if (state == nullptr || state->bindings.load() != nullptr) return;
  const BindingTable table = layer_->bindings();

  // The profile for the cube's hand: its own first, then the emulated ones in order.
  const ProfileBindings* chosen = nullptr;
  std::vector<std::string> candidates = {kCubeProfilePath};
  candidates.insert(candidates.end(), params_.emulated_profiles.begin(),
                    params_.emulated_profiles.end());
  for (const std::string& candidate : candidates) {
    const ProfileBindings* p = table.find(candidate);
    if (p == nullptr) continue;
    const bool for_hand = std::any_of(p->bindings.begin(), p->bindings.end(), [&](const auto& b) {
      return b.binding_path.starts_with(params_.hand_path + "/");
    });
    if (for_hand) {
      chosen = p;
      break;
    }
  }
  auto bindings = std::make_unique<SessionBindings>();
  if (chosen != nullptr) {
    bindings->profile = chosen->profile;
    bindings->cube_profile = is_cube_profile(chosen->profile_path);
    for (const SuggestedBinding& b : chosen->bindings) {
      const std::optional<ActionRecord> action = layer_->action(b.action);
      if (!action) continue;
      const auto& sets = session.attached_action_sets;
      if (std::find(sets.begin(), sets.end(), action->action_set) == sets.end()) continue;
      const auto& sub = action->subaction_paths;
      if (!sub.empty() && std::find(sub.begin(), sub.end(), hand_path_) == sub.end()) continue;
      const ActionKind kind = kind_of(action->type);
      const std::optional<CubeInput> input =
          cube_input_for(chosen->profile_path, b.binding_path, params_.hand_path, kind);
      if (!input) continue;
      const bool known = std::any_of(bindings->slots.begin(), bindings->slots.end(),
                                     [&](const auto& s) { return s->action == b.action; });
      if (known) continue;  // the first binding of an action answers it
      auto slot = std::make_unique<Slot>();
      slot->action = b.action;
      slot->action_set = action->action_set;
      slot->binding = b.binding;
      slot->input = *input;
      slot->kind = kind;
      bindings->slots.push_back(std::move(slot));
    }
    layer_log().info("session {}: the cube answers {} action(s) through {} ({})",
                     static_cast<const void*>(session.handle), bindings->slots.size(),
                     chosen->profile_path, bindings->cube_profile ? "its own profile" : "emulated");
  } else {
    layer_log().info("session {}: the application suggested no profile the cube answers for {}",
                     static_cast<const void*>(session.handle), params_.hand_path);
  }
  std::lock_guard lock(mutex_);
  state->owned_bindings = std::move(bindings);
  state->bindings.store(state->owned_bindings.get(), std::memory_order_release);
}

XrPath CubeHooks::answered_profile(XrSession session) const {
  const SessionState* state = sessions_.find(session);
  const SessionBindings* b = state ? state->bindings.load(std::memory_order_acquire) : nullptr;
  return b ? b->profile : XR_NULL_PATH;
}

// ---- spaces -----------------------------------------------------------------------------------

void CubeHooks::on_space_created(const SpaceRecord& space) {
  if (space.kind != SpaceRecord::Kind::kAction) return;
  SessionState* state = sessions_.find(space.session);
  if (state == nullptr) return;
  const Slot* slot = find_slot(*state, space.action, space.subaction_path);
  if (slot == nullptr || !is_pose(slot->input)) return;
  auto cube_space = std::make_unique<CubeSpace>();
  cube_space->session = state;
  cube_space->input = slot->input;
  cube_space->cube_profile = state->bindings.load()->cube_profile;
  cube_space->T_B_X = to_isometry(space.pose);
  std::lock_guard lock(mutex_);
  space_list_.emplace_back(space.handle, cube_space.get());
  spaces_.insert(space.handle, cube_space.release());
}

void CubeHooks::on_space_destroying(XrSpace space) {
  std::lock_guard lock(mutex_);
  auto it = std::find_if(space_list_.begin(), space_list_.end(),
                         [&](const auto& entry) { return entry.first == space; });
  if (it == space_list_.end()) return;
  spaces_.erase(space);
  delete it->second;
  space_list_.erase(it);
}

// ---- the frame path ---------------------------------------------------------------------------

bool CubeHooks::subaction_matches(XrPath subaction) const {
  return subaction == XR_NULL_PATH || subaction == hand_path_;
}

const CubeHooks::Slot* CubeHooks::find_slot(const SessionState& session, XrAction action,
                                            XrPath subaction) const {
  if (!subaction_matches(subaction)) return nullptr;
  const SessionBindings* b = session.bindings.load(std::memory_order_acquire);
  if (b == nullptr) return nullptr;
  for (const auto& slot : b->slots) {
    if (slot->action == action) return slot.get();
  }
  return nullptr;
}

namespace {

float input_value(CubeInput input, const tracker::PoseSnapshot& s, double full_scale_n) {
  const auto sensor = [&](int i) {
    return static_cast<float>(std::clamp(s.channel_force_n[i] / full_scale_n, 0.0, 1.0));
  };
  switch (input) {
    case CubeInput::kSqueezeValue:
      return static_cast<float>(s.squeeze);
    case CubeInput::kSqueezeForce:
      return static_cast<float>(s.force_above_click);
    case CubeInput::kSqueezeClick:
      return s.click ? 1.0f : 0.0f;
    case CubeInput::kFsr0:
      return sensor(0);
    case CubeInput::kFsr1:
      return sensor(1);
    case CubeInput::kFsr2:
      return sensor(2);
    case CubeInput::kGripPose:
    case CubeInput::kAimPose:
      return 1.0f;
  }
  return 0.0f;
}

}  // namespace

void CubeHooks::after_sync_actions(XrSession session, const XrActionsSyncInfo& info,
                                   XrResult& result) {
  if (XR_FAILED(result)) return;
  SessionState* state = sessions_.find(session);
  if (state == nullptr) return;
  const SessionBindings* b = state->bindings.load(std::memory_order_acquire);
  if (b == nullptr) return;
  const tracker::PoseSnapshot snapshot = source_->latest();
  const bool present = cube_present(snapshot);
  if (present) state->seen.store(true, std::memory_order_release);
  if (present != state->present.exchange(present)) state->profile_event_pending.store(true);
  // XR_SESSION_NOT_FOCUSED: every action inactive, as a runtime must report.
  const bool focused = result == XR_SUCCESS;
  const bool grip_known = present && !snapshot.force_stale;
  const int64_t grip_time_ns = snapshot.force_time_ns != 0 ? snapshot.force_time_ns : snapshot.t_ns;
  const XrTime grip_time = layer_->time().to_xr_time(grip_time_ns).value_or(0);
  for (const auto& slot : b->slots) {
    bool set_active = false;
    for (uint32_t i = 0; i < info.countActiveActionSets && info.activeActionSets != nullptr; ++i) {
      const XrActiveActionSet& a = info.activeActionSets[i];
      if (a.actionSet == slot->action_set && subaction_matches(a.subactionPath)) set_active = true;
    }
    const bool active = focused && set_active && (is_pose(slot->input) ? present : grip_known);
    const float value =
        active ? input_value(slot->input, snapshot, params_.force_full_scale_n) : 0.0f;
    const bool was_active = slot->active.load(std::memory_order_relaxed);
    const float was = slot->value.load(std::memory_order_relaxed);
    const bool changed = active && was_active && value != was;
    if (changed || (active && !was_active)) {
      slot->last_change_time.store(grip_time, std::memory_order_relaxed);
    }
    slot->value.store(value, std::memory_order_relaxed);
    slot->changed.store(changed, std::memory_order_relaxed);
    slot->active.store(active, std::memory_order_release);
  }
}

const CubeHooks::Slot* CubeHooks::answering_slot(XrSession session,
                                                 const XrActionStateGetInfo& info,
                                                 XrResult result) const {
  if (XR_FAILED(result)) return nullptr;
  const SessionState* s = sessions_.find(session);
  const Slot* slot = s ? find_slot(*s, info.action, info.subactionPath) : nullptr;
  if (slot == nullptr) return nullptr;
  // The cube's answer replaces the runtime's for its own profile once the cube has been seen;
  // otherwise while the cube is there (its slots are active then).
  const bool cube_profile = s->bindings.load(std::memory_order_acquire)->cube_profile;
  return cube_answers(*s, cube_profile, slot->active.load(std::memory_order_acquire)) ? slot
                                                                                      : nullptr;
}

namespace {

// Boolean and float states: the same fields, the value read as the state's type.
template <typename State, typename Slot>
void fill_state(const Slot& slot, State& state) {
  const bool active = slot.active.load(std::memory_order_acquire);
  const float value = active ? slot.value.load(std::memory_order_relaxed) : 0.0f;
  state.isActive = active ? XR_TRUE : XR_FALSE;
  if constexpr (std::is_same_v<State, XrActionStateBoolean>) {
    state.currentState = value > 0.5f ? XR_TRUE : XR_FALSE;
  } else {
    state.currentState = value;
  }
  state.changedSinceLastSync = slot.changed.load(std::memory_order_relaxed) ? XR_TRUE : XR_FALSE;
  state.lastChangeTime = active ? slot.last_change_time.load(std::memory_order_relaxed) : 0;
}

}  // namespace

void CubeHooks::after_get_action_state(XrSession session, const XrActionStateGetInfo& info,
                                       XrActionStateBoolean& state, XrResult& result) {
  if (const Slot* slot = answering_slot(session, info, result)) fill_state(*slot, state);
}

void CubeHooks::after_get_action_state(XrSession session, const XrActionStateGetInfo& info,
                                       XrActionStateFloat& state, XrResult& result) {
  if (const Slot* slot = answering_slot(session, info, result)) fill_state(*slot, state);
}

void CubeHooks::after_get_action_state(XrSession session, const XrActionStateGetInfo& info,
                                       XrActionStatePose& state, XrResult& result) {
  if (const Slot* slot = answering_slot(session, info, result)) {
    state.isActive = slot->active.load(std::memory_order_acquire) ? XR_TRUE : XR_FALSE;
  }
}

bool CubeHooks::locate_in_registration_space(const CubeSpace& space, int64_t t_ns,
                                             Eigen::Isometry3d& T_S_X,
                                             tracker::PoseSnapshot& snapshot) const {
  snapshot = source_->predict(t_ns);
  if (cube_flags(snapshot) == 0) return false;
  T_S_X = T_S_B(snapshot) * space.T_B_X;
  return true;
}

void CubeHooks::after_locate_space(XrSpace space, XrSpace base_space, XrTime time,
                                   XrSpaceLocation& location, XrResult& result) {
  if (XR_FAILED(result)) return;
  const CubeSpace* a = spaces_.find(space);
  const CubeSpace* b = spaces_.find(base_space);
  if (a == nullptr && b == nullptr) return;
  const CubeSpace& cube = a != nullptr ? *a : *b;
  // A controller the cube does not stand in for right now: the runtime's answer.
  const bool present = cube_present(source_->latest());
  if (present && !cube.session->seen.load(std::memory_order_relaxed)) {
    cube.session->seen.store(true, std::memory_order_release);
  }
  if (!cube_answers(*cube.session, cube.cube_profile, present)) return;
  XrSpaceVelocity* velocity = find_velocity(location);
  location.locationFlags = 0;
  if (velocity != nullptr) velocity->velocityFlags = 0;
  const XrSpace S = cube.session->registration_space;
  const std::optional<int64_t> t_ns = layer_->time().to_host_ns(time);
  if (!t_ns || S == XR_NULL_HANDLE) return;

  tracker::PoseSnapshot snapshot;
  Eigen::Isometry3d T_S_A, T_S_B;
  if (a != nullptr && !locate_in_registration_space(*a, *t_ns, T_S_A, snapshot)) return;
  if (b != nullptr && !locate_in_registration_space(*b, *t_ns, T_S_B, snapshot)) return;
  const XrSpaceLocationFlags flags = cube_flags(snapshot);

  XrSpaceLocation other{};
  other.type = XR_TYPE_SPACE_LOCATION;
  if (a != nullptr && b != nullptr) {
    location.pose = to_pose(T_S_B.inverse() * T_S_A);
    location.locationFlags = flags;
    return;  // the relative velocity of two cube spaces is not reported
  }
  if (a != nullptr) {
    // The cube in a runtime space X: T_X_A = T_X_S T_S_A.
    if (XR_FAILED(layer_->next().xrLocateSpace(S, base_space, time, &other))) return;
    const Eigen::Isometry3d T_X_S = to_isometry(other.pose);
    location.pose = to_pose(T_X_S * T_S_A);
    location.locationFlags = compose_flags(other.locationFlags, flags);
    if (velocity != nullptr && (location.locationFlags & XR_SPACE_LOCATION_ORIENTATION_VALID_BIT)) {
      // The point X moves with the body: v = v_W_B + ω_W × (R_W_B p_B_X); both into X (the
      // runtime's reference spaces are taken as fixed in S).
      const Eigen::Matrix3d R_X_W = T_X_S.rotation() * R_S_W(snapshot);
      const Eigen::Matrix3d R_W_B = snapshot.q_W_B_quat().toRotationMatrix();
      const Eigen::Vector3d w_W = R_W_B * snapshot.w_B_vec();
      velocity->angularVelocity = to_vector(R_X_W * w_W);
      velocity->velocityFlags |= XR_SPACE_VELOCITY_ANGULAR_VALID_BIT;
      // Without a camera the position is a fixed place, not a measurement: no velocity.
      if (params_.camera && (location.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT)) {
        const Eigen::Vector3d v_W =
            snapshot.v_W_B_vec() + w_W.cross(R_W_B * a->T_B_X.translation());
        velocity->linearVelocity = to_vector(R_X_W * v_W);
        velocity->velocityFlags |= XR_SPACE_VELOCITY_LINEAR_VALID_BIT;
      }
    }
    return;
  }
  // A runtime space X in the cube's: T_B_X = T_S_B⁻¹ T_S_X.
  if (XR_FAILED(layer_->next().xrLocateSpace(space, S, time, &other))) return;
  location.pose = to_pose(T_S_B.inverse() * to_isometry(other.pose));
  location.locationFlags = compose_flags(other.locationFlags, flags);
}

void CubeHooks::after_get_current_interaction_profile(XrSession session, XrPath top_level_user_path,
                                                      XrInteractionProfileState& state,
                                                      XrResult& result) {
  if (XR_FAILED(result) || top_level_user_path != hand_path_) return;
  const SessionState* s = sessions_.find(session);
  const SessionBindings* b = s ? s->bindings.load(std::memory_order_acquire) : nullptr;
  if (b == nullptr || b->profile == XR_NULL_PATH) return;
  if (s->present.load()) {
    state.interactionProfile = b->profile;
  } else if (cube_answers(*s, b->cube_profile, false)) {
    state.interactionProfile = XR_NULL_PATH;
  }
}

bool CubeHooks::next_event(XrEventDataBuffer& event) {
  std::lock_guard lock(mutex_);
  for (SessionState* state : session_list_) {
    if (state->bindings.load() == nullptr || !state->profile_event_pending.exchange(false)) {
      continue;
    }
    auto* changed = reinterpret_cast<XrEventDataInteractionProfileChanged*>(&event);
    changed->type = XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED;
    changed->next = nullptr;
    changed->session = state->session;
    return true;
  }
  return false;
}

// ---- cold queries -----------------------------------------------------------------------------

bool CubeHooks::bound_sources(XrSession session, XrAction action,
                              const std::vector<XrPath>& runtime_sources,
                              std::vector<XrPath>& sources) {
  const SessionState* s = sessions_.find(session);
  const Slot* slot = s ? find_slot(*s, action, XR_NULL_PATH) : nullptr;
  if (slot == nullptr) return false;
  if (!cube_answers(*s, s->bindings.load()->cube_profile, s->present.load())) return false;
  // The runtime's sources on the cube's hand give way to the cube's.
  const std::string hand_prefix = params_.hand_path + "/";
  for (XrPath source : runtime_sources) {
    if (!layer_->path_string(source).starts_with(hand_prefix)) sources.push_back(source);
  }
  sources.push_back(slot->binding);
  return true;
}

bool CubeHooks::input_source_name(XrSession session, const XrInputSourceLocalizedNameGetInfo& info,
                                  std::string& name) {
  const SessionState* s = sessions_.find(session);
  const SessionBindings* b = s ? s->bindings.load(std::memory_order_acquire) : nullptr;
  if (b == nullptr || !cube_answers(*s, b->cube_profile, s->present.load())) return false;
  const auto slot = std::find_if(b->slots.begin(), b->slots.end(),
                                 [&](const auto& x) { return x->binding == info.sourcePath; });
  if (slot == b->slots.end()) return false;
  const auto add = [&](const std::string& part) { name += (name.empty() ? "" : " ") + part; };
  if (info.whichComponents & XR_INPUT_SOURCE_LOCALIZED_NAME_USER_PATH_BIT) {
    add(params_.hand_path == "/user/hand/left" ? "Left hand" : "Right hand");
  }
  if (info.whichComponents & XR_INPUT_SOURCE_LOCALIZED_NAME_INTERACTION_PROFILE_BIT) {
    add("Instrumented cube");
  }
  if (info.whichComponents & XR_INPUT_SOURCE_LOCALIZED_NAME_COMPONENT_BIT) {
    add(localized_name((*slot)->input));
  }
  return !name.empty();
}

}  // namespace cubexr::driver

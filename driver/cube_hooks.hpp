// The cube's behaviour in the layer (LayerHooks): its own interaction profile and the emulated
// ones (cube_profile.hpp), action states from the tracker's grip values, action spaces located
// from the tracker's pose, the current interaction profile and its change events.
//
// Per session, at xrAttachSessionActionSets (after which the bindings cannot change), the hooks
// choose the profile the cube answers for its hand (its own when the application suggested it,
// else the first emulated profile, in configuration order, the application suggested) and build
// a table: action (+ subaction path) -> cube input -> a slot of state. The table is published with
// one atomic store; the frame path (sync, action states, locate) reads it without a lock and
// allocates nothing. Spaces: T_X_cube = T_X_S · T_S_C · T_C_W · T_W_B · poseInActionSpace, where
// S is the registration space (STAGE by default; the layer creates one per session below the
// application) and T_X_S comes from the runtime (xrLocateSpace of S in X). Without a camera
// T_S_W · T_W_B is the IMU's orientation at a configured place (CubeHooksParams::camera).
//
// When the cube is not present (cube_source.hpp): actions bound through the cube's own profile
// are inactive; actions bound through an emulated profile keep the runtime's answer (the real
// controller), so the layer never takes a working controller away.
#pragma once

#include <openxr/openxr.h>

#include <Eigen/Geometry>
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "driver/cube_profile.hpp"
#include "driver/cube_source.hpp"
#include "driver/handle_map.hpp"
#include "driver/layer_config.hpp"
#include "driver/layer_hooks.hpp"

namespace cubexr::driver {

struct CubeHooksParams {
  // The cube's hand.
  std::string hand_path = "/user/hand/right";
  // In order of preference; each one of emulatable_profiles().
  std::vector<std::string> emulated_profiles = emulatable_profiles();
  // The reference space the camera is registered in, and the camera's pose in it.
  XrReferenceSpaceType registration_space = XR_REFERENCE_SPACE_TYPE_STAGE;
  Eigen::Isometry3d T_S_C = Eigen::Isometry3d::Identity();
  // A camera is configured. Without one the tracker's world W is the IMU's alone (gravity-
  // aligned, its heading the cube's at the start: TrackerCore::snapshot), placed in S by
  // R_S_W_without_camera(), and the cube sits at p_S_without_camera: orientation valid and
  // tracked while the IMU streams, position valid, never tracked (a fixed, inferred position,
  // as OpenXR allows for XR_SPACE_LOCATION_POSITION_VALID_BIT without _TRACKED_BIT).
  bool camera = true;
  Eigen::Vector3d p_S_without_camera = default_p_S_without_camera();
  // The per-sensor inputs (/input/fsr_N/value) are the sensor's force over this (the grip's
  // full scale, force::GripForceParams).
  double force_full_scale_n = 20.0;
};

// Without a camera, W in S: W's up (+z) is S's up (+y), W's +y is S's forward (-z), W's +x is
// S's +x. A cube that starts level with its +z face up, +y face away from the user and +x face
// to the right is reported with B's axes so: x along S's x, +y forward (-z), +z up (+y).
Eigen::Matrix3d R_S_W_without_camera();

class CubeHooks final : public LayerHooks {
 public:
  // `source` must outlive the hooks (or be owned by them: see TrackerHost).
  CubeHooks(CubeHooksParams params, std::shared_ptr<const CubeSource> source);
  ~CubeHooks() override;

  const char* name() const override { return "instrumented cube"; }

  void on_layer_ready(CubeLayer& layer) override;
  bool keep_from_runtime(const ProfileBindings& suggestion) override;
  void on_session_created(const SessionRecord& session) override;
  void on_session_destroying(XrSession session) override;
  void on_space_created(const SpaceRecord& space) override;
  void on_space_destroying(XrSpace space) override;
  void on_action_sets_attached(const SessionRecord& session) override;
  void on_instance_destroying() override;

  void after_sync_actions(XrSession session, const XrActionsSyncInfo& info,
                          XrResult& result) override;
  void after_get_action_state(XrSession session, const XrActionStateGetInfo& info,
                              XrActionStateBoolean& state, XrResult& result) override;
  void after_get_action_state(XrSession session, const XrActionStateGetInfo& info,
                              XrActionStateFloat& state, XrResult& result) override;
  void after_get_action_state(XrSession session, const XrActionStateGetInfo& info,
                              XrActionStatePose& state, XrResult& result) override;
  void after_locate_space(XrSpace space, XrSpace base_space, XrTime time, XrSpaceLocation& location,
                          XrResult& result) override;
  void after_get_current_interaction_profile(XrSession session, XrPath top_level_user_path,
                                             XrInteractionProfileState& state,
                                             XrResult& result) override;
  bool next_event(XrEventDataBuffer& event) override;
  bool bound_sources(XrSession session, XrAction action, const std::vector<XrPath>& runtime_sources,
                     std::vector<XrPath>& sources) override;
  bool input_source_name(XrSession session, const XrInputSourceLocalizedNameGetInfo& info,
                         std::string& name) override;

  // The profile the cube answers in `session` (XR_NULL_PATH before attach or when the
  // application suggested none the cube can answer). For tests.
  XrPath answered_profile(XrSession session) const;

 private:
  struct Slot;
  struct SessionBindings;
  struct SessionState;
  struct CubeSpace;

  // The cube answers in place of the runtime: while it is there, and for its own profile also
  // while it is lost once seen (never seen: a missing device, the runtime's answers stand).
  static bool cube_answers(const SessionState& s, bool cube_profile, bool present);
  const Slot* find_slot(const SessionState& session, XrAction action, XrPath subaction) const;
  // The slot whose state replaces the runtime's answer to `info`; nullptr: the runtime's stands.
  const Slot* answering_slot(XrSession session, const XrActionStateGetInfo& info,
                             XrResult result) const;
  bool subaction_matches(XrPath subaction) const;
  // The flags of the cube's pose in S (PoseSnapshot's, section "Flags").
  XrSpaceLocationFlags cube_flags(const tracker::PoseSnapshot& s) const;
  // W's rotation into S: through the camera (T_S_C T_C_W), or R_S_W_without_camera().
  Eigen::Matrix3d R_S_W(const tracker::PoseSnapshot& s) const;
  // The cube's body in S: T_S_C T_C_W T_W_B, or without a camera its orientation at
  // p_S_without_camera.
  Eigen::Isometry3d T_S_B(const tracker::PoseSnapshot& s) const;
  // The cube's body in S at host time t_ns; false when not known.
  bool locate_in_registration_space(const CubeSpace& space, int64_t t_ns, Eigen::Isometry3d& T_S_X,
                                    tracker::PoseSnapshot& snapshot) const;
  void destroy_session_state(SessionState* state);

  CubeHooksParams params_;
  std::shared_ptr<const CubeSource> source_;
  CubeLayer* layer_ = nullptr;
  XrPath hand_path_ = XR_NULL_PATH;
  XrPath cube_profile_path_ = XR_NULL_PATH;

  HandleMap<XrSession, SessionState> sessions_;
  HandleMap<XrSpace, CubeSpace> spaces_;
  // Cold paths (creation, destruction, attach, events).
  mutable std::mutex mutex_;
  std::vector<SessionState*> session_list_;
  std::vector<std::pair<XrSpace, CubeSpace*>> space_list_;
};

}  // namespace cubexr::driver

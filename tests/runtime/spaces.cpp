// Reference spaces, action spaces and xrLocateSpace / xrLocateViews. Everything is located through
// STAGE: STAGE is the floor-level origin; LOCAL is STAGE raised 1.6 m (kStageFromLocal, no
// rotation), i.e. a standing user's eye height; VIEW (the head) sits still at LOCAL's origin.
// Nothing moves, so velocities are zero (and valid) whenever both spaces are located.
#include <algorithm>
#include <optional>

#include "tests/runtime/api.hpp"
#include "tests/runtime/guard.hpp"
#include "tests/runtime/handles.hpp"
#include "tests/runtime/pose_math.hpp"
#include "tests/runtime/simulated_controller.hpp"

namespace cubexr::test_runtime {
namespace {

constexpr double kLocalHeightInStage_m = 1.6;
constexpr double kHalfIpd_m = 0.032;
constexpr float kHalfFov_rad = 0.785398f;   // 45 degrees on each side
constexpr float kStageHalfExtent_m = 1.5f;  // a 3 m x 3 m play area

Pose reference_in_stage(XrReferenceSpaceType type) {
  Pose T;
  if (type == XR_REFERENCE_SPACE_TYPE_LOCAL || type == XR_REFERENCE_SPACE_TYPE_VIEW) {
    T.p = Eigen::Vector3d(0.0, kLocalHeightInStage_m, 0.0);
  }
  return T;
}

bool is_supported_reference(XrReferenceSpaceType t) {
  return t == XR_REFERENCE_SPACE_TYPE_VIEW || t == XR_REFERENCE_SPACE_TYPE_LOCAL ||
         t == XR_REFERENCE_SPACE_TYPE_STAGE;
}

bool is_known_reference(XrReferenceSpaceType t) {
  return is_supported_reference(t) || t == XR_REFERENCE_SPACE_TYPE_UNBOUNDED_MSFT ||
         t == XR_REFERENCE_SPACE_TYPE_COMBINED_EYE_VARJO;
}

// The space's pose in STAGE now, or nothing when it is not located (an inactive action).
std::optional<Pose> space_in_stage(const SpaceObj& space) {
  if (!space.is_action_space) return reference_in_stage(space.reference) * from_xr(space.offset);
  Registry& r = registry();
  const SessionObj* session = r.session(space.session);
  if (session == nullptr || r.action(space.action) == nullptr || session->bound_profile == nullptr)
    return std::nullopt;
  const auto per_action = session->action_states.find(handle_value(space.action));
  if (per_action == session->action_states.end()) return std::nullopt;
  const auto snapshot = per_action->second.find(space.subaction);
  if (snapshot == per_action->second.end() || !snapshot->second.active ||
      snapshot->second.pose_component == nullptr) {
    return std::nullopt;
  }
  const auto source = pose_in_stage(*r.instance(session->instance), *session->bound_profile,
                                    snapshot->second.pose_hand, *snapshot->second.pose_component);
  if (!source) return std::nullopt;
  return *source * from_xr(space.offset);
}

constexpr XrSpaceLocationFlags kLocatedFlags =
    XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_POSITION_VALID_BIT |
    XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT | XR_SPACE_LOCATION_POSITION_TRACKED_BIT;

}  // namespace

XRAPI_ATTR XrResult XRAPI_CALL enumerate_reference_spaces(XrSession session,
                                                          uint32_t spaceCapacityInput,
                                                          uint32_t* spaceCountOutput,
                                                          XrReferenceSpaceType* spaces) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().session(session) == nullptr) return XR_ERROR_HANDLE_INVALID;
    return write_array(std::vector<XrReferenceSpaceType>{XR_REFERENCE_SPACE_TYPE_VIEW,
                                                         XR_REFERENCE_SPACE_TYPE_LOCAL,
                                                         XR_REFERENCE_SPACE_TYPE_STAGE},
                       spaceCapacityInput, spaceCountOutput, spaces);
  });
}

XRAPI_ATTR XrResult XRAPI_CALL create_reference_space(XrSession session,
                                                      const XrReferenceSpaceCreateInfo* createInfo,
                                                      XrSpace* space) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().session(session) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(createInfo, XR_TYPE_REFERENCE_SPACE_CREATE_INFO) || space == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (!is_known_reference(createInfo->referenceSpaceType)) return XR_ERROR_VALIDATION_FAILURE;
    if (!is_supported_reference(createInfo->referenceSpaceType))
      return XR_ERROR_REFERENCE_SPACE_UNSUPPORTED;
    if (!is_valid_pose(createInfo->poseInReferenceSpace)) return XR_ERROR_POSE_INVALID;
    SpaceObj& s = registry().add_space();
    s.session = session;
    s.reference = createInfo->referenceSpaceType;
    s.offset = to_xr(from_xr(createInfo->poseInReferenceSpace));  // normalised
    *space = s.handle;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL get_reference_space_bounds_rect(
    XrSession session, XrReferenceSpaceType referenceSpaceType, XrExtent2Df* bounds) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().session(session) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (bounds == nullptr || !is_known_reference(referenceSpaceType))
      return XR_ERROR_VALIDATION_FAILURE;
    if (!is_supported_reference(referenceSpaceType)) return XR_ERROR_REFERENCE_SPACE_UNSUPPORTED;
    if (referenceSpaceType == XR_REFERENCE_SPACE_TYPE_STAGE) {
      *bounds = {2.0f * kStageHalfExtent_m, 2.0f * kStageHalfExtent_m};
      return XR_SUCCESS;
    }
    *bounds = {0.0f, 0.0f};
    return XR_SPACE_BOUNDS_UNAVAILABLE;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL create_action_space(XrSession session,
                                                   const XrActionSpaceCreateInfo* createInfo,
                                                   XrSpace* space) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    Registry& r = registry();
    const SessionObj* s = r.session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(createInfo, XR_TYPE_ACTION_SPACE_CREATE_INFO) || space == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    const ActionObj* action = r.action(createInfo->action);
    if (action == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (action->instance != s->instance)
      return XR_ERROR_VALIDATION_FAILURE;  // a different instance's action
    if (action->type != XR_ACTION_TYPE_POSE_INPUT) return XR_ERROR_ACTION_TYPE_MISMATCH;
    if (createInfo->subactionPath != XR_NULL_PATH) {
      if (r.instance(s->instance)->paths.lookup(createInfo->subactionPath) == nullptr)
        return XR_ERROR_PATH_INVALID;
      const auto& subs = action->subaction_paths;
      if (std::find(subs.begin(), subs.end(), createInfo->subactionPath) == subs.end())
        return XR_ERROR_PATH_UNSUPPORTED;
    }
    if (!is_valid_pose(createInfo->poseInActionSpace)) return XR_ERROR_POSE_INVALID;
    SpaceObj& sp = r.add_space();
    sp.session = session;
    sp.is_action_space = true;
    sp.action = createInfo->action;
    sp.subaction = createInfo->subactionPath;
    sp.offset = to_xr(from_xr(createInfo->poseInActionSpace));
    *space = sp.handle;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL locate_space(XrSpace space, XrSpace baseSpace, XrTime time,
                                            XrSpaceLocation* location) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const SpaceObj* target = registry().space(space);
    const SpaceObj* base = registry().space(baseSpace);
    if (target == nullptr || base == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (target->session != base->session) return XR_ERROR_VALIDATION_FAILURE;
    if (!has_type(location, XR_TYPE_SPACE_LOCATION)) return XR_ERROR_VALIDATION_FAILURE;
    if (time <= 0) return XR_ERROR_TIME_INVALID;
    auto* velocity = find_in_chain<XrSpaceVelocity>(location, XR_TYPE_SPACE_VELOCITY);
    const auto T_S_target = space_in_stage(*target);
    const auto T_S_base = space_in_stage(*base);
    const bool located = T_S_target && T_S_base;
    // The device is still, so the pose does not depend on `time`.
    location->locationFlags = located ? kLocatedFlags : 0;
    location->pose = located ? to_xr(inverse(*T_S_base) * *T_S_target) : to_xr(Pose{});
    if (velocity != nullptr) {
      velocity->velocityFlags =
          located ? (XR_SPACE_VELOCITY_LINEAR_VALID_BIT | XR_SPACE_VELOCITY_ANGULAR_VALID_BIT) : 0;
      velocity->linearVelocity = {0.0f, 0.0f, 0.0f};
      velocity->angularVelocity = {0.0f, 0.0f, 0.0f};
    }
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL destroy_space(XrSpace space) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().space(space) == nullptr) return XR_ERROR_HANDLE_INVALID;
    registry().destroy_space(space);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL locate_views(XrSession session,
                                            const XrViewLocateInfo* viewLocateInfo,
                                            XrViewState* viewState, uint32_t viewCapacityInput,
                                            uint32_t* viewCountOutput, XrView* views) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().session(session) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(viewLocateInfo, XR_TYPE_VIEW_LOCATE_INFO) ||
        !has_type(viewState, XR_TYPE_VIEW_STATE) || viewCountOutput == nullptr) {
      return XR_ERROR_VALIDATION_FAILURE;
    }
    const SpaceObj* base = registry().space(viewLocateInfo->space);
    if (base == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (base->session != session) return XR_ERROR_VALIDATION_FAILURE;
    if (viewLocateInfo->viewConfigurationType != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO) {
      return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    }
    if (viewLocateInfo->displayTime <= 0) return XR_ERROR_TIME_INVALID;
    *viewCountOutput = 2;
    if (viewCapacityInput == 0) return XR_SUCCESS;
    if (views == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    if (viewCapacityInput < 2) return XR_ERROR_SIZE_INSUFFICIENT;
    for (uint32_t i = 0; i < 2; ++i) {
      if (views[i].type != XR_TYPE_VIEW) return XR_ERROR_VALIDATION_FAILURE;
    }
    const auto T_S_base = space_in_stage(*base);
    viewState->viewStateFlags = T_S_base ? kLocatedFlags : 0;
    for (uint32_t i = 0; i < 2; ++i) {
      Pose T_view_eye;
      T_view_eye.p = Eigen::Vector3d(i == 0 ? -kHalfIpd_m : kHalfIpd_m, 0.0, 0.0);
      const Pose T_S_eye = reference_in_stage(XR_REFERENCE_SPACE_TYPE_VIEW) * T_view_eye;
      views[i].pose = T_S_base ? to_xr(inverse(*T_S_base) * T_S_eye) : to_xr(Pose{});
      views[i].fov = {-kHalfFov_rad, kHalfFov_rad, kHalfFov_rad, -kHalfFov_rad};
    }
    return XR_SUCCESS;
  });
}

}  // namespace cubexr::test_runtime

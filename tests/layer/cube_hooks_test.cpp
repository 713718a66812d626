// CubeHooks over the fake next layer with a scripted cube: the cube's own profile kept from the
// runtime, emulation, action states and their change tracking, action spaces located through the
// registration space, the current interaction profile and its change events.
#include "driver/cube_hooks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "tests/layer/fake_next_layer.hpp"

namespace cubexr::driver {
namespace {

using cubexr::test::xr_struct;
using test::g_fake;

class ScriptedCube final : public CubeSource {
 public:
  tracker::PoseSnapshot latest() const override { return snapshot; }
  tracker::PoseSnapshot predict(int64_t t_ns) const override {
    return tracker::predict(snapshot, t_ns);
  }
  tracker::PoseSnapshot snapshot;
};

constexpr int64_t kNow = 5'000'000'000;

// A cube streaming and tracked, 1.2 N of 20 N on sensor 0.
tracker::PoseSnapshot tracked_cube() {
  tracker::PoseSnapshot s;
  s.sequence = 1;
  s.t_ns = kNow;
  s.state = tracker::TrackingState::kTracking;
  s.orientation_valid = s.orientation_tracked = true;
  s.position_valid = s.position_tracked = true;
  s.heading_from_camera = s.world_aligned = true;
  s.p_W_B = {0.1, 0.2, 0.3};
  s.force_stale = false;
  s.force_time_ns = kNow - 1000;
  s.squeeze = 0.3;
  s.channel_force_n = {1.2, 0.0, 0.0};
  return s;
}

class CubeHooksTest : public test::LayerFixture {
 protected:
  void SetUp() override {
    cube_ = std::make_shared<ScriptedCube>();
    cube_->snapshot = tracked_cube();
    auto hooks = std::make_unique<CubeHooks>(params_, cube_);
    hooks_ = hooks.get();
    make(std::move(hooks));
    session_ = create_session();
    set_ = create_set();
    grip_ = create_action(set_, "grip", XR_ACTION_TYPE_POSE_INPUT);
    squeeze_ = create_action(set_, "squeeze", XR_ACTION_TYPE_FLOAT_INPUT);
    click_ = create_action(set_, "click", XR_ACTION_TYPE_BOOLEAN_INPUT);
    fsr_ = create_action(set_, "fsr0", XR_ACTION_TYPE_FLOAT_INPUT);
  }

  XrPath p(const std::string& text) { return path(text); }
  void suggest_cube() {
    ASSERT_EQ(suggest(kCube, {{grip_, p("/user/hand/right/input/grip/pose")},
                              {squeeze_, p("/user/hand/right/input/squeeze/value")},
                              {click_, p("/user/hand/right/input/squeeze/click")},
                              {fsr_, p("/user/hand/right/input/fsr_0/value")}}),
              XR_SUCCESS);
  }
  void suggest_simple() {
    ASSERT_EQ(suggest(kSimple, {{grip_, p("/user/hand/right/input/grip/pose")},
                                {click_, p("/user/hand/right/input/select/click")}}),
              XR_SUCCESS);
  }
  void attach() {
    auto info = xr_struct<XrSessionActionSetsAttachInfo>(XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
    info.countActionSets = 1;
    info.actionSets = &set_;
    ASSERT_EQ(layer().attach_session_action_sets(session_, &info), XR_SUCCESS);
  }
  XrResult sync() {
    XrActiveActionSet active{set_, XR_NULL_PATH};
    auto info = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
    info.countActiveActionSets = 1;
    info.activeActionSets = &active;
    return layer().sync_actions(session_, &info);
  }
  XrActionStateFloat float_state(XrAction action, XrPath subaction = XR_NULL_PATH) {
    auto info = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
    info.action = action;
    info.subactionPath = subaction;
    auto state = xr_struct<XrActionStateFloat>(XR_TYPE_ACTION_STATE_FLOAT);
    EXPECT_EQ(layer().get_action_state_float(session_, &info, &state), XR_SUCCESS);
    return state;
  }
  XrActionStateBoolean bool_state(XrAction action) {
    auto info = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
    info.action = action;
    auto state = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
    EXPECT_EQ(layer().get_action_state_boolean(session_, &info, &state), XR_SUCCESS);
    return state;
  }
  XrActionStatePose pose_state(XrAction action) {
    auto info = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
    info.action = action;
    auto state = xr_struct<XrActionStatePose>(XR_TYPE_ACTION_STATE_POSE);
    EXPECT_EQ(layer().get_action_state_pose(session_, &info, &state), XR_SUCCESS);
    return state;
  }
  XrSpace action_space(XrAction action, XrPosef pose = {{0, 0, 0, 1}, {0, 0, 0}}) {
    auto info = xr_struct<XrActionSpaceCreateInfo>(XR_TYPE_ACTION_SPACE_CREATE_INFO);
    info.action = action;
    info.poseInActionSpace = pose;
    XrSpace space = XR_NULL_HANDLE;
    EXPECT_EQ(layer().create_action_space(session_, &info, &space), XR_SUCCESS);
    return space;
  }
  XrSpace stage() {
    auto info = xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
    info.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_STAGE;
    info.poseInReferenceSpace = {{0, 0, 0, 1}, {0, 0, 0}};
    XrSpace space = XR_NULL_HANDLE;
    EXPECT_EQ(layer().create_reference_space(session_, &info, &space), XR_SUCCESS);
    return space;
  }
  int events() {
    int n = 0;
    for (int i = 0; i < 10; ++i) {
      auto event = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
      if (layer().poll_event(&event) != XR_SUCCESS) break;
      EXPECT_EQ(event.type, XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED);
      EXPECT_EQ(reinterpret_cast<XrEventDataInteractionProfileChanged&>(event).session, session_);
      ++n;
    }
    return n;
  }
  // The runtime places S at `pose` in the base space, fully tracked.
  void runtime_places_S_at(const XrPosef& pose) {
    g_fake.located_pose = pose;
    g_fake.located_flags =
        XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT |
        XR_SPACE_LOCATION_POSITION_VALID_BIT | XR_SPACE_LOCATION_POSITION_TRACKED_BIT;
  }
  XrPath current_profile() {
    auto state = xr_struct<XrInteractionProfileState>(XR_TYPE_INTERACTION_PROFILE_STATE);
    EXPECT_EQ(layer().get_current_interaction_profile(session_, p("/user/hand/right"), &state),
              XR_SUCCESS);
    return state.interactionProfile;
  }

  CubeHooksParams params_;
  std::shared_ptr<ScriptedCube> cube_;
  CubeHooks* hooks_ = nullptr;
  XrSession session_ = XR_NULL_HANDLE;
  XrActionSet set_ = XR_NULL_HANDLE;
  XrAction grip_ = XR_NULL_HANDLE, squeeze_ = XR_NULL_HANDLE, click_ = XR_NULL_HANDLE,
           fsr_ = XR_NULL_HANDLE;
};

TEST_F(CubeHooksTest, KeepsItsOwnProfileFromTheRuntimeAndCreatesTheRegistrationSpace) {
  EXPECT_EQ(g_fake.last_reference_space, XR_REFERENCE_SPACE_TYPE_STAGE);
  suggest_cube();
  EXPECT_EQ(g_fake.suggest_calls, 0);
  suggest_simple();
  EXPECT_EQ(g_fake.suggest_calls, 1);  // an emulated profile still reaches the runtime
  attach();
  EXPECT_EQ(hooks_->answered_profile(session_), kCube);  // its own profile first
}

TEST_F(CubeHooksTest, AnswersTheGripAndTracksChanges) {
  suggest_cube();
  attach();
  ASSERT_EQ(sync(), XR_SUCCESS);
  XrActionStateFloat squeeze = float_state(squeeze_);
  EXPECT_TRUE(squeeze.isActive);
  EXPECT_FLOAT_EQ(squeeze.currentState, 0.3f);
  EXPECT_FALSE(squeeze.changedSinceLastSync);  // it was inactive before
  EXPECT_EQ(squeeze.lastChangeTime, kNow - 1000);
  EXPECT_FLOAT_EQ(float_state(fsr_).currentState, 0.06f);  // 1.2 N / 20 N
  EXPECT_FALSE(bool_state(click_).currentState);
  EXPECT_TRUE(pose_state(grip_).isActive);

  cube_->snapshot.squeeze = 0.7;
  cube_->snapshot.click = true;
  cube_->snapshot.force_time_ns = kNow + 5000;
  ASSERT_EQ(sync(), XR_SUCCESS);
  squeeze = float_state(squeeze_);
  EXPECT_FLOAT_EQ(squeeze.currentState, 0.7f);
  EXPECT_TRUE(squeeze.changedSinceLastSync);
  EXPECT_EQ(squeeze.lastChangeTime, kNow + 5000);
  const XrActionStateBoolean click = bool_state(click_);
  EXPECT_TRUE(click.currentState);
  EXPECT_TRUE(click.changedSinceLastSync);

  ASSERT_EQ(sync(), XR_SUCCESS);  // nothing changed
  EXPECT_FALSE(float_state(squeeze_).changedSinceLastSync);
  EXPECT_EQ(float_state(squeeze_).lastChangeTime, kNow + 5000);
  // The cube's hand answers; the other one does not come from the cube.
  EXPECT_TRUE(float_state(squeeze_, p("/user/hand/right")).isActive);
  EXPECT_FALSE(float_state(squeeze_, p("/user/hand/left")).isActive);
}

TEST_F(CubeHooksTest, LostCubeMakesItsProfileInactive) {
  suggest_cube();
  attach();
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_EQ(events(), 1);  // the cube appeared: its profile is current
  EXPECT_EQ(current_profile(), kCube);

  cube_->snapshot.state = tracker::TrackingState::kLost;
  cube_->snapshot.orientation_valid = false;
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_FALSE(float_state(squeeze_).isActive);
  EXPECT_FALSE(bool_state(click_).isActive);
  EXPECT_FALSE(pose_state(grip_).isActive);
  EXPECT_EQ(events(), 1);
  EXPECT_EQ(current_profile(), XR_NULL_PATH);

  cube_->snapshot = tracked_cube();
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_TRUE(float_state(squeeze_).isActive);
  EXPECT_EQ(events(), 1);
  EXPECT_EQ(events(), 0);
}

TEST_F(CubeHooksTest, ACubeNeverSeenLeavesTheRuntimesControllerToTheApplication) {
  // A configured cube that is not there (off, out of range): the application keeps the runtime's
  // controller, also for actions bound to the cube's own profile.
  suggest_cube();
  suggest_simple();
  attach();
  g_fake.runtime_active = true;
  g_fake.runtime_value = 1.0f;
  g_fake.runtime_profile = kSimple;
  cube_->snapshot = tracker::PoseSnapshot{};  // nothing from the device yet
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_TRUE(bool_state(click_).isActive);  // the runtime's
  EXPECT_TRUE(bool_state(click_).currentState);
  EXPECT_EQ(current_profile(), kSimple);
  EXPECT_EQ(events(), 0);

  cube_->snapshot = tracked_cube();  // it comes: the cube answers (not clicked)
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_EQ(events(), 1);
  EXPECT_EQ(current_profile(), kCube);
  EXPECT_FALSE(bool_state(click_).currentState);

  cube_->snapshot.state = tracker::TrackingState::kLost;  // seen, then lost: inactive
  cube_->snapshot.orientation_valid = false;
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_FALSE(bool_state(click_).isActive);
  EXPECT_FALSE(pose_state(grip_).isActive);
  EXPECT_EQ(current_profile(), XR_NULL_PATH);
  EXPECT_EQ(events(), 1);
}

TEST_F(CubeHooksTest, ForceSilentMakesTheGripInactiveButNotThePose) {
  suggest_cube();
  attach();
  cube_->snapshot.force_stale = true;
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_FALSE(float_state(squeeze_).isActive);
  EXPECT_TRUE(pose_state(grip_).isActive);
}

TEST_F(CubeHooksTest, InactiveActionSetAndUnfocusedSessionAreInactive) {
  suggest_cube();
  attach();
  auto info = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);  // no active set
  ASSERT_EQ(layer().sync_actions(session_, &info), XR_SUCCESS);
  EXPECT_FALSE(float_state(squeeze_).isActive);
  EXPECT_FALSE(pose_state(grip_).isActive);
}

TEST_F(CubeHooksTest, EmulatedProfileKeepsTheRealControllerWhileTheCubeIsAway) {
  suggest_simple();
  attach();
  EXPECT_EQ(hooks_->answered_profile(session_), kSimple);
  g_fake.runtime_active = true;
  g_fake.runtime_value = 1.0f;
  g_fake.runtime_profile = kSimple;
  cube_->snapshot.state = tracker::TrackingState::kLost;
  cube_->snapshot.orientation_valid = false;
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_TRUE(bool_state(click_).isActive);  // the runtime's
  EXPECT_TRUE(bool_state(click_).currentState);
  EXPECT_EQ(current_profile(), kSimple);  // the runtime's answer stands

  cube_->snapshot = tracked_cube();  // not clicked
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_TRUE(bool_state(click_).isActive);
  EXPECT_FALSE(bool_state(click_).currentState);  // the cube's
  // An action the profile binds nowhere the cube answers stays the runtime's.
  EXPECT_FLOAT_EQ(float_state(squeeze_).currentState, 1.0f);
}

TEST_F(CubeHooksTest, EmulatedProfilesInConfiguredOrderAndOnlyForTheConfiguredHand) {
  suggest_simple();
  ASSERT_EQ(suggest(p("/interaction_profiles/valve/index_controller"),
                    {{squeeze_, p("/user/hand/left/input/squeeze/value")}}),
            XR_SUCCESS);
  attach();
  // Index comes first in the default order but binds nothing on the right hand.
  EXPECT_EQ(hooks_->answered_profile(session_), kSimple);
}

TEST_F(CubeHooksTest, LocatesTheCubeThroughTheRegistrationSpace) {
  suggest_cube();
  attach();
  const XrSpace grip_space = action_space(grip_, {{0, 0, 0, 1}, {0.0f, 0.0f, 0.05f}});
  const XrSpace base = stage();
  cube_->snapshot.v_W_B = {1.0, 0.0, 0.0};
  // S in the base space: turned 90° about +y, 1 m up.
  const float h = std::sqrt(0.5f);
  runtime_places_S_at({{0.0f, h, 0.0f, h}, {0.0f, 1.0f, 0.0f}});
  auto velocity = xr_struct<XrSpaceVelocity>(XR_TYPE_SPACE_VELOCITY);
  auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  location.next = &velocity;
  ASSERT_EQ(layer().locate_space(grip_space, base, kNow, &location), XR_SUCCESS);
  EXPECT_EQ(location.locationFlags, g_fake.located_flags);
  // T_S_C and T_C_W identity: the point (0.1, 0.2, 0.35) of S; R_y(90°) maps x -> -z, z -> x.
  EXPECT_NEAR(location.pose.position.x, 0.35f, 1e-5);
  EXPECT_NEAR(location.pose.position.y, 1.2f, 1e-5);
  EXPECT_NEAR(location.pose.position.z, -0.1f, 1e-5);
  EXPECT_TRUE(velocity.velocityFlags & XR_SPACE_VELOCITY_LINEAR_VALID_BIT);
  EXPECT_NEAR(velocity.linearVelocity.z, -1.0f, 1e-5);

  // Occluded: the position is valid, not tracked.
  cube_->snapshot.position_tracked = false;
  ASSERT_EQ(layer().locate_space(grip_space, base, kNow, &location), XR_SUCCESS);
  EXPECT_TRUE(location.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT);
  EXPECT_FALSE(location.locationFlags & XR_SPACE_LOCATION_POSITION_TRACKED_BIT);
  // Prediction: 10 ms later the cube has moved 1 cm along W's x.
  cube_->snapshot.position_tracked = true;
  ASSERT_EQ(layer().locate_space(grip_space, base, kNow + 10'000'000, &location), XR_SUCCESS);
  EXPECT_NEAR(location.pose.position.z, -0.11f, 1e-5);

  // The cube as the base: the inverse (S at the base space's origin).
  g_fake.located_pose = {{0, 0, 0, 1}, {0, 0, 0}};
  ASSERT_EQ(layer().locate_space(base, grip_space, kNow, &location), XR_SUCCESS);
  EXPECT_NEAR(location.pose.position.x, -0.1f, 1e-5);
  EXPECT_NEAR(location.pose.position.z, -0.35f, 1e-5);

  // Lost: nothing valid.
  cube_->snapshot.state = tracker::TrackingState::kLost;
  cube_->snapshot.orientation_valid = false;
  ASSERT_EQ(layer().locate_space(grip_space, base, kNow, &location), XR_SUCCESS);
  EXPECT_EQ(location.locationFlags, 0u);
  EXPECT_EQ(velocity.velocityFlags, 0u);
}

TEST_F(CubeHooksTest, NothingInTheCameraFrameBeforeTheWorldIsAligned) {
  suggest_cube();
  attach();
  const XrSpace grip_space = action_space(grip_);
  cube_->snapshot.world_aligned = false;
  auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  ASSERT_EQ(layer().locate_space(grip_space, stage(), kNow, &location), XR_SUCCESS);
  EXPECT_EQ(location.locationFlags, 0u);
}

TEST_F(CubeHooksTest, SessionDestructionTakesTheRegistrationSpace) {
  suggest_cube();
  attach();
  action_space(grip_);
  const int before = g_fake.destroy_space_calls;
  ASSERT_EQ(layer().destroy_session(session_), XR_SUCCESS);
  EXPECT_EQ(g_fake.destroy_space_calls, before + 1);
  EXPECT_EQ(hooks_->answered_profile(session_), XR_NULL_PATH);
}

TEST_F(CubeHooksTest, BoundSourcesAndTheirNames) {
  suggest_cube();
  attach();
  ASSERT_EQ(sync(), XR_SUCCESS);
  auto info = xr_struct<XrBoundSourcesForActionEnumerateInfo>(
      XR_TYPE_BOUND_SOURCES_FOR_ACTION_ENUMERATE_INFO);
  info.action = squeeze_;
  uint32_t count = 0;
  ASSERT_EQ(layer().enumerate_bound_sources_for_action(session_, &info, 0, &count, nullptr),
            XR_SUCCESS);
  ASSERT_EQ(count, 1u);
  XrPath source = XR_NULL_PATH;
  ASSERT_EQ(layer().enumerate_bound_sources_for_action(session_, &info, 1, &count, &source),
            XR_SUCCESS);
  EXPECT_EQ(source, p("/user/hand/right/input/squeeze/value"));

  auto name_info =
      xr_struct<XrInputSourceLocalizedNameGetInfo>(XR_TYPE_INPUT_SOURCE_LOCALIZED_NAME_GET_INFO);
  name_info.sourcePath = source;
  name_info.whichComponents = XR_INPUT_SOURCE_LOCALIZED_NAME_USER_PATH_BIT |
                              XR_INPUT_SOURCE_LOCALIZED_NAME_INTERACTION_PROFILE_BIT |
                              XR_INPUT_SOURCE_LOCALIZED_NAME_COMPONENT_BIT;
  char buffer[64] = {};
  ASSERT_EQ(layer().get_input_source_localized_name(session_, &name_info, 0, &count, nullptr),
            XR_SUCCESS);
  EXPECT_EQ(count, std::strlen("Right hand Instrumented cube Grip force") + 1);
  EXPECT_EQ(layer().get_input_source_localized_name(session_, &name_info, 3, &count, buffer),
            XR_ERROR_SIZE_INSUFFICIENT);
  ASSERT_EQ(
      layer().get_input_source_localized_name(session_, &name_info, sizeof(buffer), &count, buffer),
      XR_SUCCESS);
  EXPECT_STREQ(buffer, "Right hand Instrumented cube Grip force");
}

// ---- without a camera (issue 19, bug 2) ---------------------------------------------------

// The IMU-only cube: orientation valid and tracked, no world placement in a camera.
tracker::PoseSnapshot imu_only_cube(const Eigen::Quaterniond& q_W_B) {
  tracker::PoseSnapshot s = tracked_cube();
  s.state = tracker::TrackingState::kSearching;
  s.position_valid = s.position_tracked = false;
  s.heading_from_camera = s.world_aligned = false;
  s.p_W_B = {0.0, 0.0, 0.0};
  s.set_q_W_B(q_W_B);
  s.w_B = {0.0, 0.0, 0.5};
  return s;
}

class CubeHooksWithoutCameraTest : public CubeHooksTest {
 protected:
  void SetUp() override {
    params_.camera = false;
    params_.p_S_without_camera = Eigen::Vector3d(0.25, 0.9, -0.3);
    CubeHooksTest::SetUp();
  }
};

TEST_F(CubeHooksWithoutCameraTest, TheOrientationAtTheConfiguredPlace) {
  suggest_cube();
  attach();
  constexpr double kPi = 3.14159265358979323846;
  // Tilted 30° about W's x (the IMU's world: z up).
  cube_->snapshot =
      imu_only_cube(Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 6, Eigen::Vector3d::UnitX())));
  ASSERT_EQ(sync(), XR_SUCCESS);
  EXPECT_TRUE(pose_state(grip_).isActive);
  const XrSpace grip_space = action_space(grip_, {{0, 0, 0, 1}, {0.0f, 0.0f, 0.05f}});
  const XrSpace base = stage();
  runtime_places_S_at({{0, 0, 0, 1}, {0, 0, 0}});  // S is the base space
  auto velocity = xr_struct<XrSpaceVelocity>(XR_TYPE_SPACE_VELOCITY);
  auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  location.next = &velocity;
  ASSERT_EQ(layer().locate_space(grip_space, base, kNow, &location), XR_SUCCESS);
  // Orientation valid and tracked; the position valid (a fixed, inferred one), never tracked.
  EXPECT_EQ(location.locationFlags, XR_SPACE_LOCATION_ORIENTATION_VALID_BIT |
                                        XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT |
                                        XR_SPACE_LOCATION_POSITION_VALID_BIT);
  // W's z is S's y, W's y is S's -z: W is S turned -90° about x, the cube then -60° about x.
  const Eigen::Quaterniond q_S_B(Eigen::AngleAxisd(-kPi / 3, Eigen::Vector3d::UnitX()));
  const XrQuaternionf& q = location.pose.orientation;
  EXPECT_NEAR(std::abs(q.w * q_S_B.w() + q.x * q_S_B.x() + q.y * q_S_B.y() + q.z * q_S_B.z()),
              1.0, 1e-6);
  // The grip point, 5 cm along B's z from the configured place: B's z is (0, sin 60°, cos 60°).
  EXPECT_NEAR(location.pose.position.x, 0.25f, 1e-5);
  EXPECT_NEAR(location.pose.position.y, 0.9f + 0.05f * std::sqrt(3.0f) / 2.0f, 1e-5);
  EXPECT_NEAR(location.pose.position.z, -0.3f + 0.025f, 1e-5);
  // The rate is measured, the position's velocity is not.
  EXPECT_TRUE(velocity.velocityFlags & XR_SPACE_VELOCITY_ANGULAR_VALID_BIT);
  EXPECT_FALSE(velocity.velocityFlags & XR_SPACE_VELOCITY_LINEAR_VALID_BIT);

  // Lost: nothing valid.
  cube_->snapshot.state = tracker::TrackingState::kLost;
  cube_->snapshot.orientation_valid = false;
  ASSERT_EQ(layer().locate_space(grip_space, base, kNow, &location), XR_SUCCESS);
  EXPECT_EQ(location.locationFlags, 0u);
}

}  // namespace
}  // namespace cubexr::driver

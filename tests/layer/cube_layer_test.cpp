// CubeLayer over a fake next layer: the bookkeeping, the registry of child handles, the hooks and
// the exception barrier, without a loader or a runtime.
#include "driver/cube_layer.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "driver/intercepts.hpp"
#include "tests/layer/fake_next_layer.hpp"
#include "tests/support/xr_struct.hpp"

namespace cubexr::driver {
namespace {

using cubexr::test::xr_struct;
using test::fake_table;
using test::g_fake;
using test::LayerFixture;

// ---- hooks used by the tests -----------------------------------------------------------------

class ThrowingHooks final : public LayerHooks {
 public:
  const char* name() const override { return "throwing"; }
  bool keep_from_runtime(const ProfileBindings&) override { throw std::runtime_error("keep"); }
  void on_session_created(const SessionRecord&) override { throw std::runtime_error("session"); }
  void after_sync_actions(XrSession, const XrActionsSyncInfo&, XrResult&) override {
    throw std::logic_error("sync");
  }
  void after_locate_space(XrSpace, XrSpace, XrTime, XrSpaceLocation&, XrResult&) override {
    throw 42;  // not even a std::exception
  }
  bool next_event(XrEventDataBuffer&) override { throw std::runtime_error("event"); }
};

class CubeProfileHooks final : public LayerHooks {
 public:
  const char* name() const override { return "cube profile"; }
  bool keep_from_runtime(const ProfileBindings& p) override {
    return p.profile_path == "/interaction_profiles/cubexr/instrumented_cube";
  }
  void on_session_created(const SessionRecord& s) override { created = s.handle; }
  void after_get_action_state(XrSession, const XrActionStateGetInfo&, XrActionStatePose& state,
                              XrResult&) override {
    state.isActive = XR_TRUE;
  }
  bool next_event(XrEventDataBuffer& event) override {
    if (pending_events == 0) return false;
    --pending_events;
    event.type = XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED;
    return true;
  }
  XrSession created = XR_NULL_HANDLE;
  int pending_events = 1;
};

class CubeLayerTest : public LayerFixture {};

TEST_F(CubeLayerTest, RecordsHandlesAndRegistersThemToTheInstance) {
  make(std::make_unique<PassThroughHooks>());
  const XrSession session = create_session();
  ASSERT_NE(session, XR_NULL_HANDLE);
  EXPECT_EQ(Registry::get().owner(session), record_);
  ASSERT_TRUE(layer().session(session).has_value());
  EXPECT_EQ(layer().session(session)->system, XrSystemId{7});

  XrReferenceSpaceCreateInfo ref{XR_TYPE_REFERENCE_SPACE_CREATE_INFO,
                                 nullptr,
                                 XR_REFERENCE_SPACE_TYPE_STAGE,
                                 {{0, 0, 0, 1}, {0, 0, 0}}};
  XrSpace stage = XR_NULL_HANDLE;
  ASSERT_EQ(layer().create_reference_space(session, &ref, &stage), XR_SUCCESS);
  EXPECT_EQ(Registry::get().owner(stage), record_);
  EXPECT_EQ(layer().space(stage)->reference_type, XR_REFERENCE_SPACE_TYPE_STAGE);

  const XrActionSet set = create_set();
  const XrAction grip = create_action(set, "grip", XR_ACTION_TYPE_POSE_INPUT);
  EXPECT_EQ(Registry::get().owner(set), record_);
  EXPECT_EQ(Registry::get().owner(grip), record_);
  EXPECT_EQ(layer().action_set(set)->priority, 3u);
  EXPECT_EQ(layer().action(grip)->name, "grip");
  EXPECT_EQ(layer().action(grip)->action_set, set);

  XrActionSpaceCreateInfo as{XR_TYPE_ACTION_SPACE_CREATE_INFO,
                             nullptr,
                             grip,
                             XR_NULL_PATH,
                             {{0, 0, 0, 1}, {0.0f, 0.0f, -0.05f}}};
  XrSpace grip_space = XR_NULL_HANDLE;
  ASSERT_EQ(layer().create_action_space(session, &as, &grip_space), XR_SUCCESS);
  EXPECT_EQ(layer().space(grip_space)->kind, SpaceRecord::Kind::kAction);
  EXPECT_FLOAT_EQ(layer().space(grip_space)->pose.position.z, -0.05f);
  EXPECT_EQ(layer().session(session)->spaces.size(), 2u);

  // Destroying the session drops its spaces too.
  ASSERT_EQ(layer().destroy_session(session), XR_SUCCESS);
  EXPECT_EQ(Registry::get().owner(session), nullptr);
  EXPECT_EQ(Registry::get().owner(stage), nullptr);
  EXPECT_EQ(Registry::get().owner(grip_space), nullptr);
  EXPECT_FALSE(layer().space(stage).has_value());

  // Destroying the set destroys its actions.
  ASSERT_EQ(layer().destroy_action_set(set), XR_SUCCESS);
  EXPECT_EQ(Registry::get().owner(grip), nullptr);
  EXPECT_FALSE(layer().action(grip).has_value());
}

TEST_F(CubeLayerTest, RecordsSuggestionsTheRuntimeAccepted) {
  make(std::make_unique<PassThroughHooks>());
  const XrActionSet set = create_set();
  const XrAction grip = create_action(set, "grip", XR_ACTION_TYPE_POSE_INPUT);
  const XrAction select = create_action(set, "select", XR_ACTION_TYPE_BOOLEAN_INPUT);
  ASSERT_EQ(suggest(kSimple, {{grip, kGripRight}, {select, kSelectRight}}), XR_SUCCESS);
  EXPECT_EQ(g_fake.suggest_calls, 1);
  const BindingTable table = layer().bindings();
  const ProfileBindings* simple = table.find("/interaction_profiles/khr/simple_controller");
  ASSERT_NE(simple, nullptr);
  EXPECT_FALSE(simple->kept_from_runtime);
  ASSERT_EQ(simple->bindings.size(), 2u);
  EXPECT_EQ(simple->bindings[0].binding_path, "/user/hand/right/input/grip/pose");
  EXPECT_EQ(table.actions_bound_to(kSimple, "/user/hand/right/input/select/click"),
            std::vector<XrAction>{select});

  // A refusal is the application's answer and nothing is recorded (pass-through: the cube's
  // profile is unknown to the runtime).
  g_fake.suggest_result = XR_ERROR_PATH_UNSUPPORTED;
  EXPECT_EQ(suggest(kCube, {{grip, kGripRight}}), XR_ERROR_PATH_UNSUPPORTED);
  EXPECT_EQ(layer().bindings().find(kCube), nullptr);

  // Destroyed actions leave the table.
  ASSERT_EQ(layer().destroy_action(select), XR_SUCCESS);
  EXPECT_TRUE(layer().bindings().bindings_for(kSimple, select).empty());
  EXPECT_EQ(layer().bindings().bindings_for(kSimple, grip), std::vector<XrPath>{kGripRight});
}

TEST_F(CubeLayerTest, MalformedSuggestionGoesToTheRuntimeUnread) {
  make(std::make_unique<PassThroughHooks>());
  g_fake.suggest_result = XR_ERROR_VALIDATION_FAILURE;
  auto s = xr_struct<XrInteractionProfileSuggestedBinding>(
      XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
  s.interactionProfile = kSimple;
  s.countSuggestedBindings = 3;  // and no array
  EXPECT_EQ(layer().suggest_interaction_profile_bindings(&s), XR_ERROR_VALIDATION_FAILURE);
  EXPECT_EQ(layer().suggest_interaction_profile_bindings(nullptr), XR_ERROR_VALIDATION_FAILURE);
  EXPECT_EQ(g_fake.suggest_calls, 2);
  EXPECT_TRUE(layer().bindings().empty());
}

TEST_F(CubeLayerTest, HooksCanKeepAProfileFromTheRuntimeAndAnswerIt) {
  auto hooks = std::make_unique<CubeProfileHooks>();
  CubeProfileHooks* raw = hooks.get();
  make(std::move(hooks));
  const XrSession session = create_session();
  EXPECT_EQ(raw->created, session);
  const XrActionSet set = create_set();
  const XrAction grip = create_action(set, "grip", XR_ACTION_TYPE_POSE_INPUT);

  ASSERT_EQ(suggest(kCube, {{grip, kGripRight}}), XR_SUCCESS);
  EXPECT_EQ(g_fake.suggest_calls, 0);  // the runtime never saw it
  ASSERT_NE(layer().bindings().find(kCube), nullptr);
  EXPECT_TRUE(layer().bindings().find(kCube)->kept_from_runtime);
  ASSERT_EQ(suggest(kSimple, {{grip, kGripRight}}), XR_SUCCESS);
  EXPECT_EQ(g_fake.suggest_calls, 1);

  XrSessionActionSetsAttachInfo attach{XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO, nullptr, 1, &set};
  ASSERT_EQ(layer().attach_session_action_sets(session, &attach), XR_SUCCESS);
  EXPECT_EQ(layer().session(session)->attached_action_sets, std::vector<XrActionSet>{set});
  // After attachment the layer answers as a runtime does.
  EXPECT_EQ(suggest(kCube, {{grip, kGripRight}}), XR_ERROR_ACTIONSETS_ALREADY_ATTACHED);

  XrActionStateGetInfo get{XR_TYPE_ACTION_STATE_GET_INFO, nullptr, grip, XR_NULL_PATH};
  auto pose = xr_struct<XrActionStatePose>(XR_TYPE_ACTION_STATE_POSE);
  ASSERT_EQ(layer().get_action_state_pose(session, &get, &pose), XR_SUCCESS);
  EXPECT_EQ(pose.isActive, XR_TRUE);

  auto event = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
  EXPECT_EQ(layer().poll_event(&event), XR_SUCCESS);
  EXPECT_EQ(event.type, XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED);
  event.type = XR_TYPE_EVENT_DATA_BUFFER;
  EXPECT_EQ(layer().poll_event(&event), XR_EVENT_UNAVAILABLE);
}

TEST_F(CubeLayerTest, ThrowingHooksLeaveTheRuntimesAnswer) {
  make(std::make_unique<ThrowingHooks>());
  const XrSession session = create_session();
  EXPECT_EQ(Registry::get().owner(session), record_);  // recorded before the hook threw
  const XrActionSet set = create_set();
  const XrAction grip = create_action(set, "grip", XR_ACTION_TYPE_POSE_INPUT);
  EXPECT_EQ(suggest(kSimple, {{grip, kGripRight}}), XR_SUCCESS);
  EXPECT_EQ(g_fake.suggest_calls, 1);

  auto sync = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
  EXPECT_EQ(layer().sync_actions(session, &sync), XR_SUCCESS);
  EXPECT_EQ(g_fake.sync_calls, 1);

  auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  XrSpace a = g_fake.make<XrSpace>(), b = g_fake.make<XrSpace>();
  EXPECT_EQ(layer().locate_space(a, b, 1000, &location), XR_SUCCESS);
  EXPECT_EQ(location.locationFlags, XrSpaceLocationFlags{XR_SPACE_LOCATION_ORIENTATION_VALID_BIT});
  EXPECT_FLOAT_EQ(location.pose.position.y, 2.0f);

  auto event = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
  EXPECT_EQ(layer().poll_event(&event), XR_EVENT_UNAVAILABLE);
}

// A handle the layer never saw (the application's mistake) goes down unchanged, through the
// chain of the latest instance, for the layers below and the runtime to judge.
TEST_F(CubeLayerTest, UnknownHandlesGoDownUnchanged) {
  make(std::make_unique<PassThroughHooks>());
  EXPECT_EQ(Registry::get().latest_instance(), record_);
  const auto locate =
      reinterpret_cast<PFN_xrLocateSpace>(find_intercept("xrLocateSpace", record_->next));
  ASSERT_NE(locate, nullptr);
  auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  const XrSpace stranger = reinterpret_cast<XrSpace>(static_cast<uintptr_t>(0xdead0000));
  EXPECT_EQ(locate(stranger, stranger, 1, &location), XR_SUCCESS);  // the fake's answer
  EXPECT_FLOAT_EQ(location.pose.position.z, 3.0f);
  const auto sync =
      reinterpret_cast<PFN_xrSyncActions>(find_intercept("xrSyncActions", record_->next));
  auto info = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
  EXPECT_EQ(sync(XR_NULL_HANDLE, &info), XR_SUCCESS);
  EXPECT_EQ(g_fake.sync_calls, 1);
  // Functions the next layer lacks are not intercepted: the next layer's own answer stands.
  DispatchTable empty;
  EXPECT_EQ(find_intercept("xrLocateSpace", empty), nullptr);
  EXPECT_EQ(find_intercept("xrWaitFrame", record_->next), nullptr);
  EXPECT_TRUE(is_intercepted("xrGetActionStatePose"));
  EXPECT_FALSE(is_intercepted("xrWaitFrame"));
}

TEST_F(CubeLayerTest, DestroyInstanceCallsDown) {
  make(std::make_unique<PassThroughHooks>());
  EXPECT_EQ(layer().destroy_instance(), XR_SUCCESS);
  EXPECT_EQ(g_fake.destroy_instance_calls, 1);
}

TEST_F(CubeLayerTest, RegistryDropsEveryChildWithTheInstance) {
  make(std::make_unique<PassThroughHooks>());
  const XrSession session = create_session();
  const XrActionSet set = create_set();
  const XrAction action = create_action(set, "select", XR_ACTION_TYPE_BOOLEAN_INPUT);
  std::unique_ptr<InstanceRecord> owned = Registry::get().remove_instance(instance_);
  record_ = nullptr;
  ASSERT_NE(owned, nullptr);
  EXPECT_EQ(Registry::get().instance(instance_), nullptr);
  EXPECT_EQ(Registry::get().owner(session), nullptr);
  EXPECT_EQ(Registry::get().owner(set), nullptr);
  EXPECT_EQ(Registry::get().owner(action), nullptr);
}

// Several instances live at once: each handle finds its own instance's layer.
TEST(RegistryTest, SeveralInstancesKeepTheirOwnHandles) {
  Registry& registry = Registry::get();
  std::vector<InstanceRecord*> records;
  for (uint64_t i = 0; i < 3; ++i) {
    auto record = std::make_unique<InstanceRecord>();
    record->instance = reinterpret_cast<XrInstance>(static_cast<uintptr_t>(0x6a6a0000ULL + i * 64));
    record->next = fake_table();
    InstanceRecord& raw = *record;
    record->layer = std::make_unique<CubeLayer>(raw, registry, nullptr);
    records.push_back(registry.add_instance(std::move(record)));
  }
  std::vector<XrSession> sessions;
  for (InstanceRecord* record : records) {
    XrSessionCreateInfo info{XR_TYPE_SESSION_CREATE_INFO, nullptr, 0, 1};
    XrSession session = XR_NULL_HANDLE;
    ASSERT_EQ(record->layer->create_session(&info, &session), XR_SUCCESS);
    sessions.push_back(session);
  }
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(registry.owner(sessions[i]), records[i]);
    EXPECT_EQ(registry.instance(records[i]->instance), records[i]);
    EXPECT_EQ(records[i]->layer->sessions(), std::vector<XrSession>{sessions[i]});
  }
  const XrInstance middle = records[1]->instance;
  registry.remove_instance(middle);
  EXPECT_EQ(registry.owner(sessions[1]), nullptr);
  EXPECT_EQ(registry.owner(sessions[0]), records[0]);
  EXPECT_EQ(registry.owner(sessions[2]), records[2]);
  registry.remove_instance(records[0]->instance);
  registry.remove_instance(records[2]->instance);
}

// XrTime <-> host time through the extension's functions (here: XrTime = host ns + 1 s).
XrResult XRAPI_CALL fake_to_xr(XrInstance, const struct timespec* ts, XrTime* time) {
  *time = static_cast<XrTime>(ts->tv_sec) * 1'000'000'000 + ts->tv_nsec + 1'000'000'000;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_to_timespec(XrInstance, XrTime time, struct timespec* ts) {
  const int64_t host = time - 1'000'000'000;
  ts->tv_sec = static_cast<time_t>(host / 1'000'000'000);
  ts->tv_nsec = static_cast<long>(host % 1'000'000'000);
  return XR_SUCCESS;
}

TEST(TimeConverterTest, ConvertsBothWaysAndIsUnavailableWithoutTheExtension) {
  const TimeConverter none;
  EXPECT_FALSE(none.available());
  EXPECT_FALSE(none.to_xr_time(5).has_value());
  EXPECT_FALSE(none.to_host_ns(5).has_value());
  const TimeConverter time(reinterpret_cast<XrInstance>(static_cast<uintptr_t>(0x1000)), fake_to_xr,
                           fake_to_timespec);
  EXPECT_TRUE(time.available());
  EXPECT_EQ(time.to_xr_time(2'500'000'123), XrTime{3'500'000'123});
  EXPECT_EQ(time.to_host_ns(3'500'000'123), int64_t{2'500'000'123});
  // A negative host time still makes a valid timespec (0 <= tv_nsec < 1e9).
  EXPECT_EQ(time.to_xr_time(-1), XrTime{999'999'999});
}

}  // namespace
}  // namespace cubexr::driver

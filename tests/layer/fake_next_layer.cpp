#include "tests/layer/fake_next_layer.hpp"

#include <cstring>
#include <ctime>

namespace cubexr::driver::test {

using cubexr::test::xr_struct;

Fake g_fake;

namespace {

XrResult XRAPI_CALL fake_create_session(XrInstance, const XrSessionCreateInfo*, XrSession* s) {
  *s = g_fake.make<XrSession>();
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_destroy(XrSession) {
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_destroy_space(XrSpace) {
  ++g_fake.destroy_space_calls;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_destroy_set(XrActionSet) {
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_destroy_action(XrAction) {
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_destroy_instance(XrInstance) {
  ++g_fake.destroy_instance_calls;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_create_reference_space(XrSession, const XrReferenceSpaceCreateInfo* info,
                                                XrSpace* space) {
  g_fake.last_reference_space = info->referenceSpaceType;
  *space = g_fake.make<XrSpace>();
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_create_action_space(XrSession, const XrActionSpaceCreateInfo*,
                                             XrSpace* space) {
  *space = g_fake.make<XrSpace>();
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_create_action_set(XrInstance, const XrActionSetCreateInfo*,
                                           XrActionSet* set) {
  *set = g_fake.make<XrActionSet>();
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_create_action(XrActionSet, const XrActionCreateInfo*, XrAction* action) {
  *action = g_fake.make<XrAction>();
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_suggest(XrInstance, const XrInteractionProfileSuggestedBinding*) {
  ++g_fake.suggest_calls;
  return g_fake.suggest_result;
}
XrResult XRAPI_CALL fake_attach(XrSession, const XrSessionActionSetsAttachInfo*) {
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_sync(XrSession, const XrActionsSyncInfo*) {
  ++g_fake.sync_calls;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_pose_state(XrSession, const XrActionStateGetInfo*,
                                    XrActionStatePose* state) {
  state->isActive = XR_FALSE;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_locate(XrSpace, XrSpace, XrTime, XrSpaceLocation* location) {
  location->locationFlags = g_fake.located_flags;
  location->pose = g_fake.located_pose;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_poll(XrInstance, XrEventDataBuffer*) {
  return XR_EVENT_UNAVAILABLE;
}
XrResult XRAPI_CALL fake_path_to_string(XrInstance, XrPath path, uint32_t capacity, uint32_t* count,
                                        char* buffer) {
  const auto it = g_fake.paths.find(path);
  if (it == g_fake.paths.end()) return XR_ERROR_PATH_INVALID;
  *count = static_cast<uint32_t>(it->second.size() + 1);
  if (capacity == 0) return XR_SUCCESS;
  if (capacity < *count) return XR_ERROR_SIZE_INSUFFICIENT;
  std::memcpy(buffer, it->second.c_str(), *count);
  return XR_SUCCESS;
}

XrResult XRAPI_CALL fake_string_to_path(XrInstance, const char* text, XrPath* path) {
  for (const auto& [p, s] : g_fake.paths) {
    if (s == text) {
      *path = p;
      return XR_SUCCESS;
    }
  }
  *path = ++g_fake.next_path;
  g_fake.paths[*path] = text;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_bool_state(XrSession, const XrActionStateGetInfo*,
                                    XrActionStateBoolean* state) {
  state->isActive = g_fake.runtime_active;
  state->currentState = g_fake.runtime_active && g_fake.runtime_value > 0.5f;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_float_state(XrSession, const XrActionStateGetInfo*,
                                     XrActionStateFloat* state) {
  state->isActive = g_fake.runtime_active;
  state->currentState = g_fake.runtime_active ? g_fake.runtime_value : 0.0f;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_current_profile(XrSession, XrPath, XrInteractionProfileState* state) {
  state->interactionProfile = g_fake.runtime_profile;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_to_xr_time(XrInstance, const struct timespec* t, XrTime* time) {
  *time = static_cast<XrTime>(t->tv_sec) * 1000000000 + t->tv_nsec;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_to_timespec(XrInstance, XrTime time, struct timespec* t) {
  t->tv_sec = time / 1000000000;
  t->tv_nsec = time % 1000000000;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL fake_bound_sources(XrSession, const XrBoundSourcesForActionEnumerateInfo*,
                                       uint32_t, uint32_t* count, XrPath*) {
  *count = 0;  // the runtime binds nothing the tests ask about
  return XR_SUCCESS;
}
XrResult XRAPI_CALL fake_localized_name(XrSession, const XrInputSourceLocalizedNameGetInfo*,
                                        uint32_t capacity, uint32_t* count, char* buffer) {
  *count = 8;
  if (capacity >= 8) std::memcpy(buffer, "runtime", 8);
  return XR_SUCCESS;
}

}  // namespace

DispatchTable fake_table() {
  DispatchTable t;
  t.xrDestroyInstance = fake_destroy_instance;
  t.xrCreateSession = fake_create_session;
  t.xrDestroySession = fake_destroy;
  t.xrCreateReferenceSpace = fake_create_reference_space;
  t.xrCreateActionSpace = fake_create_action_space;
  t.xrDestroySpace = fake_destroy_space;
  t.xrCreateActionSet = fake_create_action_set;
  t.xrDestroyActionSet = fake_destroy_set;
  t.xrCreateAction = fake_create_action;
  t.xrDestroyAction = fake_destroy_action;
  t.xrSuggestInteractionProfileBindings = fake_suggest;
  t.xrAttachSessionActionSets = fake_attach;
  t.xrSyncActions = fake_sync;
  t.xrGetActionStatePose = fake_pose_state;
  t.xrLocateSpace = fake_locate;
  t.xrPollEvent = fake_poll;
  t.xrPathToString = fake_path_to_string;
  t.xrStringToPath = fake_string_to_path;
  t.xrEnumerateBoundSourcesForAction = fake_bound_sources;
  t.xrGetInputSourceLocalizedName = fake_localized_name;
  t.xrGetActionStateBoolean = fake_bool_state;
  t.xrGetActionStateFloat = fake_float_state;
  t.xrGetCurrentInteractionProfile = fake_current_profile;
  t.xrConvertTimespecTimeToTimeKHR = fake_to_xr_time;
  t.xrConvertTimeToTimespecTimeKHR = fake_to_timespec;
  return t;
}

void LayerFixture::make(std::unique_ptr<LayerHooks> hooks) {
  g_fake = Fake{};
  g_fake.paths = {{kSimple, "/interaction_profiles/khr/simple_controller"},
                  {kCube, "/interaction_profiles/cubexr/instrumented_cube"},
                  {kGripRight, "/user/hand/right/input/grip/pose"},
                  {kSelectRight, "/user/hand/right/input/select/click"}};
  instance_ =
      reinterpret_cast<XrInstance>(static_cast<uintptr_t>(0x5a5a0000ULL + counter_++ * 64));
  auto record = std::make_unique<InstanceRecord>();
  record->instance = instance_;
  record->next = fake_table();
  InstanceRecord& raw = *record;
  record->layer = std::make_unique<CubeLayer>(raw, Registry::get(), std::move(hooks));
  record_ = Registry::get().add_instance(std::move(record));
}

void LayerFixture::TearDown() {
  if (record_ != nullptr) Registry::get().remove_instance(instance_);
}

XrSession LayerFixture::create_session() {
  XrSessionCreateInfo info{XR_TYPE_SESSION_CREATE_INFO, nullptr, 0, 7};
  XrSession session = XR_NULL_HANDLE;
  EXPECT_EQ(layer().create_session(&info, &session), XR_SUCCESS);
  return session;
}

XrActionSet LayerFixture::create_set() {
  XrActionSetCreateInfo info{XR_TYPE_ACTION_SET_CREATE_INFO, nullptr, "gameplay", "Gameplay", 3};
  XrActionSet set = XR_NULL_HANDLE;
  EXPECT_EQ(layer().create_action_set(&info, &set), XR_SUCCESS);
  return set;
}

XrAction LayerFixture::create_action(XrActionSet set, const char* name, XrActionType type,
                                     std::vector<XrPath> subaction_paths) {
  auto info = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
  std::strcpy(info.actionName, name);
  std::strcpy(info.localizedActionName, name);
  info.actionType = type;
  info.countSubactionPaths = static_cast<uint32_t>(subaction_paths.size());
  info.subactionPaths = subaction_paths.data();
  XrAction action = XR_NULL_HANDLE;
  EXPECT_EQ(layer().create_action(set, &info, &action), XR_SUCCESS);
  return action;
}

XrResult LayerFixture::suggest(XrPath profile, std::vector<XrActionSuggestedBinding> bindings) {
  auto s = xr_struct<XrInteractionProfileSuggestedBinding>(
      XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
  s.interactionProfile = profile;
  s.countSuggestedBindings = static_cast<uint32_t>(bindings.size());
  s.suggestedBindings = bindings.data();
  return layer().suggest_interaction_profile_bindings(&s);
}

XrPath LayerFixture::path(const std::string& text) {
  XrPath p = XR_NULL_PATH;
  layer().next().xrStringToPath(instance_, text.c_str(), &p);
  return p;
}

}  // namespace cubexr::driver::test

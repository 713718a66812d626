// The headless test runtime, driven through the real Khronos loader (XR_RUNTIME_JSON pointing at
// the generated manifest) and, for negotiation and handle checks the loader would hide, directly
// through its exported negotiation function. One test also runs the probe-like scenario under
// Debian's XR_APILAYER_LUNARG_core_validation and requires a clean validation log.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "driver/loader_interfaces.hpp"
#include "tests/support/loader_info.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/time_scale.hpp"
#include "tests/support/xr_struct.hpp"

// Debian's loader 1.0.20 leaks a few objects per xrCreateInstance (seen under the asan preset,
// every stack inside libopenxr_loader.so); LeakSanitizer reads this hook, other builds ignore it.
extern "C" __attribute__((used)) const char* __lsan_default_suppressions() {
  return "leak:libopenxr_loader.so\n";
}

namespace {

constexpr const char* kControlVariables[] = {
    "CUBEXR_TEST_RUNTIME_HEADLESS_ZERO_TIME", "CUBEXR_TEST_RUNTIME_FRAME_PERIOD_NS",
    "CUBEXR_TEST_RUNTIME_TIME_OFFSET_NS", "CUBEXR_TEST_RUNTIME_SELECT_TOGGLE_MS",
    "CUBEXR_TEST_RUNTIME_RIGHT_GRIP_POSE"};

// Points the loader at the test runtime and keeps every installed API layer (explicit or implicit,
// system or user) out of the way. Must run before the first loader call of a test.
void use_test_runtime() {
  ::setenv("XR_RUNTIME_JSON", CUBEXR_TEST_RUNTIME_MANIFEST, 1);
  ::unsetenv("XR_ENABLE_API_LAYERS");
  ::setenv("XR_API_LAYER_PATH", CUBEXR_TEST_RUNTIME_EMPTY_DIR, 1);
  // Implicit layers are searched in the XDG folders (and /etc); point those at an empty folder.
  for (const char* v : {"XDG_DATA_HOME", "XDG_DATA_DIRS", "XDG_CONFIG_HOME", "XDG_CONFIG_DIRS"}) {
    ::setenv(v, CUBEXR_TEST_RUNTIME_EMPTY_DIR, 1);
  }
  for (const char* v : kControlVariables) ::unsetenv(v);
}

using cubexr::test::xr_struct;

XrPath path(XrInstance instance, const char* text) {
  XrPath p = XR_NULL_PATH;
  EXPECT_EQ(XR_SUCCESS, xrStringToPath(instance, text, &p)) << text;
  return p;
}

std::string path_string(XrInstance instance, XrPath p) {
  uint32_t n = 0;
  if (xrPathToString(instance, p, 0, &n, nullptr) != XR_SUCCESS) return "<invalid>";
  std::string s(n, '\0');
  EXPECT_EQ(XR_SUCCESS, xrPathToString(instance, p, n, &n, s.data()));
  s.resize(n - 1);
  return s;
}

XrInstance create_instance(std::vector<const char*> extensions) {
  XrInstanceCreateInfo info = xr_struct<XrInstanceCreateInfo>(XR_TYPE_INSTANCE_CREATE_INFO);
  std::strcpy(info.applicationInfo.applicationName, "cubexr-runtime-test");
  info.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
  info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  info.enabledExtensionNames = extensions.data();
  XrInstance instance = XR_NULL_HANDLE;
  const XrResult r = xrCreateInstance(&info, &instance);
  EXPECT_EQ(XR_SUCCESS, r);
  return r == XR_SUCCESS ? instance : XR_NULL_HANDLE;
}

// Drains the event queue: the session state changes and the number of profile-changed events.
struct Events {
  std::vector<XrSessionState> states;
  int profile_changes = 0;
};

Events drain(XrInstance instance) {
  Events out;
  for (;;) {
    XrEventDataBuffer e = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
    const XrResult r = xrPollEvent(instance, &e);
    EXPECT_TRUE(r == XR_SUCCESS || r == XR_EVENT_UNAVAILABLE) << r;
    if (r != XR_SUCCESS) break;
    if (e.type == XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED) {
      out.states.push_back(reinterpret_cast<XrEventDataSessionStateChanged&>(e).state);
    } else if (e.type == XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED) {
      ++out.profile_changes;
    }
  }
  return out;
}

// The application side of a test: an instance with both extensions, the system, a headless
// session, and the actions a probe uses.
class Client {
 public:
  Client() {
    instance = create_instance(
        {XR_MND_HEADLESS_EXTENSION_NAME, XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME});
    if (instance == XR_NULL_HANDLE) return;
    XrSystemGetInfo sys = xr_struct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
    sys.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
    EXPECT_EQ(XR_SUCCESS, xrGetSystem(instance, &sys, &system));
    EXPECT_EQ(XR_SUCCESS,
              xrGetInstanceProcAddr(instance, "xrConvertTimespecTimeToTimeKHR",
                                    reinterpret_cast<PFN_xrVoidFunction*>(&to_xr_time)));
    EXPECT_EQ(XR_SUCCESS,
              xrGetInstanceProcAddr(instance, "xrConvertTimeToTimespecTimeKHR",
                                    reinterpret_cast<PFN_xrVoidFunction*>(&to_timespec)));
  }
  ~Client() {
    if (instance != XR_NULL_HANDLE) {
      EXPECT_EQ(XR_SUCCESS, xrDestroyInstance(instance));
    }
  }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  XrSession create_session() {
    XrSessionCreateInfo info = xr_struct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);
    info.systemId = system;
    XrSession s = XR_NULL_HANDLE;
    EXPECT_EQ(XR_SUCCESS, xrCreateSession(instance, &info, &s));
    return s;
  }

  // Creates the session and runs it to FOCUSED.
  void start_session() {
    session = create_session();
    const Events created = drain(instance);
    EXPECT_EQ((std::vector<XrSessionState>{XR_SESSION_STATE_IDLE, XR_SESSION_STATE_READY}),
              created.states);
    XrSessionBeginInfo begin = xr_struct<XrSessionBeginInfo>(XR_TYPE_SESSION_BEGIN_INFO);
    begin.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
    EXPECT_EQ(XR_SUCCESS, xrBeginSession(session, &begin));
    const Events begun = drain(instance);
    EXPECT_EQ((std::vector<XrSessionState>{XR_SESSION_STATE_SYNCHRONIZED, XR_SESSION_STATE_VISIBLE,
                                           XR_SESSION_STATE_FOCUSED}),
              begun.states);
  }

  XrAction make_action(XrActionType type, const char* name, const char* localized) {
    XrActionCreateInfo info = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
    std::strcpy(info.actionName, name);
    std::strcpy(info.localizedActionName, localized);
    info.actionType = type;
    const XrPath hands[] = {path(instance, "/user/hand/left"), path(instance, "/user/hand/right")};
    info.countSubactionPaths = 2;
    info.subactionPaths = hands;
    XrAction a = XR_NULL_HANDLE;
    EXPECT_EQ(XR_SUCCESS, xrCreateAction(action_set, &info, &a)) << name;
    return a;
  }

  // The probe's action set: grip and aim pose, squeeze value/force/click, select.
  void make_actions() {
    XrActionSetCreateInfo info = xr_struct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
    std::strcpy(info.actionSetName, "probe");
    std::strcpy(info.localizedActionSetName, "Probe");
    ASSERT_EQ(XR_SUCCESS, xrCreateActionSet(instance, &info, &action_set));
    grip = make_action(XR_ACTION_TYPE_POSE_INPUT, "grip_pose", "Grip pose");
    aim = make_action(XR_ACTION_TYPE_POSE_INPUT, "aim_pose", "Aim pose");
    squeeze_value = make_action(XR_ACTION_TYPE_FLOAT_INPUT, "squeeze_value", "Squeeze value");
    squeeze_force = make_action(XR_ACTION_TYPE_FLOAT_INPUT, "squeeze_force", "Squeeze force");
    squeeze_click = make_action(XR_ACTION_TYPE_BOOLEAN_INPUT, "squeeze_click", "Squeeze click");
    select = make_action(XR_ACTION_TYPE_BOOLEAN_INPUT, "select", "Select");
  }

  XrResult suggest(const char* profile,
                   const std::vector<std::pair<XrAction, const char*>>& bindings) {
    std::vector<XrActionSuggestedBinding> b;
    for (const auto& [action, binding] : bindings) b.push_back({action, path(instance, binding)});
    XrInteractionProfileSuggestedBinding s = xr_struct<XrInteractionProfileSuggestedBinding>(
        XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
    s.interactionProfile = path(instance, profile);
    s.countSuggestedBindings = static_cast<uint32_t>(b.size());
    s.suggestedBindings = b.data();
    return xrSuggestInteractionProfileBindings(instance, &s);
  }

  XrResult suggest_simple_controller() {
    return suggest(
        "/interaction_profiles/khr/simple_controller",
        {{grip, "/user/hand/right/input/grip/pose"},
         {aim, "/user/hand/right/input/aim/pose"},
         {squeeze_value, "/user/hand/right/input/select/click"},
         {squeeze_click, "/user/hand/right/input/select/click"},
         {select, "/user/hand/right/input/select"},  // identifier only: the runtime picks click
         {grip, "/user/hand/left/input/grip/pose"}});
  }

  XrResult attach() {
    XrSessionActionSetsAttachInfo info =
        xr_struct<XrSessionActionSetsAttachInfo>(XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
    info.countActionSets = 1;
    info.actionSets = &action_set;
    return xrAttachSessionActionSets(session, &info);
  }

  XrResult sync() {
    XrActiveActionSet active{action_set, XR_NULL_PATH};
    XrActionsSyncInfo info = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
    info.countActiveActionSets = 1;
    info.activeActionSets = &active;
    return xrSyncActions(session, &info);
  }

  XrSpace reference_space(XrReferenceSpaceType type) {
    XrReferenceSpaceCreateInfo info =
        xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
    info.referenceSpaceType = type;
    info.poseInReferenceSpace.orientation.w = 1.0f;
    XrSpace s = XR_NULL_HANDLE;
    EXPECT_EQ(XR_SUCCESS, xrCreateReferenceSpace(session, &info, &s));
    return s;
  }

  XrSpace action_space(XrAction action, const char* subaction) {
    XrActionSpaceCreateInfo info =
        xr_struct<XrActionSpaceCreateInfo>(XR_TYPE_ACTION_SPACE_CREATE_INFO);
    info.action = action;
    info.subactionPath = subaction == nullptr ? XR_NULL_PATH : path(instance, subaction);
    info.poseInActionSpace.orientation.w = 1.0f;
    XrSpace s = XR_NULL_HANDLE;
    EXPECT_EQ(XR_SUCCESS, xrCreateActionSpace(session, &info, &s));
    return s;
  }

  XrTime now() const {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    XrTime t = 0;
    EXPECT_EQ(XR_SUCCESS, to_xr_time(instance, &ts, &t));
    return t;
  }

  XrInstance instance = XR_NULL_HANDLE;
  XrSystemId system = XR_NULL_SYSTEM_ID;
  XrSession session = XR_NULL_HANDLE;
  XrActionSet action_set = XR_NULL_HANDLE;
  XrAction grip = XR_NULL_HANDLE, aim = XR_NULL_HANDLE, squeeze_value = XR_NULL_HANDLE,
           squeeze_force = XR_NULL_HANDLE, squeeze_click = XR_NULL_HANDLE, select = XR_NULL_HANDLE;
  PFN_xrConvertTimespecTimeToTimeKHR to_xr_time = nullptr;
  PFN_xrConvertTimeToTimespecTimeKHR to_timespec = nullptr;
};

class RuntimeThroughLoader : public ::testing::Test {
 protected:
  void SetUp() override { use_test_runtime(); }
};

// ---- negotiation and the exported surface, without the loader -------------------------------

class DirectRuntime {
 public:
  DirectRuntime() {
    library_ = ::dlopen(CUBEXR_TEST_RUNTIME_LIBRARY, RTLD_NOW | RTLD_LOCAL);
    if (library_ != nullptr) {
      negotiate = reinterpret_cast<PFN_xrNegotiateLoaderRuntimeInterface>(
          ::dlsym(library_, "xrNegotiateLoaderRuntimeInterface"));
    }
  }
  ~DirectRuntime() {
    if (library_ != nullptr) ::dlclose(library_);
  }
  DirectRuntime(const DirectRuntime&) = delete;
  DirectRuntime& operator=(const DirectRuntime&) = delete;

  static XrNegotiateLoaderInfo loader_info() { return cubexr::test::loader_info(XR_CURRENT_LOADER_RUNTIME_VERSION); }
  static XrNegotiateRuntimeRequest request() {
    XrNegotiateRuntimeRequest r{};
    r.structType = XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST;
    r.structVersion = XR_RUNTIME_INFO_STRUCT_VERSION;
    r.structSize = sizeof(XrNegotiateRuntimeRequest);
    return r;
  }

  void* library() const { return library_; }
  PFN_xrNegotiateLoaderRuntimeInterface negotiate = nullptr;

  template <typename F>
  F get(XrInstance instance, const char* name) {
    PFN_xrVoidFunction f = nullptr;
    gipa(instance, name, &f);
    return reinterpret_cast<F>(f);
  }
  PFN_xrGetInstanceProcAddr gipa = nullptr;

 private:
  void* library_ = nullptr;
};

TEST(RuntimeNegotiation, ChecksTheLoaderStructuresAndExportsOnlyNegotiation) {
  DirectRuntime rt;
  ASSERT_NE(nullptr, rt.library()) << ::dlerror();
  ASSERT_NE(nullptr, rt.negotiate);
  // Everything else is reached through xrGetInstanceProcAddr.
  EXPECT_EQ(nullptr, ::dlsym(rt.library(), "xrCreateInstance"));
  EXPECT_EQ(nullptr, ::dlsym(rt.library(), "xrGetInstanceProcAddr"));

  XrNegotiateLoaderInfo info = DirectRuntime::loader_info();
  XrNegotiateRuntimeRequest req = DirectRuntime::request();
  info.structSize = sizeof(info) - 1;
  EXPECT_EQ(XR_ERROR_INITIALIZATION_FAILED, rt.negotiate(&info, &req));
  info = DirectRuntime::loader_info();
  req.structType = XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST;
  EXPECT_EQ(XR_ERROR_INITIALIZATION_FAILED, rt.negotiate(&info, &req));
  req = DirectRuntime::request();
  info.minInterfaceVersion = info.maxInterfaceVersion =
      2;  // an interface the runtime does not speak
  EXPECT_EQ(XR_ERROR_INITIALIZATION_FAILED, rt.negotiate(&info, &req));
  info = DirectRuntime::loader_info();
  info.minApiVersion = info.maxApiVersion = XR_MAKE_VERSION(2, 0, 0);
  EXPECT_EQ(XR_ERROR_INITIALIZATION_FAILED, rt.negotiate(&info, &req));
  EXPECT_EQ(XR_ERROR_INITIALIZATION_FAILED, rt.negotiate(nullptr, &req));

  info = DirectRuntime::loader_info();
  ASSERT_EQ(XR_SUCCESS, rt.negotiate(&info, &req));
  EXPECT_EQ(1u, req.runtimeInterfaceVersion);
  EXPECT_EQ(1, XR_VERSION_MAJOR(req.runtimeApiVersion));
  EXPECT_EQ(0, XR_VERSION_MINOR(req.runtimeApiVersion));
  EXPECT_NE(nullptr, req.getInstanceProcAddr);
}

TEST(RuntimeNegotiation, GetInstanceProcAddrAndHandleValidationWithoutTheLoader) {
  use_test_runtime();
  DirectRuntime rt;
  ASSERT_NE(nullptr, rt.negotiate);
  XrNegotiateLoaderInfo info = DirectRuntime::loader_info();
  XrNegotiateRuntimeRequest req = DirectRuntime::request();
  ASSERT_EQ(XR_SUCCESS, rt.negotiate(&info, &req));
  rt.gipa = req.getInstanceProcAddr;

  PFN_xrVoidFunction f = nullptr;
  EXPECT_EQ(XR_SUCCESS, rt.gipa(XR_NULL_HANDLE, "xrCreateInstance", &f));
  EXPECT_NE(nullptr, f);
  EXPECT_EQ(XR_SUCCESS, rt.gipa(XR_NULL_HANDLE, "xrEnumerateInstanceExtensionProperties", &f));
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, rt.gipa(XR_NULL_HANDLE, "xrDestroyInstance", &f));
  EXPECT_EQ(nullptr, f);
  EXPECT_EQ(XR_ERROR_FUNCTION_UNSUPPORTED,
            rt.gipa(XR_NULL_HANDLE, "xrEnumerateApiLayerProperties", &f));

  auto create = rt.get<PFN_xrCreateInstance>(XR_NULL_HANDLE, "xrCreateInstance");
  ASSERT_NE(nullptr, create);
  XrInstanceCreateInfo ci = xr_struct<XrInstanceCreateInfo>(XR_TYPE_INSTANCE_CREATE_INFO);
  std::strcpy(ci.applicationInfo.applicationName, "direct");
  ci.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
  XrInstance instance = XR_NULL_HANDLE;
  const char* unknown_ext = "XR_KHR_opengl_enable";
  ci.enabledExtensionCount = 1;
  ci.enabledExtensionNames = &unknown_ext;
  EXPECT_EQ(XR_ERROR_EXTENSION_NOT_PRESENT, create(&ci, &instance));
  ci.enabledExtensionCount = 0;
  ci.type = XR_TYPE_SYSTEM_GET_INFO;
  EXPECT_EQ(XR_ERROR_VALIDATION_FAILURE, create(&ci, &instance));
  ci.type = XR_TYPE_INSTANCE_CREATE_INFO;
  ci.applicationInfo.apiVersion = XR_MAKE_VERSION(2, 0, 0);
  EXPECT_EQ(XR_ERROR_API_VERSION_UNSUPPORTED, create(&ci, &instance));
  ci.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
  ASSERT_EQ(XR_SUCCESS, create(&ci, &instance));  // neither extension enabled

  EXPECT_EQ(XR_ERROR_FUNCTION_UNSUPPORTED, rt.gipa(instance, "xrConvertTimespecTimeToTimeKHR", &f));
  EXPECT_EQ(XR_ERROR_FUNCTION_UNSUPPORTED, rt.gipa(instance, "xrCreateHandTrackerEXT", &f));
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID,
            rt.gipa(reinterpret_cast<XrInstance>(uintptr_t{0xdead}), "xrPollEvent", &f));

  // Without XR_MND_headless and without a graphics binding there is no session.
  auto get_system = rt.get<PFN_xrGetSystem>(instance, "xrGetSystem");
  auto create_session = rt.get<PFN_xrCreateSession>(instance, "xrCreateSession");
  XrSystemGetInfo sys = xr_struct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
  sys.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
  XrSystemId system = 0;
  ASSERT_EQ(XR_SUCCESS, get_system(instance, &sys, &system));
  XrSessionCreateInfo si = xr_struct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);
  si.systemId = system;
  XrSession session = XR_NULL_HANDLE;
  EXPECT_EQ(XR_ERROR_GRAPHICS_DEVICE_INVALID, create_session(instance, &si, &session));

  // Garbage, destroyed and wrong-type handles are all rejected.
  auto destroy_session = rt.get<PFN_xrDestroySession>(instance, "xrDestroySession");
  auto destroy_space = rt.get<PFN_xrDestroySpace>(instance, "xrDestroySpace");
  auto destroy_instance = rt.get<PFN_xrDestroyInstance>(instance, "xrDestroyInstance");
  auto poll = rt.get<PFN_xrPollEvent>(instance, "xrPollEvent");
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID,
            destroy_session(reinterpret_cast<XrSession>(uintptr_t{0x12345678})));
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID,
            destroy_space(reinterpret_cast<XrSpace>(instance)));  // an instance is no space
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, destroy_session(XR_NULL_HANDLE));
  ASSERT_EQ(XR_SUCCESS, destroy_instance(instance));
  XrEventDataBuffer e = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, poll(instance, &e));
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, destroy_instance(instance));
}

// ---- through the loader ----------------------------------------------------------------------

TEST_F(RuntimeThroughLoader, OffersHeadlessAndTimespecExtensions) {
  uint32_t n = 0;
  ASSERT_EQ(XR_SUCCESS, xrEnumerateInstanceExtensionProperties(nullptr, 0, &n, nullptr));
  std::vector<XrExtensionProperties> props(
      n, xr_struct<XrExtensionProperties>(XR_TYPE_EXTENSION_PROPERTIES));
  ASSERT_EQ(XR_SUCCESS, xrEnumerateInstanceExtensionProperties(nullptr, n, &n, props.data()));
  bool headless = false, timespec = false;
  for (const auto& p : props) {
    headless = headless || std::strcmp(p.extensionName, XR_MND_HEADLESS_EXTENSION_NAME) == 0;
    timespec =
        timespec || std::strcmp(p.extensionName, XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME) == 0;
  }
  EXPECT_TRUE(headless);
  EXPECT_TRUE(timespec);

  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  XrInstanceProperties ip = xr_struct<XrInstanceProperties>(XR_TYPE_INSTANCE_PROPERTIES);
  ASSERT_EQ(XR_SUCCESS, xrGetInstanceProperties(c.instance, &ip));
  EXPECT_STREQ("cubexr headless test runtime", ip.runtimeName);
  XrSystemProperties sp = xr_struct<XrSystemProperties>(XR_TYPE_SYSTEM_PROPERTIES);
  ASSERT_EQ(XR_SUCCESS, xrGetSystemProperties(c.instance, c.system, &sp));
  EXPECT_TRUE(sp.trackingProperties.positionTracking);
  char text[XR_MAX_RESULT_STRING_SIZE];
  ASSERT_EQ(XR_SUCCESS, xrResultToString(c.instance, XR_ERROR_PATH_UNSUPPORTED, text));
  EXPECT_STREQ("XR_ERROR_PATH_UNSUPPORTED", text);
  PFN_xrVoidFunction f = nullptr;
  EXPECT_EQ(XR_ERROR_FUNCTION_UNSUPPORTED,
            xrGetInstanceProcAddr(c.instance, "xrNoSuchFunctionCUBEXR", &f));
}

TEST_F(RuntimeThroughLoader, SessionStatesFollowTheLifecycle) {
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  XrSession s = c.create_session();
  EXPECT_EQ((std::vector<XrSessionState>{XR_SESSION_STATE_IDLE, XR_SESSION_STATE_READY}),
            drain(c.instance).states);
  XrFrameState fs = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
  EXPECT_EQ(XR_ERROR_SESSION_NOT_RUNNING, xrWaitFrame(s, nullptr, &fs));
  EXPECT_EQ(XR_ERROR_SESSION_NOT_RUNNING, xrRequestExitSession(s));
  EXPECT_EQ(XR_ERROR_SESSION_NOT_RUNNING, xrEndSession(s));
  XrSessionBeginInfo begin = xr_struct<XrSessionBeginInfo>(XR_TYPE_SESSION_BEGIN_INFO);
  begin.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
  ASSERT_EQ(XR_SUCCESS, xrBeginSession(s, &begin));
  EXPECT_EQ((std::vector<XrSessionState>{XR_SESSION_STATE_SYNCHRONIZED, XR_SESSION_STATE_VISIBLE,
                                         XR_SESSION_STATE_FOCUSED}),
            drain(c.instance).states);
  EXPECT_EQ(XR_ERROR_SESSION_RUNNING, xrBeginSession(s, &begin));
  EXPECT_EQ(XR_ERROR_SESSION_NOT_STOPPING, xrEndSession(s));
  ASSERT_EQ(XR_SUCCESS, xrRequestExitSession(s));
  EXPECT_EQ((std::vector<XrSessionState>{XR_SESSION_STATE_VISIBLE, XR_SESSION_STATE_SYNCHRONIZED,
                                         XR_SESSION_STATE_STOPPING}),
            drain(c.instance).states);
  ASSERT_EQ(XR_SUCCESS, xrEndSession(s));
  EXPECT_EQ((std::vector<XrSessionState>{XR_SESSION_STATE_IDLE, XR_SESSION_STATE_EXITING}),
            drain(c.instance).states);
  EXPECT_EQ(XR_SUCCESS, xrDestroySession(s));
}

TEST_F(RuntimeThroughLoader, FrameLoopKeepsCallOrderAndHostClockTime) {
  ::setenv("CUBEXR_TEST_RUNTIME_FRAME_PERIOD_NS", "5000000", 1);  // 200 Hz keeps the test short
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.start_session();
  EXPECT_EQ(XR_ERROR_CALL_ORDER_INVALID, xrBeginFrame(c.session, nullptr));
  XrFrameEndInfo end = xr_struct<XrFrameEndInfo>(XR_TYPE_FRAME_END_INFO);
  end.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
  end.displayTime = c.now();
  EXPECT_EQ(XR_ERROR_CALL_ORDER_INVALID, xrEndFrame(c.session, &end));

  XrTime previous = 0;
  const auto start = std::chrono::steady_clock::now();
  constexpr int kFrames = 20;
  // The call's own time on a loaded machine, scaled.
  const auto call_margin_ns = static_cast<XrTime>(cubexr::test::scaled(20'000'000.0));
  for (int i = 0; i < kFrames; ++i) {
    XrFrameState fs = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
    const XrTime before = c.now();
    ASSERT_EQ(XR_SUCCESS, xrWaitFrame(c.session, nullptr, &fs));
    const XrTime after = c.now();
    EXPECT_EQ(5'000'000, fs.predictedDisplayPeriod);
    EXPECT_FALSE(fs.shouldRender);  // headless: nothing to render into
    // Predicted from the host clock: in the future, by at most two periods from when the runtime
    // read the clock (a margin for the call's own time, scaled); xrWaitFrame returns at the
    // frame's start, one period before its display, never early.
    EXPECT_GT(fs.predictedDisplayTime, before);
    EXPECT_LT(fs.predictedDisplayTime, before + 2 * fs.predictedDisplayPeriod + call_margin_ns);
    EXPECT_GE(after, fs.predictedDisplayTime - fs.predictedDisplayPeriod);
    EXPECT_GT(fs.predictedDisplayTime, previous);
    previous = fs.predictedDisplayTime;
    ASSERT_EQ(XR_SUCCESS, xrBeginFrame(c.session, nullptr));
    end.displayTime = fs.predictedDisplayTime;
    ASSERT_EQ(XR_SUCCESS, xrEndFrame(c.session, &end));
  }
  // Paced: 20 frames at 200 Hz take about 100 ms.
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GT(elapsed_s, 0.08);
  XrFrameState fs = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
  ASSERT_EQ(XR_SUCCESS, xrWaitFrame(c.session, nullptr, &fs));
  ASSERT_EQ(XR_SUCCESS, xrBeginFrame(c.session, nullptr));
  ASSERT_EQ(XR_SUCCESS, xrWaitFrame(c.session, nullptr, &fs));
  EXPECT_EQ(XR_FRAME_DISCARDED,
            xrBeginFrame(c.session, nullptr));  // the first frame was never ended
  // No swapchain can exist in a headless session, so no layer can be submitted.
  XrCompositionLayerQuad quad = xr_struct<XrCompositionLayerQuad>(XR_TYPE_COMPOSITION_LAYER_QUAD);
  const XrCompositionLayerBaseHeader* layers[] = {
      reinterpret_cast<const XrCompositionLayerBaseHeader*>(&quad)};
  end.layerCount = 1;
  end.layers = layers;
  EXPECT_EQ(XR_ERROR_LAYER_INVALID, xrEndFrame(c.session, &end));
}

TEST_F(RuntimeThroughLoader, ZeroTimeModeReportsNoDisplayTimeAndRefusesBeginFrame) {
  ::setenv("CUBEXR_TEST_RUNTIME_HEADLESS_ZERO_TIME", "1", 1);
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.start_session();
  for (int i = 0; i < 3; ++i) {  // waiting again without beginning must not block forever
    XrFrameState fs = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
    ASSERT_EQ(XR_SUCCESS, xrWaitFrame(c.session, nullptr, &fs));
    EXPECT_EQ(0, fs.predictedDisplayTime);
    EXPECT_GT(fs.predictedDisplayPeriod, 0);
    EXPECT_TRUE(XR_FAILED(xrBeginFrame(c.session, nullptr)));
  }
  EXPECT_GT(c.now(), 0);  // the time still comes from XR_KHR_convert_timespec_time
}

TEST_F(RuntimeThroughLoader, TimespecConversionFollowsTheHostClock) {
  ::setenv("CUBEXR_TEST_RUNTIME_TIME_OFFSET_NS", "1000000000000", 1);
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  XrTime t = 0;
  ASSERT_EQ(XR_SUCCESS, c.to_xr_time(c.instance, &ts, &t));
  EXPECT_EQ(int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec + 1'000'000'000'000, t);
  timespec back{};
  ASSERT_EQ(XR_SUCCESS, c.to_timespec(c.instance, t, &back));
  EXPECT_EQ(ts.tv_sec, back.tv_sec);
  EXPECT_EQ(ts.tv_nsec, back.tv_nsec);
  EXPECT_EQ(XR_ERROR_TIME_INVALID, c.to_timespec(c.instance, 0, &back));

  // xrWaitFrame's prediction is on the same clock.
  c.start_session();
  XrFrameState fs = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
  const XrTime before = c.now();
  ASSERT_EQ(XR_SUCCESS, xrWaitFrame(c.session, nullptr, &fs));
  EXPECT_GT(fs.predictedDisplayTime, before);
  // Two periods at most from the runtime's own clock reading; the margin is scaled.
  EXPECT_LT(fs.predictedDisplayTime,
            before + 2 * fs.predictedDisplayPeriod +
                static_cast<XrTime>(cubexr::test::scaled(80'000'000.0)));
}

TEST_F(RuntimeThroughLoader, PathsAreValidatedAndRoundTrip) {
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  XrPath p = XR_NULL_PATH;
  for (const char* bad : {"", "/", "user/hand/left", "/user//hand", "/user/hand/", "/User/hand",
                          "/user/ha nd", "/user/..", "/user/hand/left/"}) {
    EXPECT_EQ(XR_ERROR_PATH_FORMAT_INVALID, xrStringToPath(c.instance, bad, &p))
        << '"' << bad << '"';
  }
  const std::string long_path = "/" + std::string(XR_MAX_PATH_LENGTH, 'a');
  EXPECT_EQ(XR_ERROR_PATH_FORMAT_INVALID, xrStringToPath(c.instance, long_path.c_str(), &p));
  const XrPath a = path(c.instance, "/user/hand/right/input/aim.pose-x_1");
  EXPECT_EQ(a, path(c.instance, "/user/hand/right/input/aim.pose-x_1"));  // the same atom twice
  EXPECT_EQ("/user/hand/right/input/aim.pose-x_1", path_string(c.instance, a));
  uint32_t n = 0;
  char small[4];
  EXPECT_EQ(XR_ERROR_SIZE_INSUFFICIENT, xrPathToString(c.instance, a, sizeof(small), &n, small));
  EXPECT_EQ(std::strlen("/user/hand/right/input/aim.pose-x_1") + 1, n);
  EXPECT_EQ(XR_ERROR_PATH_INVALID, xrPathToString(c.instance, XR_NULL_PATH, 0, &n, nullptr));
  EXPECT_EQ(XR_ERROR_PATH_INVALID, xrPathToString(c.instance, a + 1000, 0, &n, nullptr));
}

TEST_F(RuntimeThroughLoader, SuggestedBindingsAreCheckedAgainstKnownProfiles) {
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.make_actions();
  EXPECT_EQ(XR_SUCCESS, c.suggest_simple_controller());
  // A profile the runtime does not know (the cube's own): rejected.
  EXPECT_EQ(XR_ERROR_PATH_UNSUPPORTED, c.suggest("/interaction_profiles/cubexr/instrumented_cube",
                                                 {{c.grip, "/user/hand/right/input/grip/pose"}}));
  // A known profile, a path it does not have.
  EXPECT_EQ(XR_ERROR_PATH_UNSUPPORTED,
            c.suggest("/interaction_profiles/khr/simple_controller",
                      {{c.squeeze_value, "/user/hand/right/input/squeeze/value"}}));
  EXPECT_EQ(XR_ERROR_PATH_UNSUPPORTED, c.suggest("/interaction_profiles/khr/simple_controller",
                                                 {{c.grip, "/user/head/input/grip/pose"}}));
  // Other known profiles are accepted (and kept), though the device is a simple controller.
  EXPECT_EQ(XR_SUCCESS, c.suggest("/interaction_profiles/valve/index_controller",
                                  {{c.squeeze_value, "/user/hand/right/input/squeeze/value"},
                                   {c.squeeze_force, "/user/hand/right/input/squeeze/force"},
                                   {c.squeeze_click, "/user/hand/right/input/squeeze"}}));
  EXPECT_EQ(XR_SUCCESS, c.suggest("/interaction_profiles/oculus/touch_controller",
                                  {{c.squeeze_value, "/user/hand/left/input/squeeze/value"}}));
  EXPECT_EQ(XR_ERROR_PATH_UNSUPPORTED,
            c.suggest("/interaction_profiles/oculus/touch_controller",
                      {{c.select, "/user/hand/left/input/a/click"}}));  // a/b are right-only

  XrInteractionProfileSuggestedBinding s = xr_struct<XrInteractionProfileSuggestedBinding>(
      XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
  s.interactionProfile = path(c.instance, "/interaction_profiles/khr/simple_controller");
  XrActionSuggestedBinding b{c.grip, 0};
  s.countSuggestedBindings = 1;
  s.suggestedBindings = &b;
  EXPECT_EQ(XR_ERROR_PATH_INVALID, xrSuggestInteractionProfileBindings(c.instance, &s));
  s.type = XR_TYPE_ACTIONS_SYNC_INFO;
  b.binding = path(c.instance, "/user/hand/right/input/grip/pose");
  EXPECT_EQ(XR_ERROR_VALIDATION_FAILURE, xrSuggestInteractionProfileBindings(c.instance, &s));
}

TEST_F(RuntimeThroughLoader, ActionCallsOutOfOrderAreRejected) {
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.make_actions();
  ASSERT_EQ(XR_SUCCESS, c.suggest_simple_controller());
  c.start_session();
  XrActionStateGetInfo get = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
  get.action = c.select;
  XrActionStateBoolean bs = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
  EXPECT_EQ(XR_ERROR_ACTIONSET_NOT_ATTACHED, xrGetActionStateBoolean(c.session, &get, &bs));
  EXPECT_EQ(XR_ERROR_ACTIONSET_NOT_ATTACHED, c.sync());
  XrInteractionProfileState ips =
      xr_struct<XrInteractionProfileState>(XR_TYPE_INTERACTION_PROFILE_STATE);
  EXPECT_EQ(XR_ERROR_ACTIONSET_NOT_ATTACHED,
            xrGetCurrentInteractionProfile(c.session, path(c.instance, "/user/hand/right"), &ips));

  ASSERT_EQ(XR_SUCCESS, c.attach());
  EXPECT_EQ(XR_ERROR_ACTIONSETS_ALREADY_ATTACHED, c.attach());
  EXPECT_EQ(XR_ERROR_ACTIONSETS_ALREADY_ATTACHED, c.suggest_simple_controller());
  XrActionCreateInfo late = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
  std::strcpy(late.actionName, "late");
  std::strcpy(late.localizedActionName, "Late");
  late.actionType = XR_ACTION_TYPE_BOOLEAN_INPUT;
  XrAction a = XR_NULL_HANDLE;
  EXPECT_EQ(XR_ERROR_ACTIONSETS_ALREADY_ATTACHED, xrCreateAction(c.action_set, &late, &a));

  XrActionStateFloat fs = xr_struct<XrActionStateFloat>(XR_TYPE_ACTION_STATE_FLOAT);
  EXPECT_EQ(XR_ERROR_ACTION_TYPE_MISMATCH, xrGetActionStateFloat(c.session, &get, &fs));
  get.subactionPath = path(c.instance, "/user/head");  // not one of the action's subaction paths
  EXPECT_EQ(XR_ERROR_PATH_UNSUPPORTED, xrGetActionStateBoolean(c.session, &get, &bs));
  get.subactionPath = XR_NULL_PATH;
  bs.type = XR_TYPE_ACTION_STATE_FLOAT;
  EXPECT_EQ(XR_ERROR_VALIDATION_FAILURE, xrGetActionStateBoolean(c.session, &get, &bs));

  // A set that was never attached to this session.
  XrActionSetCreateInfo other = xr_struct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
  std::strcpy(other.actionSetName, "other");
  std::strcpy(other.localizedActionSetName, "Other");
  XrActionSet other_set = XR_NULL_HANDLE;
  ASSERT_EQ(XR_SUCCESS, xrCreateActionSet(c.instance, &other, &other_set));
  XrActiveActionSet active{other_set, XR_NULL_PATH};
  XrActionsSyncInfo sync = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
  sync.countActiveActionSets = 1;
  sync.activeActionSets = &active;
  EXPECT_EQ(XR_ERROR_ACTIONSET_NOT_ATTACHED, xrSyncActions(c.session, &sync));
  EXPECT_EQ(XR_ERROR_NAME_DUPLICATED, xrCreateActionSet(c.instance, &other, &other_set));
}

// What a probe does, start to finish; also the scenario the core validation layer watches.
void run_probe_scenario(Client& c) {
  c.make_actions();
  ASSERT_EQ(XR_SUCCESS, c.suggest_simple_controller());
  ASSERT_EQ(XR_ERROR_PATH_UNSUPPORTED, c.suggest("/interaction_profiles/cubexr/instrumented_cube",
                                                 {{c.grip, "/user/hand/right/input/grip/pose"}}));
  c.start_session();
  const XrSpace grip_space = c.action_space(c.grip, "/user/hand/right");
  const XrSpace aim_space = c.action_space(c.aim, nullptr);
  const XrSpace left_space = c.action_space(c.grip, "/user/hand/left");
  const XrSpace stage = c.reference_space(XR_REFERENCE_SPACE_TYPE_STAGE);
  const XrSpace local = c.reference_space(XR_REFERENCE_SPACE_TYPE_LOCAL);
  ASSERT_EQ(XR_SUCCESS, c.attach());

  const XrPath right = path(c.instance, "/user/hand/right");
  XrInteractionProfileState ips =
      xr_struct<XrInteractionProfileState>(XR_TYPE_INTERACTION_PROFILE_STATE);
  ASSERT_EQ(XR_SUCCESS, xrGetCurrentInteractionProfile(c.session, right, &ips));
  EXPECT_EQ(XR_NULL_PATH, ips.interactionProfile);  // not before the first sync

  XrFrameState fs = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
  for (int frame = 0; frame < 3; ++frame) {
    ASSERT_EQ(XR_SUCCESS, xrWaitFrame(c.session, nullptr, &fs));
    ASSERT_EQ(XR_SUCCESS, xrBeginFrame(c.session, nullptr));
    ASSERT_EQ(XR_SUCCESS, c.sync());
    XrFrameEndInfo end = xr_struct<XrFrameEndInfo>(XR_TYPE_FRAME_END_INFO);
    end.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
    end.displayTime = fs.predictedDisplayTime;
    ASSERT_EQ(XR_SUCCESS, xrEndFrame(c.session, &end));
  }
  EXPECT_EQ(1, drain(c.instance).profile_changes);  // once, at the first sync
  ASSERT_EQ(XR_SUCCESS, xrGetCurrentInteractionProfile(c.session, right, &ips));
  EXPECT_EQ("/interaction_profiles/khr/simple_controller",
            path_string(c.instance, ips.interactionProfile));
  ASSERT_EQ(XR_SUCCESS,
            xrGetCurrentInteractionProfile(c.session, path(c.instance, "/user/hand/left"), &ips));
  EXPECT_EQ(XR_NULL_PATH, ips.interactionProfile);  // no left controller

  XrActionStateGetInfo get = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
  get.action = c.grip;
  XrActionStatePose pose = xr_struct<XrActionStatePose>(XR_TYPE_ACTION_STATE_POSE);
  ASSERT_EQ(XR_SUCCESS, xrGetActionStatePose(c.session, &get, &pose));
  EXPECT_TRUE(pose.isActive);
  get.subactionPath = path(c.instance, "/user/hand/left");
  ASSERT_EQ(XR_SUCCESS, xrGetActionStatePose(c.session, &get, &pose));
  EXPECT_FALSE(pose.isActive);
  get.subactionPath = XR_NULL_PATH;
  get.action = c.select;
  XrActionStateBoolean click = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
  ASSERT_EQ(XR_SUCCESS, xrGetActionStateBoolean(c.session, &get, &click));
  EXPECT_TRUE(click.isActive);
  EXPECT_FALSE(click.currentState);
  EXPECT_FALSE(click.changedSinceLastSync);
  EXPECT_GT(click.lastChangeTime, 0);
  get.action = c.squeeze_value;
  XrActionStateFloat value = xr_struct<XrActionStateFloat>(XR_TYPE_ACTION_STATE_FLOAT);
  ASSERT_EQ(XR_SUCCESS, xrGetActionStateFloat(c.session, &get, &value));
  EXPECT_TRUE(value.isActive);
  EXPECT_EQ(0.0f, value.currentState);
  get.action = c.squeeze_force;  // never bound for the simple controller
  ASSERT_EQ(XR_SUCCESS, xrGetActionStateFloat(c.session, &get, &value));
  EXPECT_FALSE(value.isActive);

  // The grip pose in STAGE: 0.2 m right, 1.2 m up, 0.3 m forward, upright; still.
  XrSpaceVelocity velocity = xr_struct<XrSpaceVelocity>(XR_TYPE_SPACE_VELOCITY);
  XrSpaceLocation loc = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  loc.next = &velocity;
  ASSERT_EQ(XR_SUCCESS, xrLocateSpace(grip_space, stage, fs.predictedDisplayTime, &loc));
  constexpr XrSpaceLocationFlags kAll =
      XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_POSITION_VALID_BIT |
      XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT | XR_SPACE_LOCATION_POSITION_TRACKED_BIT;
  EXPECT_EQ(kAll, loc.locationFlags);
  EXPECT_NEAR(0.2, loc.pose.position.x, 1e-6);
  EXPECT_NEAR(1.2, loc.pose.position.y, 1e-6);
  EXPECT_NEAR(-0.3, loc.pose.position.z, 1e-6);
  EXPECT_NEAR(1.0, loc.pose.orientation.w, 1e-6);
  EXPECT_EQ(XR_SPACE_VELOCITY_LINEAR_VALID_BIT | XR_SPACE_VELOCITY_ANGULAR_VALID_BIT,
            velocity.velocityFlags);
  EXPECT_EQ(0.0f, velocity.linearVelocity.x);
  // The same in LOCAL (1.6 m above STAGE), the aim pose 5 cm ahead of the grip.
  ASSERT_EQ(XR_SUCCESS, xrLocateSpace(grip_space, local, fs.predictedDisplayTime, &loc));
  EXPECT_NEAR(-0.4, loc.pose.position.y, 1e-6);
  ASSERT_EQ(XR_SUCCESS, xrLocateSpace(aim_space, grip_space, fs.predictedDisplayTime, &loc));
  EXPECT_NEAR(-0.05, loc.pose.position.z, 1e-6);
  loc.next = nullptr;
  ASSERT_EQ(XR_SUCCESS, xrLocateSpace(left_space, stage, fs.predictedDisplayTime, &loc));
  EXPECT_EQ(0u, loc.locationFlags);  // no left controller
  EXPECT_EQ(XR_ERROR_TIME_INVALID, xrLocateSpace(grip_space, stage, 0, &loc));

  XrBoundSourcesForActionEnumerateInfo bound = xr_struct<XrBoundSourcesForActionEnumerateInfo>(
      XR_TYPE_BOUND_SOURCES_FOR_ACTION_ENUMERATE_INFO);
  bound.action = c.grip;
  uint32_t n = 0;
  ASSERT_EQ(XR_SUCCESS, xrEnumerateBoundSourcesForAction(c.session, &bound, 0, &n, nullptr));
  ASSERT_EQ(1u, n);
  XrPath source = XR_NULL_PATH;
  ASSERT_EQ(XR_SUCCESS, xrEnumerateBoundSourcesForAction(c.session, &bound, 1, &n, &source));
  EXPECT_EQ("/user/hand/right/input/grip/pose", path_string(c.instance, source));
  XrInputSourceLocalizedNameGetInfo name_info =
      xr_struct<XrInputSourceLocalizedNameGetInfo>(XR_TYPE_INPUT_SOURCE_LOCALIZED_NAME_GET_INFO);
  name_info.sourcePath = source;
  name_info.whichComponents =
      XR_INPUT_SOURCE_LOCALIZED_NAME_USER_PATH_BIT | XR_INPUT_SOURCE_LOCALIZED_NAME_COMPONENT_BIT;
  ASSERT_EQ(XR_SUCCESS, xrGetInputSourceLocalizedName(c.session, &name_info, 0, &n, nullptr));
  std::string name(n, '\0');
  ASSERT_EQ(XR_SUCCESS, xrGetInputSourceLocalizedName(c.session, &name_info, n, &n, name.data()));
  EXPECT_STREQ("Right Hand Grip Pose", name.c_str());

  ASSERT_EQ(XR_SUCCESS, xrRequestExitSession(c.session));
  ASSERT_EQ(XR_SUCCESS, xrEndSession(c.session));
  drain(c.instance);
  EXPECT_EQ(XR_SUCCESS, xrDestroySpace(grip_space));
  EXPECT_EQ(XR_SUCCESS, xrDestroyActionSet(c.action_set));
  EXPECT_EQ(XR_SUCCESS, xrDestroySession(c.session));
}

TEST_F(RuntimeThroughLoader, ProbeScenarioSeesTheSimpleControllerPose) {
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  run_probe_scenario(c);
}

TEST_F(RuntimeThroughLoader, GripPoseCanBeOverridden) {
  ::setenv("CUBEXR_TEST_RUNTIME_RIGHT_GRIP_POSE", "0.1 1.0 -0.5 0 0 1 0",
           1);  // turned 180 degrees about +y
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.make_actions();
  ASSERT_EQ(XR_SUCCESS, c.suggest_simple_controller());
  c.start_session();
  ASSERT_EQ(XR_SUCCESS, c.attach());
  ASSERT_EQ(XR_SUCCESS, c.sync());
  const XrSpace aim_space = c.action_space(c.aim, "/user/hand/right");
  const XrSpace stage = c.reference_space(XR_REFERENCE_SPACE_TYPE_STAGE);
  XrSpaceLocation loc = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  ASSERT_EQ(XR_SUCCESS, xrLocateSpace(aim_space, stage, c.now(), &loc));
  EXPECT_NEAR(0.1, loc.pose.position.x, 1e-6);
  EXPECT_NEAR(1.0, loc.pose.position.y, 1e-6);
  EXPECT_NEAR(-0.45, loc.pose.position.z,
              1e-6);  // 5 cm along the grip's -z, which now points to +z
  EXPECT_NEAR(1.0, std::abs(loc.pose.orientation.y), 1e-6);
}

TEST_F(RuntimeThroughLoader, ToggledSelectReportsChangesSinceLastSync) {
  ::setenv("CUBEXR_TEST_RUNTIME_SELECT_TOGGLE_MS", "20", 1);
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.make_actions();
  ASSERT_EQ(XR_SUCCESS, c.suggest_simple_controller());
  c.start_session();
  ASSERT_EQ(XR_SUCCESS, c.attach());
  XrActionStateGetInfo get = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
  get.action = c.select;
  int changes = 0, pressed = 0;
  XrTime last_change = 0;
  for (int i = 0; i < 40; ++i) {  // 200 ms: about ten edges
    ASSERT_EQ(XR_SUCCESS, c.sync());
    XrActionStateBoolean s = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
    ASSERT_EQ(XR_SUCCESS, xrGetActionStateBoolean(c.session, &get, &s));
    ASSERT_TRUE(s.isActive);
    if (s.changedSinceLastSync) {
      ++changes;
      EXPECT_GT(s.lastChangeTime, last_change);
      EXPECT_LE(s.lastChangeTime, c.now());
    }
    last_change = s.lastChangeTime;
    pressed += s.currentState ? 1 : 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GE(changes, 5);
  EXPECT_GT(pressed, 5);
  EXPECT_LT(pressed, 35);
}

TEST_F(RuntimeThroughLoader, InvalidHandlesAndStructureTypesAreRejected) {
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.start_session();
  const XrSpace stage = c.reference_space(XR_REFERENCE_SPACE_TYPE_STAGE);
  XrSpaceLocation loc = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  ASSERT_EQ(XR_SUCCESS, xrLocateSpace(stage, stage, c.now(), &loc));
  loc.type = XR_TYPE_SPACE_VELOCITY;
  EXPECT_EQ(XR_ERROR_VALIDATION_FAILURE, xrLocateSpace(stage, stage, c.now(), &loc));
  XrEventDataBuffer e = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED);
  EXPECT_EQ(XR_ERROR_VALIDATION_FAILURE, xrPollEvent(c.instance, &e));
  XrSystemGetInfo sys = xr_struct<XrSystemGetInfo>(XR_TYPE_SESSION_BEGIN_INFO);
  XrSystemId id = 0;
  EXPECT_EQ(XR_ERROR_VALIDATION_FAILURE, xrGetSystem(c.instance, &sys, &id));
  XrReferenceSpaceCreateInfo rs =
      xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
  rs.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_STAGE;  // zero quaternion: not a pose
  XrSpace space = XR_NULL_HANDLE;
  EXPECT_EQ(XR_ERROR_POSE_INVALID, xrCreateReferenceSpace(c.session, &rs, &space));
  rs.poseInReferenceSpace.orientation.w = 1.0f;
  rs.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_UNBOUNDED_MSFT;
  EXPECT_EQ(XR_ERROR_REFERENCE_SPACE_UNSUPPORTED, xrCreateReferenceSpace(c.session, &rs, &space));

  // A destroyed space stays invalid.
  ASSERT_EQ(XR_SUCCESS, xrDestroySpace(stage));
  loc.type = XR_TYPE_SPACE_LOCATION;
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, xrLocateSpace(stage, stage, c.now(), &loc));
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, xrDestroySpace(stage));
  // Destroying the session destroys its spaces.
  const XrSpace view = c.reference_space(XR_REFERENCE_SPACE_TYPE_VIEW);
  ASSERT_EQ(XR_SUCCESS, xrDestroySession(c.session));
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, xrDestroySpace(view));
  EXPECT_EQ(XR_ERROR_HANDLE_INVALID, xrBeginFrame(c.session, nullptr));
}

TEST_F(RuntimeThroughLoader, ConcurrentFrameLoopAndInputCallsAreSafe) {
  ::setenv("CUBEXR_TEST_RUNTIME_FRAME_PERIOD_NS", "2000000", 1);
  Client c;
  ASSERT_NE(XR_NULL_HANDLE, c.instance);
  c.make_actions();
  ASSERT_EQ(XR_SUCCESS, c.suggest_simple_controller());
  c.start_session();
  ASSERT_EQ(XR_SUCCESS, c.attach());
  const XrSpace grip_space = c.action_space(c.grip, "/user/hand/right");
  const XrSpace stage = c.reference_space(XR_REFERENCE_SPACE_TYPE_STAGE);
  std::atomic<bool> stop{false};
  std::atomic<int> failures{0};
  // The frame loop on one thread (it sleeps in xrWaitFrame without holding up the others) ...
  std::thread frames([&] {
    while (!stop) {
      XrFrameState fs = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
      if (xrWaitFrame(c.session, nullptr, &fs) != XR_SUCCESS) ++failures;
      if (xrBeginFrame(c.session, nullptr) != XR_SUCCESS) ++failures;
      XrFrameEndInfo end = xr_struct<XrFrameEndInfo>(XR_TYPE_FRAME_END_INFO);
      end.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
      end.displayTime = fs.predictedDisplayTime;
      if (xrEndFrame(c.session, &end) != XR_SUCCESS) ++failures;
    }
  });
  // ... input on two others.
  const auto input = [&] {
    int located = 0;
    while (!stop) {
      if (c.sync() != XR_SUCCESS) ++failures;
      XrSpaceLocation loc = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
      if (xrLocateSpace(grip_space, stage, c.now(), &loc) != XR_SUCCESS) ++failures;
      located += (loc.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT) != 0 ? 1 : 0;
      XrEventDataBuffer e = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
      xrPollEvent(c.instance, &e);
    }
    EXPECT_GT(located, 0);
  };
  std::thread input_a(input), input_b(input);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  stop = true;
  frames.join();
  input_a.join();
  input_b.join();
  EXPECT_EQ(0, failures.load());
}

// ---- under the core validation layer ----------------------------------------------------------

std::string read_file(const std::string& name) {
  std::ifstream in(name);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST_F(RuntimeThroughLoader, CoreValidationLayerReportsNoErrors) {
  cubexr::testing::TempDir dir("cubexr_runtime_validation");
  const std::string log = dir.file("core_validation.txt");
  ::setenv("XR_API_LAYER_PATH", CUBEXR_CORE_VALIDATION_LAYER_DIR, 1);
  ::setenv("XR_ENABLE_API_LAYERS", "XR_APILAYER_LUNARG_core_validation", 1);
  ::setenv("XR_CORE_VALIDATION_EXPORT_TYPE", "text", 1);
  ::setenv("XR_CORE_VALIDATION_FILE_NAME", log.c_str(), 1);

  uint32_t n = 0;
  ASSERT_EQ(XR_SUCCESS, xrEnumerateApiLayerProperties(0, &n, nullptr));
  std::vector<XrApiLayerProperties> layers(
      n, xr_struct<XrApiLayerProperties>(XR_TYPE_API_LAYER_PROPERTIES));
  ASSERT_EQ(XR_SUCCESS, xrEnumerateApiLayerProperties(n, &n, layers.data()));
  bool found = false;
  for (const auto& l : layers)
    found = found || std::strcmp(l.layerName, "XR_APILAYER_LUNARG_core_validation") == 0;
  ASSERT_TRUE(found) << "install openxr-layer-corevalidation";

  {
    Client c;
    ASSERT_NE(XR_NULL_HANDLE, c.instance);
    run_probe_scenario(c);
    const std::string clean = read_file(log);
    EXPECT_EQ(std::string::npos, clean.find("VALID_ERROR")) << clean;
    EXPECT_EQ(std::string::npos, clean.find("VALID_WARNING")) << clean;

    // The layer is really there: a deliberate misuse shows up in the same log.
    XrSystemGetInfo bad = xr_struct<XrSystemGetInfo>(XR_TYPE_SESSION_BEGIN_INFO);
    XrSystemId id = 0;
    EXPECT_EQ(XR_ERROR_VALIDATION_FAILURE, xrGetSystem(c.instance, &bad, &id));
    EXPECT_NE(std::string::npos, read_file(log).find("VALID_ERROR"));
  }
  ::unsetenv("XR_CORE_VALIDATION_EXPORT_TYPE");
  ::unsetenv("XR_CORE_VALIDATION_FILE_NAME");
}

}  // namespace

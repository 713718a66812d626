// The layer through the real Khronos loader (Debian's libopenxr_loader 1.0.20) over the headless
// test runtime (tests/runtime): discovery as an explicit layer (XR_API_LAYER_PATH +
// XR_ENABLE_API_LAYERS) and as an implicit one (XDG_DATA_HOME + CUBEXR_LAYER_ENABLE), the
// disable variable, XR_KHR_convert_timespec_time enabled below the application (seen by a spy
// layer under the cubexr layer), and a whole application run - instance, session, actions,
// bindings, sync, spaces, events, teardown - whose every answer is the same with and without
// the layer.
//
// Each test sets the loader's environment itself (and restores it): the loader reads it at every
// xrEnumerateApiLayerProperties and xrCreateInstance.
#include <dlfcn.h>
#include <gtest/gtest.h>
// struct timespec before openxr_platform.h (XR_USE_TIMESPEC comes from CMake).
// clang-format off
#include <time.h>
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
// clang-format on

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/scoped_env.hpp"
#include "tests/support/xr_struct.hpp"

// LeakSanitizer (asan builds): Debian's loader 1.0.20 leaks a few of its own objects on every
// xrCreateInstance; that is not the layer's doing and not this test's subject. (A hook the
// sanitizer runtime looks up; unused in other builds.)
extern "C" __attribute__((visibility("default"), used)) const char* __lsan_default_suppressions() {
  return "leak:libopenxr_loader.so\n";
}

namespace {

constexpr const char* kCubeLayer = "XR_APILAYER_CUBEXR_instrumented_cube";
constexpr const char* kSpyLayer = "XR_APILAYER_CUBEXR_test_spy";
constexpr const char* kTimeExtension = "XR_KHR_convert_timespec_time";
constexpr const char* kCoreValidation = "XR_APILAYER_LUNARG_core_validation";

using cubexr::test::xr_struct;
using cubexr::test::ScopedEnv;

// How the cubexr layer (and the spy) reach the loader.
enum class Layer { kNone, kExplicit, kImplicit };

struct LoaderSetup {
  LoaderSetup(Layer how = Layer::kNone) : layer(how) {}  // NOLINT: {Layer::kX} reads best
  Layer layer;
  bool spy = false;               // the spy layer, below the cubexr layer
  bool enable_variable = true;    // CUBEXR_LAYER_ENABLE=1 (implicit layer)
  bool disable_variable = false;  // CUBEXR_LAYER_DISABLE=1
  // Debian's XR_APILAYER_LUNARG_core_validation below the cubexr layer, writing its report to
  // this file.
  std::string core_validation_report;
};

void apply(ScopedEnv& env, const LoaderSetup& setup) {
  const std::string empty = CUBEXR_LAYER_TEST_EMPTY_DIR;
  env.set("XR_RUNTIME_JSON", std::string(CUBEXR_TEST_RUNTIME_MANIFEST));
  // Nothing from the machine or the user's home: only what the test puts in.
  env.set("XDG_DATA_DIRS", empty);
  env.set("XDG_CONFIG_DIRS", empty);
  env.set("XDG_CONFIG_HOME", empty);  // and so no cubexr configuration: pass-through
  env.set("CUBEXR_CONFIG", std::nullopt);
  env.set("XDG_DATA_HOME",
          setup.layer == Layer::kImplicit ? std::string(CUBEXR_LAYER_IMPLICIT_DATA_DIR) : empty);
  env.set("CUBEXR_LAYER_ENABLE",
          setup.enable_variable ? std::optional<std::string>("1") : std::nullopt);
  env.set("CUBEXR_LAYER_DISABLE",
          setup.disable_variable ? std::optional<std::string>("1") : std::nullopt);
  std::string path = empty;
  std::string enable;
  if (setup.layer == Layer::kExplicit) {
    path = CUBEXR_LAYER_EXPLICIT_DIR;
    enable = kCubeLayer;
  }
  if (setup.spy) {
    path += std::string(":") + CUBEXR_SPY_LAYER_DIR;
    enable += enable.empty() ? kSpyLayer : std::string(":") + kSpyLayer;
  }
  if (!setup.core_validation_report.empty()) {
    path += std::string(":") + CUBEXR_CORE_VALIDATION_LAYER_DIR;
    enable += enable.empty() ? kCoreValidation : std::string(":") + kCoreValidation;
    env.set("XR_CORE_VALIDATION_EXPORT_TYPE", std::string("text"));
    env.set("XR_CORE_VALIDATION_FILE_NAME", setup.core_validation_report);
  }
  env.set("XR_API_LAYER_PATH", path);
  env.set("XR_ENABLE_API_LAYERS",
          enable.empty() ? std::nullopt : std::optional<std::string>(enable));
}

std::vector<std::string> listed_layers() {
  uint32_t count = 0;
  EXPECT_EQ(xrEnumerateApiLayerProperties(0, &count, nullptr), XR_SUCCESS);
  std::vector<XrApiLayerProperties> props(
      count, xr_struct<XrApiLayerProperties>(XR_TYPE_API_LAYER_PROPERTIES));
  EXPECT_EQ(xrEnumerateApiLayerProperties(count, &count, props.data()), XR_SUCCESS);
  std::vector<std::string> names;
  for (uint32_t i = 0; i < count; ++i) names.emplace_back(props[i].layerName);
  return names;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

bool library_loaded(const char* path) {
  void* handle = dlopen(path, RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) return false;
  dlclose(handle);
  return true;
}

// What the spy layer saw (it must be loaded: an instance through it is alive).
std::string spy_extensions() {
  void* handle = dlopen(CUBEXR_SPY_LAYER_LIBRARY, RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) return "<spy not loaded>";
  using Fn = const char* (*)();
  auto fn = reinterpret_cast<Fn>(dlsym(handle, "cubexr_spy_enabled_extensions"));
  std::string out = fn ? fn() : "<no symbol>";
  dlclose(handle);
  return out;
}
uint64_t spy_calls(const char* name) {
  void* handle = dlopen(CUBEXR_SPY_LAYER_LIBRARY, RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) return 0;
  using Fn = uint64_t (*)(const char*);
  auto fn = reinterpret_cast<Fn>(dlsym(handle, "cubexr_spy_call_count"));
  const uint64_t out = fn ? fn(name) : 0;
  dlclose(handle);
  return out;
}

// Whether the cubexr layer was in the chain of the live instance: only it adds the time
// extension below an application that did not ask for it (needs the spy, below it).
bool cube_layer_in_chain() {
  return spy_extensions() == std::string("XR_MND_headless,") + kTimeExtension;
}

XrInstance create_instance(const std::vector<const char*>& extensions, XrResult* result = nullptr) {
  auto info = xr_struct<XrInstanceCreateInfo>(XR_TYPE_INSTANCE_CREATE_INFO);
  std::strcpy(info.applicationInfo.applicationName, "cubexr layer test");
  info.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
  info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  info.enabledExtensionNames = extensions.data();
  XrInstance instance = XR_NULL_HANDLE;
  const XrResult r = xrCreateInstance(&info, &instance);
  if (result != nullptr) *result = r;
  return XR_SUCCEEDED(r) ? instance : XR_NULL_HANDLE;
}

// A headless session on the HMD system and a LOCAL reference space in it.
void create_session_and_local_space(XrInstance instance, XrSession& session, XrSpace& local) {
  auto system_info = xr_struct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
  system_info.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
  XrSystemId system = XR_NULL_SYSTEM_ID;
  ASSERT_EQ(xrGetSystem(instance, &system_info, &system), XR_SUCCESS);
  auto session_info = xr_struct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);
  session_info.systemId = system;
  ASSERT_EQ(xrCreateSession(instance, &session_info, &session), XR_SUCCESS);
  auto info = xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
  info.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_LOCAL;
  info.poseInReferenceSpace = {{0, 0, 0, 1}, {0, 0, 0}};
  ASSERT_EQ(xrCreateReferenceSpace(session, &info, &local), XR_SUCCESS);
}

class LayerLoaderTest : public ::testing::Test {
 protected:
  ScopedEnv env_;
};

// ---- discovery -------------------------------------------------------------------------------

// With `setup`, the cubexr layer is listed, loaded and in the chain of a new instance.
void expect_cube_layer_loaded(ScopedEnv& env, LoaderSetup setup) {
  setup.spy = true;
  apply(env, setup);
  EXPECT_TRUE(contains(listed_layers(), kCubeLayer));
  XrInstance instance = create_instance({"XR_MND_headless"});
  ASSERT_NE(instance, XR_NULL_HANDLE);
  EXPECT_TRUE(library_loaded(CUBEXR_LAYER_LIBRARY));
  EXPECT_TRUE(cube_layer_in_chain());
  EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
}

TEST_F(LayerLoaderTest, ExplicitLayerIsListedAndLoaded) {
  expect_cube_layer_loaded(env_, {Layer::kExplicit});
}

TEST_F(LayerLoaderTest, ImplicitLayerIsListedAndLoadedWithItsEnableVariable) {
  expect_cube_layer_loaded(env_, {Layer::kImplicit});
}

// The loader keeps a layer library mapped once it has loaded it, so "not loaded" is checked on
// the library only when no earlier test of this process loaded it; the spy below tells in any
// case whether the cubexr layer was in the chain.
// With `setup`, the cubexr layer is neither listed nor in the chain of a new instance.
void expect_cube_layer_left_out(ScopedEnv& env, LoaderSetup setup) {
  const bool loaded_before = library_loaded(CUBEXR_LAYER_LIBRARY);
  setup.spy = true;
  apply(env, setup);
  EXPECT_FALSE(contains(listed_layers(), kCubeLayer));
  XrInstance instance = create_instance({"XR_MND_headless"});
  ASSERT_NE(instance, XR_NULL_HANDLE);
  EXPECT_FALSE(cube_layer_in_chain());
  if (!loaded_before) {
    EXPECT_FALSE(library_loaded(CUBEXR_LAYER_LIBRARY));
  }
  EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
}

TEST_F(LayerLoaderTest, ImplicitLayerWithoutItsEnableVariableIsNotLoaded) {
  LoaderSetup setup{Layer::kImplicit};
  setup.enable_variable = false;
  expect_cube_layer_left_out(env_, setup);
}

TEST_F(LayerLoaderTest, DisableVariableWinsOverTheEnableVariable) {
  LoaderSetup setup{Layer::kImplicit};
  setup.disable_variable = true;
  expect_cube_layer_left_out(env_, setup);
}

// disable_environment is an implicit layer's switch: an application (or XR_ENABLE_API_LAYERS)
// that asks for the layer explicitly gets it.
TEST_F(LayerLoaderTest, DisableVariableIsForTheImplicitLayerOnly) {
  LoaderSetup setup{Layer::kExplicit};
  setup.disable_variable = true;
  setup.spy = true;
  apply(env_, setup);
  EXPECT_TRUE(contains(listed_layers(), kCubeLayer));
  XrInstance instance = create_instance({"XR_MND_headless"});
  ASSERT_NE(instance, XR_NULL_HANDLE);
  EXPECT_TRUE(cube_layer_in_chain());
  EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
}

TEST_F(LayerLoaderTest, NotListedWithoutItsManifest) {
  apply(env_, {Layer::kNone});
  EXPECT_FALSE(contains(listed_layers(), kCubeLayer));
}

// ---- the time extension below the application ----------------------------------------------

TEST_F(LayerLoaderTest, TimeExtensionIsEnabledBelowTheAppWithoutItsKnowledge) {
  for (Layer layer : {Layer::kExplicit, Layer::kImplicit}) {
    SCOPED_TRACE(layer == Layer::kExplicit ? "explicit" : "implicit");
    LoaderSetup setup{layer};
    setup.spy = true;
    apply(env_, setup);
    XrInstance instance = create_instance({"XR_MND_headless"});
    ASSERT_NE(instance, XR_NULL_HANDLE);
    // The spy sits below the cubexr layer and sees the instance the runtime gets.
    EXPECT_EQ(spy_extensions(), std::string("XR_MND_headless,") + kTimeExtension);
    // The application did not enable it and cannot reach it, as without the layer.
    PFN_xrVoidFunction f = nullptr;
    EXPECT_EQ(xrGetInstanceProcAddr(instance, "xrConvertTimespecTimeToTimeKHR", &f),
              XR_ERROR_FUNCTION_UNSUPPORTED);
    EXPECT_EQ(f, nullptr);
    EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
  }
}

TEST_F(LayerLoaderTest, WithoutTheLayerTheRuntimeGetsTheAppsExtensionsOnly) {
  LoaderSetup setup{Layer::kNone};
  setup.spy = true;
  apply(env_, setup);
  XrInstance instance = create_instance({"XR_MND_headless"});
  ASSERT_NE(instance, XR_NULL_HANDLE);
  EXPECT_EQ(spy_extensions(), "XR_MND_headless");
  EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
}

TEST_F(LayerLoaderTest, AppThatEnablesTheTimeExtensionGetsItOnce) {
  LoaderSetup setup{Layer::kExplicit};
  setup.spy = true;
  apply(env_, setup);
  XrInstance instance = create_instance({"XR_MND_headless", kTimeExtension});
  ASSERT_NE(instance, XR_NULL_HANDLE);
  EXPECT_EQ(spy_extensions(), std::string("XR_MND_headless,") + kTimeExtension);
  PFN_xrVoidFunction f = nullptr;
  ASSERT_EQ(xrGetInstanceProcAddr(instance, "xrConvertTimespecTimeToTimeKHR", &f), XR_SUCCESS);
  ASSERT_NE(f, nullptr);
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  XrTime time = 0;
  EXPECT_EQ(reinterpret_cast<PFN_xrConvertTimespecTimeToTimeKHR>(f)(instance, &now, &time),
            XR_SUCCESS);
  EXPECT_GT(time, 0);
  EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
}

// ---- a whole application, with and without the layer -----------------------------------------

// Everything the application observes, one line per answer (results as numbers, poses rounded
// to 0.1 mm, times left out: they differ between any two runs).
class Trace {
 public:
  void add(const std::string& what, XrResult result) {
    add(what + " -> " + std::to_string(result));
  }
  void add(const std::string& line) { lines_.push_back(line); }
  const std::vector<std::string>& lines() const { return lines_; }

 private:
  std::vector<std::string> lines_;
};

std::string rounded(float v) {
  std::ostringstream s;
  s << std::lround(static_cast<double>(v) * 1e4);
  return s.str();
}
std::string pose_text(const XrPosef& p) {
  return "p(" + rounded(p.position.x) + "," + rounded(p.position.y) + "," + rounded(p.position.z) +
         ") q(" + rounded(p.orientation.w) + "," + rounded(p.orientation.x) + "," +
         rounded(p.orientation.y) + "," + rounded(p.orientation.z) + ")";
}

XrPath path(XrInstance instance, const char* text) {
  XrPath p = XR_NULL_PATH;
  EXPECT_EQ(xrStringToPath(instance, text, &p), XR_SUCCESS) << text;
  return p;
}
std::string path_text(XrInstance instance, XrPath p) {
  if (p == XR_NULL_PATH) return "<null>";
  char buffer[XR_MAX_PATH_LENGTH] = {};
  uint32_t n = 0;
  if (XR_FAILED(xrPathToString(instance, p, sizeof(buffer), &n, buffer))) return "<invalid>";
  return buffer;
}

// Polls every pending event into the trace; returns the last session state seen.
XrSessionState drain_events(XrInstance instance, Trace& trace, XrSessionState state) {
  for (int i = 0; i < 64; ++i) {
    auto event = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
    const XrResult r = xrPollEvent(instance, &event);
    if (r != XR_SUCCESS) {
      trace.add("xrPollEvent", r);
      break;
    }
    if (event.type == XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED) {
      state = reinterpret_cast<const XrEventDataSessionStateChanged&>(event).state;
      trace.add("event session state " + std::to_string(state));
    } else {
      trace.add("event type " + std::to_string(event.type));
    }
  }
  return state;
}

XrTime frame(XrSession session, Trace& trace) {
  auto wait_info = xr_struct<XrFrameWaitInfo>(XR_TYPE_FRAME_WAIT_INFO);
  auto frame_state = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
  trace.add("xrWaitFrame", xrWaitFrame(session, &wait_info, &frame_state));
  trace.add(std::string("predictedDisplayTime > 0: ") +
            (frame_state.predictedDisplayTime > 0 ? "yes" : "no"));
  auto begin_info = xr_struct<XrFrameBeginInfo>(XR_TYPE_FRAME_BEGIN_INFO);
  trace.add("xrBeginFrame", xrBeginFrame(session, &begin_info));
  auto end_info = xr_struct<XrFrameEndInfo>(XR_TYPE_FRAME_END_INFO);
  end_info.displayTime = frame_state.predictedDisplayTime;
  end_info.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
  trace.add("xrEndFrame", xrEndFrame(session, &end_info));
  return frame_state.predictedDisplayTime;
}

void locate(const char* what, XrSpace space, XrSpace base, XrTime time, Trace& trace) {
  auto velocity = xr_struct<XrSpaceVelocity>(XR_TYPE_SPACE_VELOCITY);
  auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  location.next = &velocity;
  const XrResult r = xrLocateSpace(space, base, time, &location);
  trace.add(std::string("xrLocateSpace ") + what, r);
  if (XR_SUCCEEDED(r)) {
    trace.add(std::string(what) + " flags " + std::to_string(location.locationFlags) + " " +
              pose_text(location.pose) + " velocity flags " +
              std::to_string(velocity.velocityFlags) + " v(" + rounded(velocity.linearVelocity.x) +
              "," + rounded(velocity.linearVelocity.y) + "," + rounded(velocity.linearVelocity.z) +
              ")");
  }
}

// The application: one instance, one headless session, an action set with pose, boolean and
// float actions, bindings for the simple controller (accepted) and for the cube's profile (which
// this runtime does not know), a few frames, then everything torn down in order.
Trace run_application() {
  Trace trace;
  XrResult r = XR_SUCCESS;
  XrInstance instance = create_instance({"XR_MND_headless"}, &r);
  trace.add("xrCreateInstance", r);
  if (instance == XR_NULL_HANDLE) return trace;

  auto props = xr_struct<XrInstanceProperties>(XR_TYPE_INSTANCE_PROPERTIES);
  trace.add("xrGetInstanceProperties", xrGetInstanceProperties(instance, &props));
  trace.add(std::string("runtime ") + props.runtimeName);
  PFN_xrVoidFunction f = nullptr;
  trace.add("gIPA xrConvertTimespecTimeToTimeKHR",
            xrGetInstanceProcAddr(instance, "xrConvertTimespecTimeToTimeKHR", &f));
  trace.add("gIPA xrNotAFunction", xrGetInstanceProcAddr(instance, "xrNotAFunction", &f));

  auto system_info = xr_struct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
  system_info.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
  XrSystemId system = XR_NULL_SYSTEM_ID;
  trace.add("xrGetSystem", xrGetSystem(instance, &system_info, &system));

  const XrPath right = path(instance, "/user/hand/right");
  const XrPath left = path(instance, "/user/hand/left");
  const XrPath simple = path(instance, "/interaction_profiles/khr/simple_controller");
  const XrPath cube = path(instance, "/interaction_profiles/cubexr/instrumented_cube");

  auto set_info = xr_struct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
  std::strcpy(set_info.actionSetName, "gameplay");
  std::strcpy(set_info.localizedActionSetName, "Gameplay");
  XrActionSet set = XR_NULL_HANDLE;
  trace.add("xrCreateActionSet", xrCreateActionSet(instance, &set_info, &set));
  trace.add("xrCreateActionSet duplicate", xrCreateActionSet(instance, &set_info, &set));

  const XrPath hands[2] = {left, right};
  const auto make_action = [&](const char* name, XrActionType type) {
    auto info = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
    std::strcpy(info.actionName, name);
    std::strcpy(info.localizedActionName, name);
    info.actionType = type;
    info.countSubactionPaths = 2;
    info.subactionPaths = hands;
    XrAction action = XR_NULL_HANDLE;
    trace.add(std::string("xrCreateAction ") + name, xrCreateAction(set, &info, &action));
    return action;
  };
  const XrAction grip = make_action("grip", XR_ACTION_TYPE_POSE_INPUT);
  const XrAction select = make_action("select", XR_ACTION_TYPE_BOOLEAN_INPUT);
  const XrAction squeeze = make_action("squeeze", XR_ACTION_TYPE_FLOAT_INPUT);

  const auto suggest = [&](const char* what, XrPath profile,
                           std::vector<std::pair<XrAction, const char*>> bindings) {
    std::vector<XrActionSuggestedBinding> b;
    for (const auto& [action, binding] : bindings) b.push_back({action, path(instance, binding)});
    auto s = xr_struct<XrInteractionProfileSuggestedBinding>(
        XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
    s.interactionProfile = profile;
    s.countSuggestedBindings = static_cast<uint32_t>(b.size());
    s.suggestedBindings = b.data();
    trace.add(std::string("xrSuggestInteractionProfileBindings ") + what,
              xrSuggestInteractionProfileBindings(instance, &s));
  };
  suggest("cube", cube,
          {{grip, "/user/hand/right/input/grip/pose"},
           {squeeze, "/user/hand/right/input/squeeze/value"}});
  suggest("simple bad path", simple, {{grip, "/user/hand/right/input/trackpad/x"}});
  suggest("simple", simple,
          {{grip, "/user/hand/right/input/grip/pose"},
           {grip, "/user/hand/left/input/grip/pose"},
           {select, "/user/hand/right/input/select/click"},
           {squeeze, "/user/hand/right/input/select/click"}});

  auto session_info = xr_struct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);
  session_info.systemId = system;
  XrSession session = XR_NULL_HANDLE;
  trace.add("xrCreateSession", xrCreateSession(instance, &session_info, &session));
  if (session == XR_NULL_HANDLE) {
    xrDestroyInstance(instance);
    return trace;
  }
  XrSessionState state = drain_events(instance, trace, XR_SESSION_STATE_UNKNOWN);

  auto attach = xr_struct<XrSessionActionSetsAttachInfo>(XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
  attach.countActionSets = 1;
  attach.actionSets = &set;
  trace.add("xrAttachSessionActionSets", xrAttachSessionActionSets(session, &attach));
  suggest("simple after attach", simple, {{grip, "/user/hand/right/input/grip/pose"}});

  uint32_t n_spaces = 0;
  trace.add("xrEnumerateReferenceSpaces",
            xrEnumerateReferenceSpaces(session, 0, &n_spaces, nullptr));
  trace.add("reference spaces " + std::to_string(n_spaces));
  const auto make_reference = [&](const char* what, XrReferenceSpaceType type) {
    auto info = xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
    info.referenceSpaceType = type;
    info.poseInReferenceSpace = {{0, 0, 0, 1}, {0, 0, 0}};
    XrSpace space = XR_NULL_HANDLE;
    trace.add(std::string("xrCreateReferenceSpace ") + what,
              xrCreateReferenceSpace(session, &info, &space));
    return space;
  };
  const XrSpace stage = make_reference("stage", XR_REFERENCE_SPACE_TYPE_STAGE);
  const XrSpace local = make_reference("local", XR_REFERENCE_SPACE_TYPE_LOCAL);
  const XrSpace view = make_reference("view", XR_REFERENCE_SPACE_TYPE_VIEW);
  const auto make_action_space = [&](const char* what, XrPath subaction, float dz) {
    auto info = xr_struct<XrActionSpaceCreateInfo>(XR_TYPE_ACTION_SPACE_CREATE_INFO);
    info.action = grip;
    info.subactionPath = subaction;
    info.poseInActionSpace = {{0, 0, 0, 1}, {0, 0, dz}};
    XrSpace space = XR_NULL_HANDLE;
    trace.add(std::string("xrCreateActionSpace ") + what,
              xrCreateActionSpace(session, &info, &space));
    return space;
  };
  const XrSpace grip_right = make_action_space("grip right", right, -0.05f);
  const XrSpace grip_left = make_action_space("grip left", left, 0.0f);

  auto begin = xr_struct<XrSessionBeginInfo>(XR_TYPE_SESSION_BEGIN_INFO);
  begin.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
  trace.add("xrBeginSession", xrBeginSession(session, &begin));
  state = drain_events(instance, trace, state);

  for (int i = 0; i < 3; ++i) {
    const XrTime time = frame(session, trace);
    auto active = XrActiveActionSet{set, XR_NULL_PATH};
    auto sync = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
    sync.countActiveActionSets = 1;
    sync.activeActionSets = &active;
    trace.add("xrSyncActions", xrSyncActions(session, &sync));

    auto get = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
    get.action = select;
    auto b = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
    trace.add("xrGetActionStateBoolean", xrGetActionStateBoolean(session, &get, &b));
    trace.add("select active " + std::to_string(b.isActive) + " state " +
              std::to_string(b.currentState) + " changed " +
              std::to_string(b.changedSinceLastSync));
    get.action = squeeze;
    auto fl = xr_struct<XrActionStateFloat>(XR_TYPE_ACTION_STATE_FLOAT);
    trace.add("xrGetActionStateFloat", xrGetActionStateFloat(session, &get, &fl));
    trace.add("squeeze active " + std::to_string(fl.isActive) + " state " +
              rounded(fl.currentState));
    get.action = grip;
    get.subactionPath = right;
    auto pose = xr_struct<XrActionStatePose>(XR_TYPE_ACTION_STATE_POSE);
    trace.add("xrGetActionStatePose right", xrGetActionStatePose(session, &get, &pose));
    trace.add("grip right active " + std::to_string(pose.isActive));
    get.subactionPath = left;
    trace.add("xrGetActionStatePose left", xrGetActionStatePose(session, &get, &pose));
    trace.add("grip left active " + std::to_string(pose.isActive));
    get.action = select;  // wrong type for the call
    trace.add("xrGetActionStatePose wrong type", xrGetActionStatePose(session, &get, &pose));

    auto sources_info = xr_struct<XrBoundSourcesForActionEnumerateInfo>(
        XR_TYPE_BOUND_SOURCES_FOR_ACTION_ENUMERATE_INFO);
    sources_info.action = grip;
    uint32_t n_sources = 0;
    XrPath sources[8] = {};
    trace.add("xrEnumerateBoundSourcesForAction",
              xrEnumerateBoundSourcesForAction(session, &sources_info, 8, &n_sources, sources));
    for (uint32_t k = 0; k < n_sources && k < 8; ++k) {
      trace.add("bound source " + path_text(instance, sources[k]));
      auto name_info = xr_struct<XrInputSourceLocalizedNameGetInfo>(
          XR_TYPE_INPUT_SOURCE_LOCALIZED_NAME_GET_INFO);
      name_info.sourcePath = sources[k];
      name_info.whichComponents = XR_INPUT_SOURCE_LOCALIZED_NAME_USER_PATH_BIT |
                                  XR_INPUT_SOURCE_LOCALIZED_NAME_COMPONENT_BIT;
      char name[256] = {};
      uint32_t n_name = 0;
      trace.add("xrGetInputSourceLocalizedName",
                xrGetInputSourceLocalizedName(session, &name_info, sizeof(name), &n_name, name));
      trace.add(std::string("localized ") + name);
    }

    locate("grip right in stage", grip_right, stage, time, trace);
    locate("grip left in stage", grip_left, stage, time, trace);
    locate("stage in grip right", stage, grip_right, time, trace);
    locate("local in stage", local, stage, time, trace);
    locate("view in local", view, local, time, trace);
    locate("null space", XR_NULL_HANDLE, stage, time, trace);

    auto profile = xr_struct<XrInteractionProfileState>(XR_TYPE_INTERACTION_PROFILE_STATE);
    trace.add("xrGetCurrentInteractionProfile right",
              xrGetCurrentInteractionProfile(session, right, &profile));
    trace.add("right profile " + path_text(instance, profile.interactionProfile));
    trace.add("xrGetCurrentInteractionProfile left",
              xrGetCurrentInteractionProfile(session, left, &profile));
    trace.add("left profile " + path_text(instance, profile.interactionProfile));
    trace.add("xrGetCurrentInteractionProfile bad path",
              xrGetCurrentInteractionProfile(session, simple, &profile));
    state = drain_events(instance, trace, state);
  }

  trace.add("xrDestroySpace grip left", xrDestroySpace(grip_left));
  trace.add("xrRequestExitSession", xrRequestExitSession(session));
  state = drain_events(instance, trace, state);
  trace.add("xrEndSession", xrEndSession(session));
  state = drain_events(instance, trace, state);
  trace.add("xrDestroySession", xrDestroySession(session));
  trace.add("xrDestroyAction squeeze", xrDestroyAction(squeeze));
  trace.add("xrDestroyActionSet", xrDestroyActionSet(set));
  trace.add("xrDestroyInstance", xrDestroyInstance(instance));
  (void)state;
  return trace;
}

void expect_same(const Trace& without, const Trace& with) {
  ASSERT_GT(without.lines().size(), 50u);
  const size_t n = std::max(without.lines().size(), with.lines().size());
  for (size_t i = 0; i < n; ++i) {
    const std::string a = i < without.lines().size() ? without.lines()[i] : "<missing>";
    const std::string b = i < with.lines().size() ? with.lines()[i] : "<missing>";
    EXPECT_EQ(a, b) << "line " << i;
  }
}

TEST_F(LayerLoaderTest, AnApplicationSeesTheSameWithAndWithoutTheLayer) {
  apply(env_, {Layer::kNone});
  const bool loaded_before = library_loaded(CUBEXR_LAYER_LIBRARY);
  const Trace without = run_application();
  if (std::getenv("CUBEXR_LAYER_TEST_PRINT_TRACE") != nullptr) {  // to read what is compared
    for (const std::string& line : without.lines()) std::printf("%s\n", line.c_str());
  }
  if (!loaded_before) {
    EXPECT_FALSE(library_loaded(CUBEXR_LAYER_LIBRARY));
  }
  // The run is what a conforming runtime answers (spot checks; the comparison does the rest).
  const auto& l = without.lines();
  EXPECT_TRUE(contains(l, "xrCreateSession -> 0"));
  EXPECT_TRUE(contains(l, "xrSuggestInteractionProfileBindings cube -> " +
                              std::to_string(XR_ERROR_PATH_UNSUPPORTED)));
  EXPECT_TRUE(contains(l, "right profile /interaction_profiles/khr/simple_controller"));
  EXPECT_TRUE(contains(l, "grip right active 1"));

  for (Layer layer : {Layer::kExplicit, Layer::kImplicit}) {
    SCOPED_TRACE(layer == Layer::kExplicit ? "explicit" : "implicit");
    apply(env_, {layer});
    const Trace with = run_application();
    expect_same(without, with);
  }
}

TEST_F(LayerLoaderTest, FramePathCallsGoDownThroughTheLayer) {
  LoaderSetup setup{Layer::kExplicit};
  setup.spy = true;
  apply(env_, setup);
  XrInstance instance = create_instance({"XR_MND_headless"});
  ASSERT_NE(instance, XR_NULL_HANDLE);
  XrSession session = XR_NULL_HANDLE;
  XrSpace local = XR_NULL_HANDLE;
  ASSERT_NO_FATAL_FAILURE(create_session_and_local_space(instance, session, local));
  auto sync = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
  for (int i = 0; i < 5; ++i) {
    xrSyncActions(session, &sync);
    auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
    xrLocateSpace(local, local, 1, &location);
  }
  EXPECT_EQ(spy_calls("xrSyncActions"), 5u);
  EXPECT_EQ(spy_calls("xrLocateSpace"), 5u);
  EXPECT_EQ(xrDestroySession(session), XR_SUCCESS);
  EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
}

std::string read_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return {};
  std::string text;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) text.append(buffer, n);
  std::fclose(f);
  return text;
}

// The application's run with Debian's core validation layer below: the same answers, and the
// validation layer reports nothing more with the cubexr layer above it than without it (its
// report names the application's own deliberate mistakes, e.g. the null space handle).
TEST_F(LayerLoaderTest, CoreValidationBelowTheLayerSeesNothingNew) {
  if (!library_loaded("libXrApiLayer_core_validation.so") &&
      read_file(std::string(CUBEXR_CORE_VALIDATION_LAYER_DIR) +
                "/XrApiLayer_core_validation.x86_64-linux-gnu.json")
          .empty()) {
    GTEST_SKIP() << "Debian's openxr-layer-corevalidation is not installed";
  }
  const std::string dir = std::string(CUBEXR_LAYER_TEST_EMPTY_DIR) + "/..";
  const std::string alone_report = dir + "/core_validation_alone.txt";
  const std::string with_report = dir + "/core_validation_with_layer.txt";
  std::remove(alone_report.c_str());
  std::remove(with_report.c_str());
  LoaderSetup alone{Layer::kNone};
  alone.core_validation_report = alone_report;
  apply(env_, alone);
  const Trace without = run_application();
  LoaderSetup with{Layer::kExplicit};
  with.core_validation_report = with_report;
  apply(env_, with);
  Trace with_layer = run_application();
  // One known difference: Debian's validation layer hands out an extension's functions whether
  // the extension is enabled or not; the cubexr layer answers for the extension it enabled on
  // its own as the runtime does (XR_ERROR_FUNCTION_UNSUPPORTED, the specification's answer).
  const std::string validation_says = "gIPA xrConvertTimespecTimeToTimeKHR -> 0";
  const std::string layer_says =
      "gIPA xrConvertTimespecTimeToTimeKHR -> " + std::to_string(XR_ERROR_FUNCTION_UNSUPPORTED);
  ASSERT_TRUE(contains(without.lines(), validation_says));
  Trace adjusted;
  for (const std::string& line : with_layer.lines()) {
    adjusted.add(line == layer_says ? validation_says : line);
  }
  expect_same(without, adjusted);
  const auto report_lines = [](const std::string& text) {
    // Handle values differ between runs: keep each line's text up to the first "0x".
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
      lines.push_back(line.substr(0, line.find("0x")));
    return lines;
  };
  const std::vector<std::string> a = report_lines(read_file(alone_report));
  const std::vector<std::string> b = report_lines(read_file(with_report));
  if (std::getenv("CUBEXR_LAYER_TEST_PRINT_TRACE") != nullptr) {
    for (const std::string& line : b) std::printf("validation: %s\n", line.c_str());
  }
  EXPECT_EQ(a, b);
}

// Instances one after the other (Debian's loader 1.0.20 refuses simultaneous instances; the
// layer's registry holds several, see the unit tests), each with a session; frame-path calls from
// two threads while the main thread creates and destroys spaces and actions.
TEST_F(LayerLoaderTest, InstancesInTurnAndFramePathThreads) {
  apply(env_, {Layer::kExplicit});
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    XrInstance instance = create_instance({"XR_MND_headless"});
    ASSERT_NE(instance, XR_NULL_HANDLE);
    XrSession session = XR_NULL_HANDLE;
    XrSpace local = XR_NULL_HANDLE;
    ASSERT_NO_FATAL_FAILURE(create_session_and_local_space(instance, session, local));

    std::atomic<bool> stop{false};
    std::atomic<int> failures{0};
    std::vector<std::thread> frame_threads;
    for (int t = 0; t < 2; ++t) {
      frame_threads.emplace_back([&] {
        auto sync = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
        while (!stop.load()) {
          // Not running yet: the runtime's answer, whatever it is, must not be a crash.
          (void)xrSyncActions(session, &sync);
          auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
          if (XR_FAILED(xrLocateSpace(local, local, 1, &location))) failures.fetch_add(1);
        }
      });
    }
    for (int i = 0; i < 200; ++i) {
      auto view_info = xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
      view_info.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_VIEW;
      view_info.poseInReferenceSpace = {{0, 0, 0, 1}, {0, 0, 0}};
      XrSpace space = XR_NULL_HANDLE;
      if (XR_FAILED(xrCreateReferenceSpace(session, &view_info, &space))) failures.fetch_add(1);
      auto location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
      if (XR_FAILED(xrLocateSpace(space, local, 1, &location))) failures.fetch_add(1);
      if (XR_FAILED(xrDestroySpace(space))) failures.fetch_add(1);
      auto set_info = xr_struct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
      const std::string name = "set" + std::to_string(i);
      std::strcpy(set_info.actionSetName, name.c_str());
      std::strcpy(set_info.localizedActionSetName, name.c_str());
      XrActionSet set = XR_NULL_HANDLE;
      if (XR_FAILED(xrCreateActionSet(instance, &set_info, &set))) failures.fetch_add(1);
      auto action_info = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
      std::strcpy(action_info.actionName, "select");
      std::strcpy(action_info.localizedActionName, "Select");
      action_info.actionType = XR_ACTION_TYPE_BOOLEAN_INPUT;
      XrAction action = XR_NULL_HANDLE;
      if (XR_FAILED(xrCreateAction(set, &action_info, &action))) failures.fetch_add(1);
      if (XR_FAILED(xrDestroyActionSet(set))) failures.fetch_add(1);
    }
    stop = true;
    for (auto& t : frame_threads) t.join();
    EXPECT_EQ(failures.load(), 0);
    EXPECT_EQ(xrDestroySession(session), XR_SUCCESS);
    EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);
  }
}

}  // namespace

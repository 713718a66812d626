// The OpenXR layer's added cost per frame (issue 6, item 9; target <= 2 µs added per frame).
//
// An application's per-frame input calls, through the real Khronos loader over the headless test
// runtime (tests/runtime), timed in each configuration, in one run:
//   xrSyncActions + xrGetActionStateFloat (squeeze value) + xrGetActionStateBoolean (select)
//   + xrLocateSpace (the grip action space in STAGE, XrSpaceVelocity chained).
// Configurations:
//   runtime alone   CUBEXR_LAYER_DISABLE=1: the loader skips the implicit layer (the baseline)
//   pass-through    the layer loaded without a configuration: PassThroughHooks, the layer's
//                   dispatch cost (handle -> instance lookup, the hook calls)
//   device absent   the layer with a configuration whose cube never answers: CubeHooks with the
//                   cube's own profile answering "inactive" (a cube switched off)
//   active          a present, world-aligned cube (SimRig: the simulated device over UDP and its
//                   rendered MJPEG camera, in this process), measured once the grip is
//                   position-tracked and the cube has left its start hold (moving): slot reads,
//                   the tracker's snapshot, prediction, the pose composition with the runtime's
//                   STAGE (a second runtime xrLocateSpace)
//
// Why a custom main and not Google Benchmark: the loader allows one instance at a time and the
// active configuration needs a freshly started simulated cube that the tracker aligns from rest
// (seconds of set-up), so each configuration is a set-up/measure/tear-down cycle; the rounds
// interleave the configurations (1 2 3 4, 1 2 3 4, ...) so that a change of the machine's load
// hits all of them, which a benchmark library's fixed per-case loop would not do.
//
// Measurement: per round and configuration, a warm-up, then --frames frames timed in batches of
// --batch frames (one steady_clock read per batch, not per call). A round's figure is the median
// of its batches' ns/frame (a preemption spoils a batch, not the median); the reported figure is
// the median over rounds. A second, shorter pass times each call on its own (per-call split,
// the clock read's own cost, measured, subtracted). The active configuration also runs the
// tracker's threads (device link, camera decoding and detection, fusion: what an application
// with the layer carries too) and the simulated cube and its camera renderer (the bench's own
// extra load) in this process, on the same 2 cores: that row is the noisiest.
//
// Usage: bench_layer [--frames N] [--rounds R] [--batch B] [--loader-debug]
//   --frames  timed frames per configuration and round (default 20000)
//   --rounds  rounds (default 6; each active round starts a simulated cube: ~4 s)
//   --batch   frames per timed batch (default 100)
//   --loader-debug  XR_LOADER_DEBUG=all: which manifests the loader finds and loads, on stderr
// Exit status: 0 when every configuration ran (the target is reported, not enforced), 1 when a
// configuration could not be set up (the reason and the layer's log are printed).
#include <dlfcn.h>
#include <json/value.h>
#include <json/writer.h>
#include <netinet/in.h>
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/support/isolated_xr_home.hpp"
#include "tests/support/text_file.hpp"
#include "tools/probe/xr_struct.hpp"
#include "tools/sim_rig/sim_rig.hpp"

#ifndef CUBEXR_BENCH_SOURCE_DIR
#error "CUBEXR_BENCH_SOURCE_DIR: set by bench/CMakeLists.txt"
#endif

namespace {

using namespace cubexr;
using Clock = std::chrono::steady_clock;
using tools::probe::copy_name;
using tools::probe::xr_struct;

constexpr const char* kCubeProfile = "/interaction_profiles/cubexr/instrumented_cube";
constexpr const char* kSimpleProfile = "/interaction_profiles/khr/simple_controller";
constexpr const char* kRightHand = "/user/hand/right";
constexpr double kTargetAddedNs = 2000.0;
constexpr XrPosef kIdentity{{0.0f, 0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}};

// ---- options and small helpers ----

struct Options {
  int frames = 20000;
  int rounds = 6;
  int batch = 100;
  // How long the active configuration waits for the grip's position to be tracked (the tracker
  // aligns its world while the simulated cube lies still, start_hold_s).
  double track_timeout_s = 20.0;
  double start_hold_s = 3.0;
  // Frames run untimed for at least this long before each measurement.
  double warmup_s = 0.3;
  bool loader_debug = false;  // XR_LOADER_DEBUG=all (the loader's search and chain, on stderr)
};

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> int {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      const int v = std::atoi(argv[++i]);
      if (v <= 0) throw std::invalid_argument(arg + ": expected a positive integer");
      return v;
    };
    if (arg == "--frames") {
      o.frames = value();
    } else if (arg == "--rounds") {
      o.rounds = value();
    } else if (arg == "--batch") {
      o.batch = value();
    } else if (arg == "--loader-debug") {
      o.loader_debug = true;
    } else if (arg == "-h" || arg == "--help") {
      std::printf("usage: bench_layer [--frames N] [--rounds R] [--batch B] [--loader-debug]\n");
      std::exit(0);
    } else {
      throw std::invalid_argument("unknown option " + arg);
    }
  }
  o.batch = std::min(o.batch, o.frames);
  return o;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// A UDP port on loopback that this process holds and never answers on: the absent cube's. Held
// (not just probed) so that no simulated cube of a concurrent test can take it meanwhile.
class SilentPort {
 public:
  SilentPort() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    if (fd_ < 0) throw std::runtime_error("socket() failed");
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof(a);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      ::close(fd_);
      throw std::runtime_error("cannot bind a loopback UDP port");
    }
    port_ = ntohs(a.sin_port);
  }
  ~SilentPort() { ::close(fd_); }
  SilentPort(const SilentPort&) = delete;
  SilentPort& operator=(const SilentPort&) = delete;
  uint16_t port() const { return port_; }

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
};

// ---- one OpenXR application: instance, headless session, actions, spaces ----

// What the application saw at the end of a measurement (shown next to the figures, so that a row
// says which path it measured).
struct Observed {
  std::string profile = "(none)";
  bool squeeze_active = false;
  bool select_active = false;
  XrSpaceLocationFlags flags = 0;
  XrSpaceVelocityFlags velocity_flags = 0;
  XrVector3f position{};
};

class XrApp {
 public:
  // Creates the instance (the loader reads the environment now), the session (FOCUSED), the
  // action set with its bindings and the spaces. Throws std::runtime_error naming the call.
  XrApp();
  ~XrApp();
  XrApp(const XrApp&) = delete;
  XrApp& operator=(const XrApp&) = delete;

  // The measured frame: the four calls, nothing else. `ok` is and-ed with their success.
  inline void frame(XrTime t, bool& ok) {
    ok &= xrSyncActions(session_, &sync_info_) == XR_SUCCESS;
    ok &= xrGetActionStateFloat(session_, &squeeze_get_, &squeeze_state_) == XR_SUCCESS;
    ok &= xrGetActionStateBoolean(session_, &select_get_, &select_state_) == XR_SUCCESS;
    ok &= xrLocateSpace(grip_space_, stage_, t, &location_) == XR_SUCCESS;
  }
  // The same calls, each timed (ns, the clock reads included).
  void timed_frame(XrTime t, bool& ok, std::array<int64_t, 4>& ns);

  // A predicted display time: now + one 90 Hz frame, in XrTime (XR_KHR_convert_timespec_time).
  XrTime predicted_time();
  // Drains the event queue (outside the timed part: the layer's profile-changed events).
  void poll_events();
  Observed observe();
  bool cube_profile_accepted() const { return cube_profile_accepted_; }

 private:
  void check(XrResult r, const char* call);
  XrPath path(const char* text);
  void wait_for_state(XrSessionState wanted, std::chrono::milliseconds timeout);
  void suggest_bindings();

  XrInstance instance_ = XR_NULL_HANDLE;
  XrSystemId system_ = XR_NULL_SYSTEM_ID;
  XrSession session_ = XR_NULL_HANDLE;
  XrSessionState state_ = XR_SESSION_STATE_UNKNOWN;
  PFN_xrConvertTimespecTimeToTimeKHR to_xr_time_ = nullptr;
  XrPath hand_ = XR_NULL_PATH;
  XrActionSet set_ = XR_NULL_HANDLE;
  XrAction grip_ = XR_NULL_HANDLE;
  XrAction squeeze_ = XR_NULL_HANDLE;
  XrAction select_ = XR_NULL_HANDLE;
  XrSpace grip_space_ = XR_NULL_HANDLE;
  XrSpace stage_ = XR_NULL_HANDLE;
  bool cube_profile_accepted_ = false;

  // The frame's structures, set up once (as an application keeps them).
  XrActiveActionSet active_set_{};
  XrActionsSyncInfo sync_info_{};
  XrActionStateGetInfo squeeze_get_{};
  XrActionStateGetInfo select_get_{};
  XrActionStateFloat squeeze_state_{};
  XrActionStateBoolean select_state_{};
  XrSpaceVelocity velocity_{};
  XrSpaceLocation location_{};
};

void XrApp::check(XrResult r, const char* call) {
  if (XR_SUCCEEDED(r)) return;
  char name[XR_MAX_RESULT_STRING_SIZE] = {};
  if (instance_ == XR_NULL_HANDLE || XR_FAILED(xrResultToString(instance_, r, name)))
    std::snprintf(name, sizeof(name), "XrResult %d", static_cast<int>(r));
  throw std::runtime_error(std::string(call) + " failed: " + name);
}

XrPath XrApp::path(const char* text) {
  XrPath p = XR_NULL_PATH;
  check(xrStringToPath(instance_, text, &p), "xrStringToPath");
  return p;
}

XrApp::XrApp() {
  const std::array<const char*, 2> extensions{XR_MND_HEADLESS_EXTENSION_NAME,
                                              XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME};
  auto info = xr_struct<XrInstanceCreateInfo>(XR_TYPE_INSTANCE_CREATE_INFO);
  copy_name(info.applicationInfo.applicationName, XR_MAX_APPLICATION_NAME_SIZE, "bench_layer");
  info.applicationInfo.applicationVersion = 1;
  copy_name(info.applicationInfo.engineName, XR_MAX_ENGINE_NAME_SIZE, "cubexr");
  info.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
  info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  info.enabledExtensionNames = extensions.data();
  try {
    check(xrCreateInstance(&info, &instance_), "xrCreateInstance");
    check(xrGetInstanceProcAddr(instance_, "xrConvertTimespecTimeToTimeKHR",
                                reinterpret_cast<PFN_xrVoidFunction*>(&to_xr_time_)),
          "xrGetInstanceProcAddr(xrConvertTimespecTimeToTimeKHR)");

    auto system_info = xr_struct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
    system_info.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
    check(xrGetSystem(instance_, &system_info, &system_), "xrGetSystem");
    auto session_info = xr_struct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);
    session_info.systemId = system_;  // XR_MND_headless: no graphics binding
    check(xrCreateSession(instance_, &session_info, &session_), "xrCreateSession");

    hand_ = path(kRightHand);
    auto set_info = xr_struct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
    copy_name(set_info.actionSetName, XR_MAX_ACTION_SET_NAME_SIZE, "bench");
    copy_name(set_info.localizedActionSetName, XR_MAX_LOCALIZED_ACTION_SET_NAME_SIZE, "Bench");
    check(xrCreateActionSet(instance_, &set_info, &set_), "xrCreateActionSet");
    auto action = [&](const char* name, XrActionType type) {
      auto a = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
      copy_name(a.actionName, XR_MAX_ACTION_NAME_SIZE, name);
      copy_name(a.localizedActionName, XR_MAX_LOCALIZED_ACTION_NAME_SIZE, name);
      a.actionType = type;
      a.countSubactionPaths = 1;
      a.subactionPaths = &hand_;
      XrAction out = XR_NULL_HANDLE;
      check(xrCreateAction(set_, &a, &out), "xrCreateAction");
      return out;
    };
    grip_ = action("grip_pose", XR_ACTION_TYPE_POSE_INPUT);
    squeeze_ = action("squeeze_value", XR_ACTION_TYPE_FLOAT_INPUT);
    select_ = action("select_click", XR_ACTION_TYPE_BOOLEAN_INPUT);
    suggest_bindings();

    auto attach = xr_struct<XrSessionActionSetsAttachInfo>(XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
    attach.countActionSets = 1;
    attach.actionSets = &set_;
    check(xrAttachSessionActionSets(session_, &attach), "xrAttachSessionActionSets");

    auto space_info = xr_struct<XrActionSpaceCreateInfo>(XR_TYPE_ACTION_SPACE_CREATE_INFO);
    space_info.action = grip_;
    space_info.subactionPath = hand_;
    space_info.poseInActionSpace = kIdentity;
    check(xrCreateActionSpace(session_, &space_info, &grip_space_), "xrCreateActionSpace");
    auto stage_info = xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
    stage_info.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_STAGE;
    stage_info.poseInReferenceSpace = kIdentity;
    check(xrCreateReferenceSpace(session_, &stage_info, &stage_), "xrCreateReferenceSpace(STAGE)");

    wait_for_state(XR_SESSION_STATE_READY, std::chrono::seconds(5));
    auto begin = xr_struct<XrSessionBeginInfo>(XR_TYPE_SESSION_BEGIN_INFO);
    begin.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
    check(xrBeginSession(session_, &begin), "xrBeginSession");
    // FOCUSED: xrSyncActions answers XR_SUCCESS and the actions can be active.
    wait_for_state(XR_SESSION_STATE_FOCUSED, std::chrono::seconds(5));
  } catch (...) {
    if (instance_ != XR_NULL_HANDLE) xrDestroyInstance(instance_);
    throw;
  }

  active_set_ = {set_, XR_NULL_PATH};
  sync_info_ = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
  sync_info_.countActiveActionSets = 1;
  sync_info_.activeActionSets = &active_set_;
  squeeze_get_ = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
  squeeze_get_.action = squeeze_;
  squeeze_get_.subactionPath = hand_;
  select_get_ = squeeze_get_;
  select_get_.action = select_;
  squeeze_state_ = xr_struct<XrActionStateFloat>(XR_TYPE_ACTION_STATE_FLOAT);
  select_state_ = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
  velocity_ = xr_struct<XrSpaceVelocity>(XR_TYPE_SPACE_VELOCITY);
  location_ = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION, &velocity_);
}

void XrApp::suggest_bindings() {
  auto suggest = [&](const char* profile,
                     std::initializer_list<std::pair<XrAction, const char*>> bindings) {
    std::vector<XrActionSuggestedBinding> list;
    for (const auto& [a, component] : bindings)
      list.push_back({a, path((std::string(kRightHand) + component).c_str())});
    auto info = xr_struct<XrInteractionProfileSuggestedBinding>(
        XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
    info.interactionProfile = path(profile);
    info.countSuggestedBindings = static_cast<uint32_t>(list.size());
    info.suggestedBindings = list.data();
    return xrSuggestInteractionProfileBindings(instance_, &info);
  };
  // The cube's own profile: the layer keeps it from the runtime; the runtime alone refuses it.
  const XrResult cube = suggest(kCubeProfile, {{grip_, "/input/grip/pose"},
                                               {squeeze_, "/input/squeeze/value"},
                                               {select_, "/input/select/click"}});
  if (cube != XR_ERROR_PATH_UNSUPPORTED) check(cube, "xrSuggestInteractionProfileBindings(cube)");
  cube_profile_accepted_ = XR_SUCCEEDED(cube);
  // The simple controller has no squeeze: the float action reads its select click (0 or 1), so
  // that both action states are active in the baseline too.
  check(suggest(kSimpleProfile, {{grip_, "/input/grip/pose"},
                                 {squeeze_, "/input/select/click"},
                                 {select_, "/input/select/click"}}),
        "xrSuggestInteractionProfileBindings(simple_controller)");
}

void XrApp::wait_for_state(XrSessionState wanted, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (state_ != wanted) {
    poll_events();
    if (state_ == wanted) break;
    if (Clock::now() > deadline) {
      throw std::runtime_error("the session never reached state " +
                               std::to_string(static_cast<int>(wanted)) + " (at " +
                               std::to_string(static_cast<int>(state_)) + ")");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void XrApp::poll_events() {
  for (;;) {
    auto event = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
    const XrResult r = xrPollEvent(instance_, &event);
    if (r == XR_EVENT_UNAVAILABLE) return;
    check(r, "xrPollEvent");
    if (event.type == XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED) {
      XrEventDataSessionStateChanged changed;
      std::memcpy(&changed, &event, sizeof(changed));
      state_ = changed.state;
    }
  }
}

XrApp::~XrApp() {
  // A clean exit (STOPPING, xrEndSession), so the runtime and the layer see the usual order.
  if (state_ == XR_SESSION_STATE_FOCUSED && XR_SUCCEEDED(xrRequestExitSession(session_))) {
    try {
      wait_for_state(XR_SESSION_STATE_STOPPING, std::chrono::seconds(2));
      xrEndSession(session_);
    } catch (const std::exception&) {
      // Destroying the instance takes the session with it.
    }
  }
  xrDestroyInstance(instance_);
}

XrTime XrApp::predicted_time() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  XrTime t = 0;
  check(to_xr_time_(instance_, &now, &t), "xrConvertTimespecTimeToTimeKHR");
  return t + 11'111'111;
}

void XrApp::timed_frame(XrTime t, bool& ok, std::array<int64_t, 4>& ns) {
  const auto t0 = Clock::now();
  ok &= xrSyncActions(session_, &sync_info_) == XR_SUCCESS;
  const auto t1 = Clock::now();
  ok &= xrGetActionStateFloat(session_, &squeeze_get_, &squeeze_state_) == XR_SUCCESS;
  const auto t2 = Clock::now();
  ok &= xrGetActionStateBoolean(session_, &select_get_, &select_state_) == XR_SUCCESS;
  const auto t3 = Clock::now();
  ok &= xrLocateSpace(grip_space_, stage_, t, &location_) == XR_SUCCESS;
  const auto t4 = Clock::now();
  ns = {(t1 - t0).count(), (t2 - t1).count(), (t3 - t2).count(), (t4 - t3).count()};
}

Observed XrApp::observe() {
  bool ok = true;
  frame(predicted_time(), ok);
  if (!ok) throw std::runtime_error("a frame call failed");
  Observed o;
  auto profile = xr_struct<XrInteractionProfileState>(XR_TYPE_INTERACTION_PROFILE_STATE);
  check(xrGetCurrentInteractionProfile(session_, hand_, &profile),
        "xrGetCurrentInteractionProfile");
  if (profile.interactionProfile != XR_NULL_PATH) {
    char text[XR_MAX_PATH_LENGTH] = {};
    uint32_t n = 0;
    check(xrPathToString(instance_, profile.interactionProfile, sizeof(text), &n, text),
          "xrPathToString");
    o.profile = text;
  }
  o.squeeze_active = squeeze_state_.isActive == XR_TRUE;
  o.select_active = select_state_.isActive == XR_TRUE;
  o.flags = location_.locationFlags;
  o.velocity_flags = velocity_.velocityFlags;
  o.position = location_.pose.position;
  return o;
}

// The layer's shared library is mapped into this process (the loader loaded it).
bool layer_mapped() {
  void* handle = ::dlopen(CUBEXR_BENCH_LAYER_LIBRARY, RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) return false;
  ::dlclose(handle);  // drops only the reference NOLOAD took
  return true;
}

// ---- configurations ----

enum class Config { kRuntimeAlone, kPassThrough, kDeviceAbsent, kActive };
constexpr std::array kConfigs = {Config::kRuntimeAlone, Config::kPassThrough, Config::kDeviceAbsent,
                                 Config::kActive};

const char* config_name(Config c) {
  switch (c) {
    case Config::kRuntimeAlone:
      return "1 runtime alone (CUBEXR_LAYER_DISABLE=1)";
    case Config::kPassThrough:
      return "2a layer, pass-through (no configuration)";
    case Config::kDeviceAbsent:
      return "2b layer, cube configured but absent";
    case Config::kActive:
      return "3 layer active, cube present and aligned";
  }
  return "?";
}

struct Round {
  double ns_per_frame = 0.0;        // median of the batches
  std::array<double, 4> call_ns{};  // per-call medians (clock read subtracted)
  double tracked_fraction = 1.0;    // batches whose last frame had the position tracked
  Observed observed;
};

class Bench {
 public:
  explicit Bench(const Options& options)
      : options_(options), home_("cubexr-bench-layer", CUBEXR_BENCH_RUNTIME_MANIFEST) {
    // The layer from this build's tree, as an implicit layer (enable_environment).
    home_.env().set("XDG_DATA_HOME", CUBEXR_BENCH_LAYER_DATA_DIR);
    home_.env().set("CUBEXR_LAYER_ENABLE", "1");
    // The layer reads these once, on first use: its log goes to a file, never to stdout.
    home_.env().set("CUBEXR_LOG_FILE", log_path().string());
    home_.env().set("CUBEXR_LOG_LEVEL", "info");
    if (options_.loader_debug) home_.env().set("XR_LOADER_DEBUG", "all");
    intrinsics_ = std::string(CUBEXR_BENCH_SOURCE_DIR) + "/manifest/camera-640x360.yaml";
    cube_model_ = std::string(CUBEXR_BENCH_SOURCE_DIR) + "/manifest/cube-default.json";
    clock_ns_ = measure_clock_read();
  }

  std::filesystem::path log_path() const { return home_.root() / "layer.log"; }
  double clock_read_ns() const { return clock_ns_; }

  Round run(Config config);

 private:
  static double measure_clock_read();
  void write_config(const std::string& device_id, const std::string& camera_url);
  Round measure(XrApp& app, Config config);
  void wait_tracked(XrApp& app);
  // Until the simulated cube has left its start hold: the measurement sees a moving cube (the
  // tracker fusing camera poses and IMU as in use), not one lying still.
  void wait_moving(XrApp& app, const tools::SimRig& sim);

  Options options_;
  test::IsolatedXrHome home_;
  std::string intrinsics_;
  std::string cube_model_;
  double clock_ns_ = 0.0;
  SilentPort silent_;        // the absent cube's port
  bool layer_seen_ = false;  // the layer's library has been mapped (by a layered instance)
};

double Bench::measure_clock_read() {
  std::vector<double> v;
  for (int i = 0; i < 20000; ++i) {
    const auto a = Clock::now();
    const auto b = Clock::now();
    v.push_back(static_cast<double>((b - a).count()));
  }
  return median(v);
}

void Bench::write_config(const std::string& device_id, const std::string& camera_url) {
  Json::Value c(Json::objectValue);
  c["device"]["id"] = device_id;
  if (!camera_url.empty()) {
    c["camera"]["source"] = camera_url;
    c["camera"]["intrinsics"] = intrinsics_;
  }
  c["cube_model"] = cube_model_;
  // The default registration (docs/configuration.md): the grip lands ~0.5 m in front of it.
  c["registration"]["reference_space"] = "STAGE";
  for (double x : {0.0, 1.0, -1.0}) c["registration"]["T_S_C"]["p"].append(x);
  for (double x : {0.0, 0.0, 0.0, 1.0}) c["registration"]["T_S_C"]["q"].append(x);
  c["hand"] = "right";
  c["force"]["full_scale_n"] = 20.0;
  // A device calibration file in the temporary home would be someone else's cube.
  c["tracker"]["load_device_calibration"] = false;
  c["log"]["level"] = "info";
  c["log"]["file"] = log_path().string();
  Json::StreamWriterBuilder writer;
  writer["indentation"] = "  ";
  const std::filesystem::path path = home_.root() / "config.json";
  write_file(path, Json::writeString(writer, c) + "\n");
  home_.env().set("CUBEXR_CONFIG", path.string());
}

void Bench::wait_tracked(XrApp& app) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options_.track_timeout_s));
  Observed o;
  for (;;) {
    app.poll_events();
    o = app.observe();
    if (o.profile == kCubeProfile && (o.flags & XR_SPACE_LOCATION_POSITION_TRACKED_BIT) != 0)
      return;
    if (Clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  char what[256];
  std::snprintf(what, sizeof(what),
                "the cube's grip was not position-tracked within %.0f s (profile %s, location "
                "flags 0x%llx): the tracker did not align or the camera did not see the cube",
                options_.track_timeout_s, o.profile.c_str(),
                static_cast<unsigned long long>(o.flags));
  throw std::runtime_error(what);
}

void Bench::wait_moving(XrApp& app, const tools::SimRig& sim) {
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options_.start_hold_s + 5.0));
  for (;;) {
    const int64_t now_ns = Clock::now().time_since_epoch().count();  // CLOCK_MONOTONIC
    if (sim.speed_m_s(now_ns) > 1e-6 || sim.rate_rad_s(now_ns) > 1e-6) return;
    if (Clock::now() > deadline)
      throw std::runtime_error("the simulated cube never started moving");
    app.poll_events();
    app.observe();  // an application keeps its frame loop going meanwhile
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

Round Bench::measure(XrApp& app, Config config) {
  Round round;
  bool ok = true;
  // Warm-up: caches, branch predictors, the first-call paths, and the core's clock (a core that
  // idled runs slower for a while): at least 2000 frames and warmup_s.
  XrTime t = app.predicted_time();
  const auto warm_until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options_.warmup_s));
  for (int i = 0; i < 2000 || Clock::now() < warm_until; ++i) {
    if (i % 2000 == 0) {
      app.poll_events();
      t = app.predicted_time();
    }
    app.frame(t, ok);
  }

  const int batches = std::max(1, options_.frames / options_.batch);
  std::vector<double> per_frame;
  per_frame.reserve(static_cast<size_t>(batches));
  int tracked = 0;
  for (int b = 0; b < batches; ++b) {
    // Between batches, untimed: a fresh display time (the cube moves on), the event queue.
    if (b % 20 == 0) app.poll_events();
    t = app.predicted_time();
    const auto start = Clock::now();
    for (int i = 0; i < options_.batch; ++i) app.frame(t, ok);
    const auto end = Clock::now();
    per_frame.push_back(static_cast<double>((end - start).count()) / options_.batch);
    if (config == Config::kActive) {
      const Observed o = app.observe();
      if ((o.flags & XR_SPACE_LOCATION_POSITION_TRACKED_BIT) != 0) ++tracked;
    }
  }
  round.ns_per_frame = median(per_frame);
  if (config == Config::kActive) round.tracked_fraction = static_cast<double>(tracked) / batches;

  // Per-call split: a quarter of the frames, each call timed on its own.
  const int split_frames = std::max(1000, options_.frames / 4);
  std::array<std::vector<double>, 4> calls;
  for (auto& v : calls) v.reserve(static_cast<size_t>(split_frames));
  std::array<int64_t, 4> ns{};
  for (int i = 0; i < split_frames; ++i) {
    if (i % 2000 == 0) {
      app.poll_events();
      t = app.predicted_time();
    }
    app.timed_frame(t, ok, ns);
    for (size_t k = 0; k < 4; ++k) calls[k].push_back(static_cast<double>(ns[k]));
  }
  for (size_t k = 0; k < 4; ++k) round.call_ns[k] = std::max(0.0, median(calls[k]) - clock_ns_);
  if (!ok) throw std::runtime_error("a measured call did not return XR_SUCCESS");
  app.poll_events();
  round.observed = app.observe();
  return round;
}

Round Bench::run(Config config) {
  home_.env().set("CUBEXR_LAYER_DISABLE", std::nullopt);
  home_.env().set("CUBEXR_CONFIG", std::nullopt);
  switch (config) {
    case Config::kRuntimeAlone: {
      home_.env().set("CUBEXR_LAYER_DISABLE", "1");
      XrApp app;
      // The loader keeps a layer's library mapped once it has loaded it, so the NOLOAD check
      // proves the layer's absence only until the first layered instance (round 1).
      if (app.cube_profile_accepted() || (!layer_seen_ && layer_mapped()))
        throw std::runtime_error("the layer is in the chain although CUBEXR_LAYER_DISABLE=1");
      return measure(app, config);
    }
    case Config::kPassThrough: {
      // No CUBEXR_CONFIG and nothing in the temporary XDG_CONFIG_HOME / HOME. Pass-through
      // passes the cube profile's suggestion down too (the runtime refuses it): to the
      // application it looks like the runtime alone, so check that the loader mapped the layer.
      XrApp app;
      layer_seen_ = layer_mapped();
      if (!layer_seen_)
        throw std::runtime_error(std::string("the layer library is not loaded: ") +
                                 CUBEXR_BENCH_LAYER_LIBRARY);
      return measure(app, config);
    }
    case Config::kDeviceAbsent: {
      write_config("127.0.0.1:" + std::to_string(silent_.port()), "");
      XrApp app;
      if (!app.cube_profile_accepted())
        throw std::runtime_error("the cube's profile was refused: the layer is not in the chain");
      return measure(app, config);
    }
    case Config::kActive: {
      tools::SimRigParams params;
      params.name = "cubexr-bench-sim";
      params.start_hold_s = options_.start_hold_s;
      params.port = 0;  // the first free simulated-cube port
      params.camera = true;
      params.camera_params.intrinsics_path = intrinsics_;
      params.camera_params.cube_path = cube_model_;
      tools::SimRig sim(params);
      write_config(sim.endpoint(), sim.camera_url());
      XrApp app;
      wait_tracked(app);
      wait_moving(app, sim);
      return measure(app, config);
    }
  }
  throw std::logic_error("unknown configuration");
}

std::string flags_text(const Observed& o) {
  std::string s;
  s += (o.flags & XR_SPACE_LOCATION_ORIENTATION_VALID_BIT) ? "Ov" : "--";
  s += (o.flags & XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT) ? "Ot" : "--";
  s += (o.flags & XR_SPACE_LOCATION_POSITION_VALID_BIT) ? "Pv" : "--";
  s += (o.flags & XR_SPACE_LOCATION_POSITION_TRACKED_BIT) ? "Pt" : "--";
  s += (o.velocity_flags & XR_SPACE_VELOCITY_LINEAR_VALID_BIT) ? " Lv" : " --";
  s += (o.velocity_flags & XR_SPACE_VELOCITY_ANGULAR_VALID_BIT) ? "Av" : "--";
  return s;
}

std::string short_profile(const std::string& p) {
  const std::string prefix = "/interaction_profiles/";
  return p.rfind(prefix, 0) == 0 ? p.substr(prefix.size()) : p;
}

void print_results(const Options& o, const Bench& bench,
                   const std::array<std::vector<Round>, 4>& rounds) {
  std::array<double, 4> med{};
  std::array<std::array<double, 4>, 4> call_med{};
  for (size_t c = 0; c < 4; ++c) {
    std::vector<double> v;
    for (const Round& r : rounds[c]) v.push_back(r.ns_per_frame);
    med[c] = median(v);
    for (size_t k = 0; k < 4; ++k) {
      std::vector<double> w;
      for (const Round& r : rounds[c]) w.push_back(r.call_ns[k]);
      call_med[c][k] = median(w);
    }
  }
  std::printf("\n## bench_layer: the layer's added cost per frame\n\n");
  std::printf(
      "Frame = xrSyncActions + xrGetActionStateFloat + xrGetActionStateBoolean + xrLocateSpace "
      "(grip in STAGE, velocity chained). %d rounds x %d frames per configuration, interleaved; "
      "ns/frame = median over rounds of the median %d-frame batch. Target: <= %.0f ns added.\n\n",
      o.rounds, o.frames, o.batch, kTargetAddedNs);
  std::printf(
      "| configuration | ns/frame | rounds min-max | added ns | ratio | target | what the app saw "
      "|\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | --- | --- |\n");
  for (size_t c = 0; c < 4; ++c) {
    double lo = 1e300, hi = 0.0;
    for (const Round& r : rounds[c]) {
      lo = std::min(lo, r.ns_per_frame);
      hi = std::max(hi, r.ns_per_frame);
    }
    const Round& last = rounds[c].back();
    char seen[200];
    std::snprintf(seen, sizeof(seen), "%s; squeeze %s, select %s; grip %s",
                  short_profile(last.observed.profile).c_str(),
                  last.observed.squeeze_active ? "active" : "inactive",
                  last.observed.select_active ? "active" : "inactive",
                  flags_text(last.observed).c_str());
    std::string tracked;
    if (kConfigs[c] == Config::kActive) {
      double worst = 1.0;
      for (const Round& r : rounds[c]) worst = std::min(worst, r.tracked_fraction);
      char t[64];
      std::snprintf(t, sizeof(t), "; position tracked in >= %.0f %% of batches", worst * 100.0);
      tracked = t;
    }
    if (c == 0) {
      std::printf("| %s | %.0f | %.0f-%.0f | — | 1.00 | baseline | %s |\n",
                  config_name(kConfigs[c]), med[c], lo, hi, seen);
    } else {
      const double added = med[c] - med[0];
      std::printf("| %s | %.0f | %.0f-%.0f | %+.0f | %.2f | %s | %s%s |\n",
                  config_name(kConfigs[c]), med[c], lo, hi, added, med[c] / med[0],
                  added <= kTargetAddedNs ? "PASS" : "FAIL", seen, tracked.c_str());
    }
  }
  std::printf(
      "\nPer call (ns, median over rounds of the per-call median; each call timed on its own, "
      "the clock read's %.0f ns subtracted; added vs the runtime alone in brackets):\n\n",
      bench.clock_read_ns());
  std::printf(
      "| configuration | xrSyncActions | xrGetActionStateFloat | xrGetActionStateBoolean | "
      "xrLocateSpace | sum |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: |\n");
  for (size_t c = 0; c < 4; ++c) {
    std::printf("| %s |", config_name(kConfigs[c]));
    double sum = 0.0, sum0 = 0.0;
    for (size_t k = 0; k < 4; ++k) {
      sum += call_med[c][k];
      sum0 += call_med[0][k];
      if (c == 0) {
        std::printf(" %.0f |", call_med[c][k]);
      } else {
        std::printf(" %.0f (%+.0f) |", call_med[c][k], call_med[c][k] - call_med[0][k]);
      }
    }
    if (c == 0) {
      std::printf(" %.0f |\n", sum);
    } else {
      std::printf(" %.0f (%+.0f) |\n", sum, sum - sum0);
    }
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  try {
    options = parse_options(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_layer: %s\n", e.what());
    return 2;
  }
  std::unique_ptr<Bench> bench;
  try {
    bench = std::make_unique<Bench>(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_layer: %s\n", e.what());
    return 1;
  }
  std::array<std::vector<Round>, 4> rounds;
  for (int r = 0; r < options.rounds; ++r) {
    for (size_t c = 0; c < kConfigs.size(); ++c) {
      const auto start = Clock::now();
      try {
        rounds[c].push_back(bench->run(kConfigs[c]));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_layer: round %d, %s: %s\n--- layer log %s\n%s\n", r + 1,
                     config_name(kConfigs[c]), e.what(), bench->log_path().c_str(),
                     cubexr::test::read_text(bench->log_path()).c_str());
        return 1;
      }
      std::fprintf(stderr, "round %d/%d  %-45s %7.0f ns/frame  (%.1f s)\n", r + 1, options.rounds,
                   config_name(kConfigs[c]), rounds[c].back().ns_per_frame,
                   std::chrono::duration<double>(Clock::now() - start).count());
    }
  }
  print_results(options, *bench, rounds);
  return 0;
}

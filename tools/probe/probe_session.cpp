#include "tools/probe/probe_session.hpp"

#include <openxr/openxr_reflection.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tools/interrupt.hpp"
#include "tools/probe/exit_codes.hpp"
#include "tools/probe/xr_error.hpp"
#include "tools/probe/xr_struct.hpp"

namespace cubexr::tools::probe {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kCubeProfile = "/interaction_profiles/cubexr/instrumented_cube";
constexpr const char* kSimpleProfile = "/interaction_profiles/khr/simple_controller";
constexpr XrPosef kIdentity{{0.0f, 0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}};

const char* state_name(XrSessionState state) {
  switch (state) {
#define CUBEXR_PROBE_STATE_CASE(name, value) \
  case name:                                 \
    return #name;
    XR_LIST_ENUM_XrSessionState(CUBEXR_PROBE_STATE_CASE)
#undef CUBEXR_PROBE_STATE_CASE
        default : return "XR_SESSION_STATE_<unknown>";
  }
}

// Copies an event out of the polling buffer into its own type (no aliasing through casts).
template <typename T>
T event_as(const XrEventDataBuffer& buffer) {
  T event;
  std::memcpy(&event, &buffer, sizeof(T));
  return event;
}

// Sleeps until `when`, in short slices so that SIGINT/SIGTERM end an interruptible wait at
// once. Waits while leaving are not interruptible (the signal is still set then; they are short).
void sleep_until(Clock::time_point when, bool interruptible) {
  constexpr auto kSlice = std::chrono::milliseconds(20);
  for (auto now = Clock::now(); now < when && !(interruptible && interrupted());
       now = Clock::now()) {
    std::this_thread::sleep_for(std::min<Clock::duration>(when - now, kSlice));
  }
}

std::optional<PoseSample> to_pose(const XrSpaceLocation& loc) {
  const bool orientation = (loc.locationFlags & XR_SPACE_LOCATION_ORIENTATION_VALID_BIT) != 0;
  const bool position = (loc.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT) != 0;
  if (!orientation && !position) return std::nullopt;
  PoseSample pose;
  const XrPosef& p = loc.pose;
  if (position) pose.p = std::array<double, 3>{p.position.x, p.position.y, p.position.z};
  // XrQuaternionf is x, y, z, w; the project writes w first.
  if (orientation)
    pose.q_wxyz =
        std::array<double, 4>{p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z};
  return pose;
}

std::array<double, 3> to_array(const XrVector3f& v) {
  return {v.x, v.y, v.z};
}

}  // namespace

ProbeSession::ProbeSession(const ProbeOptions& options, JsonLineWriter& writer,
                           const ProbeSessionParams& params)
    : options_(options), writer_(writer), params_(params), failure_code_(kExitNoRuntime) {}

ProbeSession::~ProbeSession() {
  // Children first; the results do not matter any more (the instance takes the rest with it).
  for (XrSpace space : {grip_space_, aim_space_, base_space_}) {
    if (space != XR_NULL_HANDLE) xrDestroySpace(space);
  }
  if (action_set_ != XR_NULL_HANDLE) xrDestroyActionSet(action_set_);
  if (session_ != XR_NULL_HANDLE) xrDestroySession(session_);
  if (instance_ != XR_NULL_HANDLE) xrDestroyInstance(instance_);
}

void ProbeSession::check(XrResult result, const char* call) {
  check_xr(instance_, result, call, failure_code_);
}

XrPath ProbeSession::to_path(const char* text) {
  XrPath path = XR_NULL_PATH;
  check(xrStringToPath(instance_, text, &path), "xrStringToPath");
  return path;
}

void ProbeSession::create_instance() {
  const char* runtime_json = std::getenv("XR_RUNTIME_JSON");
  const std::string where =
      runtime_json != nullptr ? std::string(" (XR_RUNTIME_JSON=") + runtime_json + ")" : "";
  uint32_t count = 0;
  XrResult r = xrEnumerateInstanceExtensionProperties(nullptr, 0, &count, nullptr);
  std::vector<XrExtensionProperties> extensions(count,
                                                {XR_TYPE_EXTENSION_PROPERTIES, nullptr, {}, 0});
  if (XR_SUCCEEDED(r))
    r = xrEnumerateInstanceExtensionProperties(nullptr, count, &count, extensions.data());
  if (XR_FAILED(r)) {
    throw ProbeError("no OpenXR runtime: xrEnumerateInstanceExtensionProperties failed: " +
                         result_name(XR_NULL_HANDLE, r) + where,
                     kExitNoRuntime);
  }
  bool headless = false;
  bool timespec = false;
  for (const XrExtensionProperties& e : extensions) {
    headless = headless || std::strcmp(e.extensionName, XR_MND_HEADLESS_EXTENSION_NAME) == 0;
    timespec =
        timespec || std::strcmp(e.extensionName, XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME) == 0;
  }
  if (!headless) {
    throw ProbeError("the OpenXR runtime does not offer " +
                         std::string(XR_MND_HEADLESS_EXTENSION_NAME) +
                         ", which the probe needs (it has no graphics)" + where,
                     kExitNoRuntime);
  }
  std::vector<const char*> enabled{XR_MND_HEADLESS_EXTENSION_NAME};
  if (timespec) enabled.push_back(XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME);

  auto info = xr_struct<XrInstanceCreateInfo>(XR_TYPE_INSTANCE_CREATE_INFO);
  copy_name(info.applicationInfo.applicationName, XR_MAX_APPLICATION_NAME_SIZE, "cubexr-probe");
  info.applicationInfo.applicationVersion = 1;
  copy_name(info.applicationInfo.engineName, XR_MAX_ENGINE_NAME_SIZE, "cubexr");
  info.applicationInfo.engineVersion = 1;
  info.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
  info.enabledExtensionCount = static_cast<uint32_t>(enabled.size());
  info.enabledExtensionNames = enabled.data();
  r = xrCreateInstance(&info, &instance_);
  if (XR_FAILED(r)) {
    instance_ = XR_NULL_HANDLE;
    throw ProbeError("xrCreateInstance failed: " + result_name(XR_NULL_HANDLE, r) + where,
                     kExitNoRuntime);
  }

  auto props = xr_struct<XrInstanceProperties>(XR_TYPE_INSTANCE_PROPERTIES);
  if (XR_SUCCEEDED(xrGetInstanceProperties(instance_, &props))) {
    spdlog::info("runtime: {} {}.{}.{}", props.runtimeName, XR_VERSION_MAJOR(props.runtimeVersion),
                 XR_VERSION_MINOR(props.runtimeVersion), XR_VERSION_PATCH(props.runtimeVersion));
  }
  if (timespec) {
    // A failure here only costs the zero-time fallback and t_host_s; keep going without them.
    const XrResult a =
        xrGetInstanceProcAddr(instance_, "xrConvertTimespecTimeToTimeKHR",
                              reinterpret_cast<PFN_xrVoidFunction*>(&timespec_to_time_));
    const XrResult b =
        xrGetInstanceProcAddr(instance_, "xrConvertTimeToTimespecTimeKHR",
                              reinterpret_cast<PFN_xrVoidFunction*>(&time_to_timespec_));
    if (XR_FAILED(a) || XR_FAILED(b)) {
      spdlog::warn("XR_KHR_convert_timespec_time functions unavailable: {} / {}",
                   result_name(instance_, a), result_name(instance_, b));
      timespec_to_time_ = nullptr;
      time_to_timespec_ = nullptr;
    }
  } else {
    spdlog::info("the runtime does not offer {}: time comes from xrWaitFrame only",
                 XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME);
  }
}

void ProbeSession::create_system() {
  auto info = xr_struct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
  info.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
  check(xrGetSystem(instance_, &info, &system_), "xrGetSystem(HEAD_MOUNTED_DISPLAY)");
  auto props = xr_struct<XrSystemProperties>(XR_TYPE_SYSTEM_PROPERTIES);
  if (XR_SUCCEEDED(xrGetSystemProperties(instance_, system_, &props)))
    spdlog::info("system: {}", props.systemName);
  failure_code_ = kExitRuntimeError;

  // xrBeginSession and xrEndFrame want a view configuration and a blend mode the system offers;
  // a headless runtime may list none, and then ignores them (the defaults stay).
  uint32_t n = 0;
  if (XR_SUCCEEDED(xrEnumerateViewConfigurations(instance_, system_, 0, &n, nullptr)) && n > 0) {
    std::vector<XrViewConfigurationType> types(n);
    if (XR_SUCCEEDED(xrEnumerateViewConfigurations(instance_, system_, n, &n, types.data())) &&
        n > 0)
      view_configuration_ = types[0];
  }
  n = 0;
  if (XR_SUCCEEDED(xrEnumerateEnvironmentBlendModes(instance_, system_, view_configuration_, 0, &n,
                                                    nullptr)) &&
      n > 0) {
    std::vector<XrEnvironmentBlendMode> modes(n);
    if (XR_SUCCEEDED(xrEnumerateEnvironmentBlendModes(instance_, system_, view_configuration_, n,
                                                      &n, modes.data())) &&
        n > 0)
      blend_mode_ = modes[0];
  }
}

void ProbeSession::create_session() {
  // XR_MND_headless: no graphics binding in the chain.
  auto info = xr_struct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);
  info.systemId = system_;
  check(xrCreateSession(instance_, &info, &session_), "xrCreateSession(headless)");
}

XrAction ProbeSession::create_action(const char* name, const char* localized, XrActionType type) {
  auto info = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
  copy_name(info.actionName, XR_MAX_ACTION_NAME_SIZE, name);
  copy_name(info.localizedActionName, XR_MAX_LOCALIZED_ACTION_NAME_SIZE, localized);
  info.actionType = type;
  info.countSubactionPaths = 1;
  info.subactionPaths = &hand_;
  XrAction action = XR_NULL_HANDLE;
  check(xrCreateAction(action_set_, &info, &action), "xrCreateAction");
  return action;
}

void ProbeSession::create_actions() {
  hand_ = to_path(hand_path(options_.hand));
  auto info = xr_struct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
  copy_name(info.actionSetName, XR_MAX_ACTION_SET_NAME_SIZE, "cubexr_probe");
  copy_name(info.localizedActionSetName, XR_MAX_LOCALIZED_ACTION_SET_NAME_SIZE, "cubexr probe");
  info.priority = 0;
  check(xrCreateActionSet(instance_, &info, &action_set_), "xrCreateActionSet");
  grip_pose_ = create_action("grip_pose", "Grip pose", XR_ACTION_TYPE_POSE_INPUT);
  aim_pose_ = create_action("aim_pose", "Aim pose", XR_ACTION_TYPE_POSE_INPUT);
  squeeze_value_ = create_action("squeeze_value", "Squeeze value", XR_ACTION_TYPE_FLOAT_INPUT);
  squeeze_force_ = create_action("squeeze_force", "Squeeze force", XR_ACTION_TYPE_FLOAT_INPUT);
  squeeze_click_ = create_action("squeeze_click", "Squeeze click", XR_ACTION_TYPE_BOOLEAN_INPUT);
  select_click_ = create_action("select_click", "Select click", XR_ACTION_TYPE_BOOLEAN_INPUT);
}

void ProbeSession::suggest_bindings() {
  const std::string hand = hand_path(options_.hand);
  struct Binding {
    XrAction action;
    const char* component;
  };
  // Returns the runtime's answer; only a malformed path (our bug) throws.
  auto suggest = [&](const char* profile, std::initializer_list<Binding> bindings) {
    std::vector<XrActionSuggestedBinding> suggested;
    for (const Binding& b : bindings)
      suggested.push_back({b.action, to_path((hand + b.component).c_str())});
    auto info = xr_struct<XrInteractionProfileSuggestedBinding>(
        XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
    info.interactionProfile = to_path(profile);
    info.countSuggestedBindings = static_cast<uint32_t>(suggested.size());
    info.suggestedBindings = suggested.data();
    return xrSuggestInteractionProfileBindings(instance_, &info);
  };
  const XrResult cube = suggest(kCubeProfile, {{grip_pose_, "/input/grip/pose"},
                                               {aim_pose_, "/input/aim/pose"},
                                               {squeeze_value_, "/input/squeeze/value"},
                                               {squeeze_force_, "/input/squeeze/force"},
                                               {squeeze_click_, "/input/squeeze/click"},
                                               {select_click_, "/input/select/click"}});
  if (cube == XR_ERROR_PATH_UNSUPPORTED) {
    // Expected without the cubexr layer: runtimes reject profiles they do not know.
    spdlog::info(
        "{}: not known to the runtime (XR_ERROR_PATH_UNSUPPORTED); is the cubexr layer "
        "installed and enabled?",
        kCubeProfile);
  } else if (XR_FAILED(cube)) {
    spdlog::warn("bindings for {} refused: {}", kCubeProfile, result_name(instance_, cube));
  }
  const XrResult simple = suggest(kSimpleProfile, {{grip_pose_, "/input/grip/pose"},
                                                   {aim_pose_, "/input/aim/pose"},
                                                   {select_click_, "/input/select/click"}});
  if (XR_FAILED(simple))
    spdlog::warn("bindings for {} refused: {}", kSimpleProfile, result_name(instance_, simple));
  if (XR_FAILED(cube) && XR_FAILED(simple)) {
    throw ProbeError("the runtime accepted no suggested bindings (" + result_name(instance_, cube) +
                         ", " + result_name(instance_, simple) + ")",
                     kExitRuntimeError);
  }

  auto attach = xr_struct<XrSessionActionSetsAttachInfo>(XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
  attach.countActionSets = 1;
  attach.actionSets = &action_set_;
  check(xrAttachSessionActionSets(session_, &attach), "xrAttachSessionActionSets");
}

void ProbeSession::create_spaces() {
  for (auto [action, space] :
       {std::pair{grip_pose_, &grip_space_}, std::pair{aim_pose_, &aim_space_}}) {
    auto info = xr_struct<XrActionSpaceCreateInfo>(XR_TYPE_ACTION_SPACE_CREATE_INFO);
    info.action = action;
    info.subactionPath = hand_;
    info.poseInActionSpace = kIdentity;
    check(xrCreateActionSpace(session_, &info, space), "xrCreateActionSpace");
  }

  uint32_t n = 0;
  check(xrEnumerateReferenceSpaces(session_, 0, &n, nullptr), "xrEnumerateReferenceSpaces");
  std::vector<XrReferenceSpaceType> types(n);
  check(xrEnumerateReferenceSpaces(session_, n, &n, types.data()), "xrEnumerateReferenceSpaces");
  types.resize(n);
  const bool has_stage =
      std::find(types.begin(), types.end(), XR_REFERENCE_SPACE_TYPE_STAGE) != types.end();
  BaseSpace base = options_.space;
  if (base == BaseSpace::kStage && !has_stage) {
    spdlog::warn("the runtime has no STAGE reference space: poses are in LOCAL");
    base = BaseSpace::kLocal;
  }
  auto info = xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
  info.referenceSpaceType =
      base == BaseSpace::kStage ? XR_REFERENCE_SPACE_TYPE_STAGE : XR_REFERENCE_SPACE_TYPE_LOCAL;
  info.poseInReferenceSpace = kIdentity;
  check(xrCreateReferenceSpace(session_, &info, &base_space_), "xrCreateReferenceSpace");
  spdlog::info("hand {}, poses in {}, {} Hz", hand_path(options_.hand), space_name(base),
               options_.rate_hz);
}

ProbeSession::Loop ProbeSession::poll_events() {
  for (;;) {
    auto event = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
    const XrResult r = xrPollEvent(instance_, &event);
    if (r == XR_EVENT_UNAVAILABLE) return Loop::kContinue;
    check(r, "xrPollEvent");
    switch (event.type) {
      case XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED: {
        const auto e = event_as<XrEventDataSessionStateChanged>(event);
        if (e.session == session_ && on_state(e.state) == Loop::kDone) return Loop::kDone;
        break;
      }
      case XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING:
        spdlog::error("the runtime is going away (instance loss pending)");
        exit_on_loss_ = true;
        return Loop::kDone;
      case XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED:
        update_profile();
        writer_.write_profile_changed(sample_.profile);
        break;
      case XR_TYPE_EVENT_DATA_EVENTS_LOST:
        spdlog::warn("{} OpenXR events lost",
                     event_as<XrEventDataEventsLost>(event).lostEventCount);
        break;
      case XR_TYPE_EVENT_DATA_REFERENCE_SPACE_CHANGE_PENDING:
        spdlog::info("reference space change pending");
        break;
      default:
        spdlog::debug("OpenXR event type {} ignored", static_cast<int>(event.type));
        break;
    }
  }
}

ProbeSession::Loop ProbeSession::on_state(XrSessionState state) {
  state_ = state;
  spdlog::debug("session state {}", state_name(state));
  switch (state) {
    case XR_SESSION_STATE_READY: {
      if (exit_requested_) return Loop::kDone;  // asked to stop before ever running
      auto info = xr_struct<XrSessionBeginInfo>(XR_TYPE_SESSION_BEGIN_INFO);
      info.primaryViewConfigurationType = view_configuration_;
      check(xrBeginSession(session_, &info), "xrBeginSession");
      running_ = true;
      frame_loop_ = true;
      break;
    }
    case XR_SESSION_STATE_STOPPING:
      check(xrEndSession(session_), "xrEndSession");
      running_ = false;
      if (!exit_requested_) spdlog::info("the runtime stopped the session");
      break;
    case XR_SESSION_STATE_EXITING:
      return Loop::kDone;
    case XR_SESSION_STATE_LOSS_PENDING:
      spdlog::error("the session is being lost (XR_SESSION_STATE_LOSS_PENDING)");
      exit_on_loss_ = true;
      return Loop::kDone;
    default:
      break;
  }
  return Loop::kContinue;
}

void ProbeSession::request_exit() {
  exit_requested_ = true;
  exit_deadline_ = Clock::now() + params_.exit_timeout;
  const XrResult r = xrRequestExitSession(session_);
  if (XR_FAILED(r)) {
    spdlog::warn("xrRequestExitSession failed: {}", result_name(instance_, r));
    exit_deadline_ = Clock::now();  // nothing to wait for
  }
}

XrTime ProbeSession::xr_now() {
  if (timespec_to_time_ != nullptr) {
    timespec now{};
    ::clock_gettime(CLOCK_MONOTONIC, &now);
    XrTime t = 0;
    check(timespec_to_time_(instance_, &now, &t), "xrConvertTimespecTimeToTimeKHR");
    return t;
  }
  if (last_frame_time_ > 0) {
    // No conversion: extrapolate from the last time a frame carried.
    return last_frame_time_ +
           std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - last_frame_steady_)
               .count();
  }
  throw ProbeError(
      "no time to locate poses at: the runtime's frames carry no predictedDisplayTime and it "
      "offers no " XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME,
      kExitRuntimeError);
}

double ProbeSession::host_seconds(XrTime t) {
  timespec ts{};
  if (time_to_timespec_ != nullptr && XR_SUCCEEDED(time_to_timespec_(instance_, t, &ts)))
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
  // steady_clock is CLOCK_MONOTONIC on Linux; without the extension "now" is the best guess.
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

XrTime ProbeSession::frame_step(Clock::time_point next_due) {
  if (frame_loop_) {
    auto wait_info = xr_struct<XrFrameWaitInfo>(XR_TYPE_FRAME_WAIT_INFO);
    auto frame = xr_struct<XrFrameState>(XR_TYPE_FRAME_STATE);
    XrResult r = xrWaitFrame(session_, &wait_info, &frame);
    if (r == XR_ERROR_SESSION_LOST || r == XR_ERROR_INSTANCE_LOST) check(r, "xrWaitFrame");
    if (XR_FAILED(r)) {
      spdlog::info("xrWaitFrame refused ({}): pacing at --rate on the host clock",
                   result_name(instance_, r));
      frame_loop_ = false;
    } else {
      XrTime t = frame.predictedDisplayTime;
      if (t > 0) {
        last_frame_time_ = t;
        last_frame_steady_ = Clock::now();
      } else {
        if (!zero_time_noted_) {
          spdlog::info("xrWaitFrame reports predictedDisplayTime 0: time comes from {}",
                       XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME);
          zero_time_noted_ = true;
        }
        t = xr_now();
      }
      auto begin_info = xr_struct<XrFrameBeginInfo>(XR_TYPE_FRAME_BEGIN_INFO);
      r = xrBeginFrame(session_, &begin_info);
      if (r == XR_ERROR_SESSION_LOST || r == XR_ERROR_INSTANCE_LOST) check(r, "xrBeginFrame");
      if (XR_FAILED(r)) {
        // Headless runtimes without a frame loop: never call xrWaitFrame/xrBeginFrame again
        // (a second xrWaitFrame without xrBeginFrame may block for good).
        spdlog::info(
            "xrBeginFrame refused ({}): headless runtime without a frame loop, "
            "pacing at --rate on the host clock",
            result_name(instance_, r));
        frame_loop_ = false;
        return t;
      }
      auto end_info = xr_struct<XrFrameEndInfo>(XR_TYPE_FRAME_END_INFO);
      end_info.displayTime = frame.predictedDisplayTime > 0 ? frame.predictedDisplayTime : t;
      end_info.environmentBlendMode = blend_mode_;
      end_info.layerCount = 0;  // nothing to show
      end_info.layers = nullptr;
      check(xrEndFrame(session_, &end_info), "xrEndFrame");
      return t;
    }
  }
  sleep_until(next_due, !exit_requested_);
  return xr_now();
}

void ProbeSession::sync_actions() {
  const XrActiveActionSet active{action_set_, XR_NULL_PATH};
  auto info = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
  info.countActiveActionSets = 1;
  info.activeActionSets = &active;
  // XR_SESSION_NOT_FOCUSED is a success: every action then reads inactive.
  check(xrSyncActions(session_, &info), "xrSyncActions");
}

void ProbeSession::update_profile() {
  auto state = xr_struct<XrInteractionProfileState>(XR_TYPE_INTERACTION_PROFILE_STATE);
  check(xrGetCurrentInteractionProfile(session_, hand_, &state), "xrGetCurrentInteractionProfile");
  if (state.interactionProfile == profile_path_ &&
      sample_.profile.has_value() == (profile_path_ != XR_NULL_PATH))
    return;
  profile_path_ = state.interactionProfile;
  if (profile_path_ == XR_NULL_PATH) {
    sample_.profile.reset();
    return;
  }
  char text[XR_MAX_PATH_LENGTH] = {};
  uint32_t n = 0;
  check(xrPathToString(instance_, profile_path_, XR_MAX_PATH_LENGTH, &n, text), "xrPathToString");
  sample_.profile = text;
}

void ProbeSession::take_sample(XrTime t) {
  ProbeSample& s = sample_;
  s.t_ns = t;
  s.t_host_s = host_seconds(t);
  update_profile();

  auto get = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
  get.subactionPath = hand_;
  auto pose = xr_struct<XrActionStatePose>(XR_TYPE_ACTION_STATE_POSE);
  get.action = grip_pose_;
  check(xrGetActionStatePose(session_, &get, &pose), "xrGetActionStatePose(grip_pose)");
  s.active.grip = pose.isActive == XR_TRUE;
  get.action = aim_pose_;
  check(xrGetActionStatePose(session_, &get, &pose), "xrGetActionStatePose(aim_pose)");
  s.active.aim = pose.isActive == XR_TRUE;

  auto read_float = [&](XrAction action, const char* call, bool& active) -> std::optional<float> {
    auto state = xr_struct<XrActionStateFloat>(XR_TYPE_ACTION_STATE_FLOAT);
    get.action = action;
    check(xrGetActionStateFloat(session_, &get, &state), call);
    active = state.isActive == XR_TRUE;
    return active ? std::optional<float>(state.currentState) : std::nullopt;
  };
  auto read_bool = [&](XrAction action, const char* call, bool& active) -> std::optional<bool> {
    auto state = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
    get.action = action;
    check(xrGetActionStateBoolean(session_, &get, &state), call);
    active = state.isActive == XR_TRUE;
    return active ? std::optional<bool>(state.currentState == XR_TRUE) : std::nullopt;
  };
  s.squeeze = read_float(squeeze_value_, "xrGetActionStateFloat(squeeze_value)", s.active.squeeze);
  s.force = read_float(squeeze_force_, "xrGetActionStateFloat(squeeze_force)", s.active.force);
  s.click = read_bool(squeeze_click_, "xrGetActionStateBoolean(squeeze_click)", s.active.click);
  s.select = read_bool(select_click_, "xrGetActionStateBoolean(select_click)", s.active.select);

  auto velocity = xr_struct<XrSpaceVelocity>(XR_TYPE_SPACE_VELOCITY);
  auto grip = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION, &velocity);
  check(xrLocateSpace(grip_space_, base_space_, t, &grip), "xrLocateSpace(grip)");
  s.grip = to_pose(grip);
  s.flags.orientation_valid = (grip.locationFlags & XR_SPACE_LOCATION_ORIENTATION_VALID_BIT) != 0;
  s.flags.orientation_tracked =
      (grip.locationFlags & XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT) != 0;
  s.flags.position_valid = (grip.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT) != 0;
  s.flags.position_tracked = (grip.locationFlags & XR_SPACE_LOCATION_POSITION_TRACKED_BIT) != 0;
  s.linear.reset();
  s.angular.reset();
  if ((velocity.velocityFlags & XR_SPACE_VELOCITY_LINEAR_VALID_BIT) != 0)
    s.linear = to_array(velocity.linearVelocity);
  if ((velocity.velocityFlags & XR_SPACE_VELOCITY_ANGULAR_VALID_BIT) != 0)
    s.angular = to_array(velocity.angularVelocity);

  auto aim = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  check(xrLocateSpace(aim_space_, base_space_, t, &aim), "xrLocateSpace(aim)");
  s.aim = to_pose(aim);

  s.ahead.reset();
  if (options_.ahead_ms > 0.0) {
    ProbeSample::Ahead ahead;
    ahead.t_ns = t + static_cast<XrTime>(std::llround(options_.ahead_ms * 1e6));
    ahead.t_host_s = host_seconds(ahead.t_ns);
    auto later = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
    check(xrLocateSpace(grip_space_, base_space_, ahead.t_ns, &later), "xrLocateSpace(grip, ahead)");
    ahead.grip = to_pose(later);
    s.ahead = ahead;
  }

  writer_.write_sample(s);
}

int ProbeSession::run() noexcept {
  try {
    create_instance();
    create_system();
    create_session();
    create_actions();
    suggest_bindings();
    create_spaces();

    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / options_.rate_hz));
    const auto start = Clock::now();
    const auto deadline = start + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(options_.duration_s));
    auto next_due = start;
    uint64_t lines = 0;
    for (;;) {
      if (poll_events() == Loop::kDone) break;
      auto now = Clock::now();
      const bool finished = interrupted() || (options_.duration_s > 0 && now >= deadline) ||
                            (options_.frames > 0 && lines >= options_.frames);
      if (finished && !exit_requested_) {
        if (!running_) break;
        request_exit();
      }
      if (exit_requested_ && now >= exit_deadline_) {
        if (running_) spdlog::warn("the runtime did not end the session in time; leaving anyway");
        break;
      }
      if (!running_) {
        sleep_until(now + params_.idle_poll, !exit_requested_);
        continue;
      }
      // While stopping, keep the frame loop going (the runtime may need it) but print nothing.
      const XrTime t = frame_step(exit_requested_ ? now + params_.idle_poll : next_due);
      sync_actions();
      now = Clock::now();
      if (!exit_requested_ && now >= next_due) {
        take_sample(t);
        ++lines;
        next_due += period;
        if (next_due < now) next_due = now;  // behind (rate above the frame rate): no bursts
      }
    }
    return exit_on_loss_ ? kExitRuntimeError : kExitOk;
  } catch (const ProbeError& e) {
    spdlog::error("{}", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    spdlog::error("cubexr-probe: {}", e.what());
    return kExitRuntimeError;
  }
}

}  // namespace cubexr::tools::probe

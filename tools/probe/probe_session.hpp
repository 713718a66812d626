// The OpenXR side of cubexr-probe: a headless instance and session with the probe's action set,
// driven through the session states and the frame loop, printing one sample per output period.
//
// Time: each sample is located at the predicted display time of xrWaitFrame. Headless runtimes
// may have no frame clock (predictedDisplayTime 0) or refuse xrBeginFrame; then the time is
// CLOCK_MONOTONIC now converted with XR_KHR_convert_timespec_time, and once xrBeginFrame (or
// xrWaitFrame) has been refused the probe stops the frame loop and paces itself at --rate.
#pragma once

#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
#include <time.h>

#include <chrono>
#include <cstdint>
#include <string>

#include "tools/probe/json_line_writer.hpp"
#include "tools/probe/probe_options.hpp"
#include "tools/probe/probe_sample.hpp"

namespace cubexr::tools::probe {

struct ProbeSessionParams {
  // How long to wait for STOPPING and EXITING after xrRequestExitSession before giving up and
  // destroying the session anyway (a runtime that never answers must not hang the probe).
  std::chrono::milliseconds exit_timeout{2000};
  // Sleep while the session is not running (waiting for READY) or is stopping.
  std::chrono::milliseconds idle_poll{10};
};

class ProbeSession {
 public:
  ProbeSession(const ProbeOptions& options, JsonLineWriter& writer,
               const ProbeSessionParams& params = {});
  ~ProbeSession();
  ProbeSession(const ProbeSession&) = delete;
  ProbeSession& operator=(const ProbeSession&) = delete;

  // Sets everything up, runs until --frames/--duration/a signal/the runtime ends the session,
  // and returns the exit code (exit_codes.hpp). Never throws: failures are logged on stderr.
  int run() noexcept;

 private:
  enum class Loop { kContinue, kDone };

  void create_instance();
  void create_system();
  void create_session();
  void create_actions();
  void suggest_bindings();
  void create_spaces();
  XrAction create_action(const char* name, const char* localized, XrActionType type);
  XrPath to_path(const char* text);

  Loop poll_events();
  Loop on_state(XrSessionState state);
  void request_exit();
  XrTime frame_step(std::chrono::steady_clock::time_point next_due);
  XrTime xr_now();
  double host_seconds(XrTime t);
  void sync_actions();
  void take_sample(XrTime t);
  void update_profile();
  void check(XrResult result, const char* call);

  ProbeOptions options_;
  JsonLineWriter& writer_;
  ProbeSessionParams params_;

  // Exit code of a failure at the current stage: "no runtime" until the system exists.
  int failure_code_;
  XrInstance instance_ = XR_NULL_HANDLE;
  XrSystemId system_ = XR_NULL_SYSTEM_ID;
  XrSession session_ = XR_NULL_HANDLE;
  XrViewConfigurationType view_configuration_ = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
  XrEnvironmentBlendMode blend_mode_ = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
  PFN_xrConvertTimespecTimeToTimeKHR timespec_to_time_ = nullptr;
  PFN_xrConvertTimeToTimespecTimeKHR time_to_timespec_ = nullptr;

  XrPath hand_ = XR_NULL_PATH;
  XrActionSet action_set_ = XR_NULL_HANDLE;
  XrAction grip_pose_ = XR_NULL_HANDLE;
  XrAction aim_pose_ = XR_NULL_HANDLE;
  XrAction squeeze_value_ = XR_NULL_HANDLE;
  XrAction squeeze_force_ = XR_NULL_HANDLE;
  XrAction squeeze_click_ = XR_NULL_HANDLE;
  XrAction select_click_ = XR_NULL_HANDLE;
  XrSpace grip_space_ = XR_NULL_HANDLE;
  XrSpace aim_space_ = XR_NULL_HANDLE;
  XrSpace base_space_ = XR_NULL_HANDLE;

  XrSessionState state_ = XR_SESSION_STATE_UNKNOWN;
  bool running_ = false;
  bool frame_loop_ = true;  // false once the runtime refused xrWaitFrame or xrBeginFrame
  bool zero_time_noted_ = false;
  bool exit_requested_ = false;
  bool exit_on_loss_ = false;  // LOSS_PENDING or instance loss: an error exit
  std::chrono::steady_clock::time_point exit_deadline_{};
  // The last frame time and when it came, to bridge a missing timespec conversion.
  XrTime last_frame_time_ = 0;
  std::chrono::steady_clock::time_point last_frame_steady_{};

  XrPath profile_path_ = XR_NULL_PATH;  // cached, so a sample converts the path only on change
  ProbeSample sample_;                  // reused for every line
};

}  // namespace cubexr::tools::probe

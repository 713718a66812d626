#include "tools/probe/probe_options.hpp"

#include <map>

namespace cubexr::tools::probe {
namespace {

// The output format, in --help, so that whoever reads the lines needs no other document.
constexpr const char* kOutputHelp = R"(Output (stdout, one JSON object per line):
  {"t": XrTime in ns, "t_host_s": t on CLOCK_MONOTONIC in s,
   "profile": current interaction profile of the hand, or null,
   "pose": grip pose in the base space {"p": [x, y, z] m, "q": [w, x, y, z]}, or null,
   "aim": aim pose, same form,
   "flags": {"orientation_valid", "orientation_tracked", "position_valid", "position_tracked"},
   "velocity": {"linear": [vx, vy, vz] m/s or null, "angular": [wx, wy, wz] rad/s or null},
   "squeeze": float or null when inactive, "force": float or null,
   "click": bool or null, "select": bool or null,
   "active": {"grip", "aim", "squeeze", "force", "click", "select"},
   "ahead": with --ahead-ms, {"t": XrTime, "t_host_s": s, "pose": the grip located at t + ahead,
            same form} (absent without it)}
  Quaternions are Hamilton, unit norm, written w, x, y, z (scalar first, unlike XrQuaternionf).
  "p" or "q" alone is null when OpenXR reports it not valid; "pose" is null when neither is.
  Velocities are the grip's, in the base space, as XrSpaceVelocity reports them.
  An interaction-profile change prints {"event": "interaction_profile_changed", "profile": ...}.
  Time: the predicted display time of xrWaitFrame, or, when the runtime reports 0 or refuses
  xrBeginFrame (headless runtimes without a frame loop), CLOCK_MONOTONIC now converted with
  XR_KHR_convert_timespec_time.
Diagnostics go to stderr.
Exit codes: 0 ok, 2 bad usage, 3 no runtime / instance or system failure (the XrResult is
printed), 4 an OpenXR error or session loss later on.)";

// Checked on the text: CLI11 would read "-1" into an unsigned as 2^64 - 1.
const CLI::Validator kPositiveInteger(
    [](std::string& text) -> std::string {
      const bool digits =
          !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
      if (!digits || text.size() > 18 || text.find_first_not_of('0') == std::string::npos)
        return "expected a positive integer, got '" + text + "'";
      return {};
    },
    "POSITIVE");

}  // namespace

void add_probe_options(CLI::App& app, ProbeOptions& options) {
  const std::map<std::string, Hand> hands{{"left", Hand::kLeft}, {"right", Hand::kRight}};
  const std::map<std::string, BaseSpace> spaces{{"STAGE", BaseSpace::kStage},
                                                {"LOCAL", BaseSpace::kLocal}};
  app.add_option("--hand", options.hand, "hand to report: left or right (default right)")
      ->type_name("left|right")
      ->transform(CLI::CheckedTransformer(hands, CLI::ignore_case).description(""));
  app.add_option("--space", options.space,
                 "base reference space: STAGE or LOCAL (default STAGE; LOCAL when the runtime "
                 "has no STAGE)")
      ->type_name("STAGE|LOCAL")
      ->transform(CLI::CheckedTransformer(spaces, CLI::ignore_case).description(""));
  app.add_option("--rate", options.rate_hz, "JSON lines per second (default 10)")
      ->check(CLI::Range(0.001, 1000.0));
  app.add_option("--duration", options.duration_s, "seconds to run (default: until SIGINT/SIGTERM)")
      ->check(CLI::Range(0.001, 1e9));
  app.add_option("--ahead-ms", options.ahead_ms,
                 "also locate the grip this many ms past each sample's time (\"ahead\"), as an "
                 "application predicting its display time")
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--frames", options.frames, "stop after N sample lines (default: no limit)")
      ->check(kPositiveInteger);
  app.add_option("--log-level", options.log_level, "stderr diagnostics level (default info)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.add_flag("--without-cube-layer", options.without_cube_layer,
               "do not set CUBEXR_LAYER_ENABLE=1 (the installed cubexr layer is implicit and "
               "loads only with it; by default the probe sets it when unset)");
  app.footer(kOutputHelp);
}

const char* hand_path(Hand hand) {
  return hand == Hand::kLeft ? "/user/hand/left" : "/user/hand/right";
}

const char* space_name(BaseSpace space) {
  return space == BaseSpace::kStage ? "STAGE" : "LOCAL";
}

}  // namespace cubexr::tools::probe

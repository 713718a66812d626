#include "driver/hooks_factory.hpp"

#include <spdlog/fmt/fmt.h>

#include <exception>
#include <utility>

#include "core/protocol/core_log.hpp"
#include "driver/cube_hooks.hpp"
#include "driver/layer_config.hpp"
#include "driver/layer_log.hpp"
#include "driver/tracker_host.hpp"

namespace cubexr::driver {
namespace {

HooksChoice pass_through(std::string why) {
  return {std::make_unique<PassThroughHooks>(), "passing everything through: " + std::move(why)};
}

}  // namespace

HooksChoice make_layer_hooks(const Activation& activation) noexcept {
  try {
    if (!activation.active()) return pass_through(activation.pass_through_reason);
    const LayerConfig config = load_layer_config(activation.config_path);
    configure_log({config.log_level, config.log_file});
    // The tracker's own messages go to the layer's log, never to the application's spdlog
    // default logger (its stdout, perhaps).
    set_core_log_provider(&layer_log);
    // A camera is opened through OpenCV's FFmpeg, whose messages would go to stderr.
    if (!config.camera_source.empty() && !route_ffmpeg_log()) {
      layer_log().debug("FFmpeg's messages are not routed to this log (no libavutil loaded)");
    }
    CubeHooksParams params;
    params.hand_path = std::string("/user/hand/") + to_string(config.hand);
    params.emulated_profiles = config.emulated_profiles;
    params.registration_space = config.reference_space == RegistrationSpace::kStage
                                    ? XR_REFERENCE_SPACE_TYPE_STAGE
                                    : XR_REFERENCE_SPACE_TYPE_LOCAL;
    params.T_S_C = config.T_S_C;
    params.camera = !config.camera_source.empty();
    params.p_S_without_camera = config.p_S_without_camera;
    params.force_full_scale_n = config.tracker.grip.full_scale_n;
    auto host = std::make_shared<TrackerHost>([config] { return make_tracker(config); });
    HooksChoice choice;
    const Eigen::Vector3d& p = config.p_S_without_camera;
    choice.description =
        "active: configuration '" + activation.config_path + "', " + params.hand_path +
        ", camera " +
        (config.camera_source.empty()
             ? fmt::format("none (the IMU's orientation, at ({}, {}, {}) in {})", p.x(), p.y(),
                           p.z(), to_string(config.reference_space))
             : "'" + config.camera_source + "'");
    choice.hooks = std::make_unique<CubeHooks>(std::move(params), std::move(host));
    return choice;
  } catch (const std::exception& e) {
    // The user's file is not used (a ConfigError names its file, key and expectation): a
    // warning, shown at any log level short of error; the instance's line repeats it at info.
    layer_log().warn("configuration not used: {}", e.what());
    return pass_through(e.what());
  } catch (...) {
    layer_log().warn("configuration not used: it could not be read");
    return pass_through("the configuration could not be read");
  }
}

}  // namespace cubexr::driver

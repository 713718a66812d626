// What a command needs to run cubexr-probe through the cubexr layer on a cube of its own
// (`cubexr demo`, `cubexr puzzletime --input openxr`): the layer's configuration for that cube
// and camera (docs/configuration.md), written to a file, and the probe's environment — the
// runtime, the configuration, the layer enabled and, for this build's layer, the loader's other
// search folders pointed at an empty one so that an installed copy stays out of the chain.
#pragma once

#include <json/value.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>

#include "tools/probe/probe_process.hpp"

namespace cubexr::tools::probe {

struct LayerConfigParams {
  std::string device;           // device.id: an id or HOST:PORT
  std::string camera;           // camera.source; empty: no camera
  std::string intrinsics_path;  // camera.intrinsics (made absolute), with a camera
  std::string cube_path;        // cube_model (made absolute); empty: the layer's default
  // registration.T_S_C in STAGE; nullopt: the layer's default registration.
  std::optional<Eigen::Isometry3d> T_S_C;
  std::string hand = "right";
  double full_scale_n = 40.0;  // force.full_scale_n: the grip force read as squeeze 1
  // The squeeze click's thresholds in newtons (force.press_threshold / release_threshold as
  // fractions of the full scale); nullopt: the layer's defaults.
  std::optional<double> click_press_n, click_release_n;
  // false for a simulated cube: a calibration file of this machine's real cube does not apply.
  bool load_device_calibration = true;
  std::string log_file;  // log.file; empty: the layer's default
};
Json::Value layer_config(const LayerConfigParams& params);

// {"p": [x, y, z], "q": [w, x, y, z]}, as the configuration writes poses.
Json::Value pose_json(const Eigen::Isometry3d& T);

// Indented, 12 significant digits. Throws std::runtime_error naming the path.
void write_json_file(const std::filesystem::path& path, const Json::Value& value);

// The probe's environment: XR_RUNTIME_JSON, CUBEXR_CONFIG (when config_path is not empty), the
// layer enabled; with layer_data_dir, only that layer (XDG_DATA_HOME) and `empty_dir` for the
// loader's other folders (created here; std::runtime_error when it cannot be).
ProbeProcess::Env layer_probe_env(const std::string& runtime_manifest,
                                  const std::string& config_path, const std::string& layer_data_dir,
                                  const std::filesystem::path& empty_dir);

}  // namespace cubexr::tools::probe

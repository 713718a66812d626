// The layer's configuration file (issue 6, item 3): which device, which camera and how it is
// registered in the XR space, the cube model, the hand, the emulated interaction profiles, the
// grip force scale, a few tracker parameters and the log. docs/configuration.md documents every
// key; manifest/config-default.json holds every key at its default.
//
// Where the file is looked for is layer_activation.hpp's business; this only reads it. The result
// is plain C++ / Eigen / core types (no OpenXR), so that the tracker side and the tests need no
// OpenXR headers.
//
// Reading is strict (CONVENTIONS.md): every key is optional, but an unknown key (a typo, with the
// closest known key as a hint), a wrong type, a value out of range or an unknown enumeration text
// is a ConfigError naming the file, the key path and what was expected:
//   "/home/u/.config/cubexr/config.json: registration.T_S_C.q: expected a unit quaternion
//    [w, x, y, z] (norm within 0.001 of 1), got norm 1.2"
// Relative paths in the file (camera.intrinsics, cube_model, log.file, a camera.source that is a
// file or folder) are resolved against the folder of the configuration file; "~/" is $HOME.
#pragma once

#include <json/value.h>

#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/protocol/device_client.hpp"
#include "core/tracker/tracker_types.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::driver {

enum class Hand { kLeft, kRight };
// "left", "right".
const char* to_string(Hand hand);

// The OpenXR reference space the camera is registered in (CONVENTIONS.md frame S).
enum class RegistrationSpace { kStage, kLocal };
// "STAGE", "LOCAL".
const char* to_string(RegistrationSpace space);

// The standard interaction profiles the layer can answer from the cube (emulated_profiles):
//   /interaction_profiles/khr/simple_controller
//   /interaction_profiles/valve/index_controller
//   /interaction_profiles/oculus/touch_controller
// The cube's own profile (/interaction_profiles/cubexr/instrumented_cube) is always offered and
// is not in this list.
const std::vector<std::string>& supported_emulated_profiles();

// The default camera registration: a camera in front of the user, 1.0 m up at (0, 1.0, -1.0) in
// S, looking back along +z at the stage origin (where the user stands, facing -z), as a webcam on
// a monitor or a console camera on a TV: R_S_C = diag(-1, -1, 1), q_S_C = (w 0, x 0, y 0, z 1).
// A cube held half-way, 0.5 m in front of the camera, is then at (0, 1.0, -0.5): in front of
// the user at chest height, moving the way the hand moves.
Eigen::Isometry3d default_T_S_C();

// Without a camera the cube's position is not measured: the layer places it at a fixed point of
// S, by default (0, 1.0, -0.5), half a metre in front of a user standing at the stage origin, at
// the height of a hand held in front of the chest; the same point at which the default
// registration puts a cube held half-way to its camera.
Eigen::Vector3d default_p_S_without_camera();

// Positions in the configuration (T_S_C.p, position_without_camera) are within this of S's
// origin, per axis: a room-scale space is a few metres; 100 m catches a misplaced exponent.
inline constexpr double kMaxConfiguredPositionM = 100.0;

struct LayerConfig {
  // The file read ("" when built in memory without a name).
  std::string source_path;

  // device: which cube and where discovery looks (device.id -> device.device,
  // device.discovery -> device.targets). Everything else keeps DeviceClientParams' defaults.
  protocol::DeviceClientParams device;

  // camera.source: a vision::open_frame_source spec; empty = no camera (orientation only).
  std::string camera_source;
  // camera.width, height, fps, latency_s, exposure_ms, gain; the rest keeps CameraOptions' defaults.
  vision::CameraOptions camera_options;
  // camera.intrinsics, loaded (set whenever the key names a file; required with a camera).
  std::string intrinsics_path;  // absolute; "" = none
  std::optional<vision::CameraIntrinsics> intrinsics;

  // cube_model, loaded; CubeModel::default_model() when the key is "" or absent.
  std::string cube_model_path;  // absolute; "" = the built-in default
  vision::CubeModel cube = vision::CubeModel::default_model();

  // registration: the camera's pose in the reference space.
  RegistrationSpace reference_space = RegistrationSpace::kStage;
  Eigen::Isometry3d T_S_C = default_T_S_C();
  // registration.position_without_camera: where the cube is placed in S when there is no camera
  // (camera.source ""), its orientation being the IMU's alone.
  Eigen::Vector3d p_S_without_camera = default_p_S_without_camera();

  Hand hand = Hand::kRight;
  // Each one of supported_emulated_profiles(), without repetition; empty = the cube's own
  // profile only.
  std::vector<std::string> emulated_profiles = supported_emulated_profiles();

  // force.* -> tracker.grip; tracker.* -> the fields of the same names. Everything else keeps
  // TrackerParams' defaults.
  tracker::TrackerParams tracker;

  // log.level: an spdlog level name (trace, debug, info, warn, error, critical, off).
  std::string log_level = "info";
  // log.file: absolute path; "" = stderr.
  std::string log_file;
};

// Every message is "<file>: <key path>: expected <what>, got <what was there>" (or, for an
// unknown key, the key path with the closest known key as a hint and the keys allowed there).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& key, const std::string& message);

  const std::string& file() const { return file_; }
  // The key path ("registration.T_S_C.q", "device.discovery.extra[1]"); "" for the whole file.
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  std::string key_;
};

// Parses a configuration already read as JSON. `source_name` names it in the messages and
// anchors relative paths (its folder; the working directory when it has none). Loads the
// intrinsics and cube model files the configuration names. Throws ConfigError.
LayerConfig parse_layer_config(const Json::Value& root, const std::string& source_name);

// Reads and parses a file. Comments (// and /* */) are allowed; a duplicate key, text after the
// top-level object or malformed JSON is a ConfigError carrying jsoncpp's message (line, column).
// An unreadable file is a ConfigError too.
LayerConfig load_layer_config(const std::string& path);

// The configuration as a file would hold it, every key present, paths absolute: a snapshot for
// logs and recorded sessions; parse_layer_config of it gives the same configuration back.
Json::Value layer_config_to_json(const LayerConfig& config);

}  // namespace cubexr::driver

// The layer's configuration file (driver/layer_config.hpp): the documented default, a full
// round trip, relative paths, and every error naming the file, the key and the expectation.
#include "driver/layer_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <json/reader.h>
#include <json/writer.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "core/protocol/endpoint.hpp"
#include "tests/support/scoped_env.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::driver {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

const std::string kManifestDir = CUBEXR_MANIFEST_DIR;
const std::string kDefaultConfig = kManifestDir + "/config-default.json";
const std::string kDefaultIntrinsics = kManifestDir + "/camera-default.yaml";
const std::string kDefaultCube = kManifestDir + "/cube-default.json";
const std::string kSource = "/etc/cubexr-test/config.json";  // name of in-memory configurations

Json::Value parse_json(const std::string& text) {
  Json::CharReaderBuilder builder;
  std::unique_ptr<Json::CharReader> reader(builder.newCharReader());
  Json::Value root;
  std::string errors;
  EXPECT_TRUE(reader->parse(text.data(), text.data() + text.size(), &root, &errors)) << errors;
  return root;
}

LayerConfig parse_text(const std::string& text) { return parse_layer_config(parse_json(text), kSource); }

void write_file(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

void write_json(const std::string& path, const Json::Value& value) {
  Json::StreamWriterBuilder builder;
  write_file(path, Json::writeString(builder, value));
}

// Two JSON trees with the same keys and values, numbers compared as numbers (0 and 0.0 agree).
void expect_same_json(const Json::Value& a, const Json::Value& b, const std::string& path = "") {
  const bool a_number = a.isNumeric() && !a.isBool();
  const bool b_number = b.isNumeric() && !b.isBool();
  if (a_number || b_number) {
    ASSERT_TRUE(a_number && b_number) << path;
    EXPECT_NEAR(a.asDouble(), b.asDouble(), 1e-12) << path;
    return;
  }
  ASSERT_EQ(a.type(), b.type()) << path;
  if (a.isObject()) {
    EXPECT_EQ(a.getMemberNames(), b.getMemberNames()) << path;
    for (const std::string& key : a.getMemberNames()) {
      if (b.isMember(key)) expect_same_json(a[key], b[key], path + "." + key);
    }
  } else if (a.isArray()) {
    ASSERT_EQ(a.size(), b.size()) << path;
    for (Json::ArrayIndex i = 0; i < a.size(); ++i) {
      expect_same_json(a[i], b[i], path + "[" + std::to_string(i) + "]");
    }
  } else {
    EXPECT_EQ(a, b) << path;
  }
}

void expect_same_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  EXPECT_TRUE(a.isApprox(b, 1e-12)) << a.matrix() << "\nvs\n" << b.matrix();
}

using cubexr::test::EnvVar;

// ---- defaults ------------------------------------------------------------------------------

TEST(LayerConfigDefault, BuiltInDefaults) {
  const LayerConfig c;
  EXPECT_EQ(c.device.device, "");
  EXPECT_TRUE(c.device.targets.interface_broadcasts);
  EXPECT_TRUE(c.device.targets.limited_broadcast);
  EXPECT_TRUE(c.device.targets.loopback_ports);
  EXPECT_EQ(c.device.targets.device_port, wire::kDefaultDevicePort);
  EXPECT_TRUE(c.device.targets.extra.empty());
  EXPECT_EQ(c.camera_source, "");
  EXPECT_FALSE(c.intrinsics.has_value());
  EXPECT_EQ(c.cube_model_path, "");
  EXPECT_EQ(c.reference_space, RegistrationSpace::kStage);
  // Without a camera: half a metre in front of the stage origin, 1 m up (docs/configuration.md).
  EXPECT_TRUE(c.p_S_without_camera.isApprox(Eigen::Vector3d(0, 1.0, -0.5)));
  // A camera 1 m in front of the stage origin at 1 m height, looking back at it (+z of S):
  // its optical axis is +z of S, its x (right in the image) is -x of S, its y (down) is -y.
  EXPECT_TRUE(c.T_S_C.translation().isApprox(Eigen::Vector3d(0, 1.0, -1.0)));
  EXPECT_TRUE((c.T_S_C.rotation() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE((c.T_S_C.rotation() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitY()));
  // A cube 0.5 m in front of the camera is in front of the user at the origin (-z), 1 m up.
  EXPECT_TRUE((c.T_S_C * Eigen::Vector3d(0, 0, 0.5)).isApprox(Eigen::Vector3d(0, 1.0, -0.5)));
  EXPECT_EQ(c.hand, Hand::kRight);
  EXPECT_EQ(c.emulated_profiles, supported_emulated_profiles());
  EXPECT_EQ(c.tracker.grip.full_scale_n, 20.0);
  EXPECT_EQ(c.tracker.fusion_mode, "eskf");
  EXPECT_EQ(c.log_level, "info");
  EXPECT_EQ(c.log_file, "");
}

TEST(LayerConfigDefault, SupportedProfiles) {
  EXPECT_THAT(supported_emulated_profiles(),
              ::testing::ElementsAre("/interaction_profiles/khr/simple_controller",
                                     "/interaction_profiles/valve/index_controller",
                                     "/interaction_profiles/oculus/touch_controller"));
}

TEST(LayerConfigDefault, ManifestFileEqualsBuiltInDefaults) {
  const LayerConfig loaded = load_layer_config(kDefaultConfig);
  const LayerConfig built_in;
  EXPECT_EQ(loaded.source_path, kDefaultConfig);
  expect_same_json(layer_config_to_json(loaded), layer_config_to_json(built_in));
  expect_same_pose(loaded.T_S_C, built_in.T_S_C);
  expect_same_json(vision::cube_model_to_json(loaded.cube),
                   vision::cube_model_to_json(vision::CubeModel::default_model()));
  // Every key is in the file, at its default value (the documented default is complete).
  std::ifstream in(kDefaultConfig);
  Json::Value file;
  in >> file;
  expect_same_json(file, layer_config_to_json(built_in));
}

TEST(LayerConfigDefault, EmptyObjectIsTheDefault) {
  const LayerConfig c = parse_text("{}");
  expect_same_json(layer_config_to_json(c), layer_config_to_json(LayerConfig{}));
  const LayerConfig empty_sections = parse_text(
      R"({"device": {"discovery": {}}, "camera": {}, "registration": {}, "force": {},
          "tracker": {}, "log": {}})");
  expect_same_json(layer_config_to_json(empty_sections), layer_config_to_json(LayerConfig{}));
}

// ---- every value ---------------------------------------------------------------------------

TEST(LayerConfigRoundTrip, EveryKeyRead) {
  const testing::TempDir dir("layer_config");
  vision::save_intrinsics(dir.file("cam.yaml"), vision::CameraIntrinsics::ideal(640, 480, 500.0));
  vision::CubeModel cube = vision::CubeModel::default_model();
  cube.name = "big";
  cube.edge_m = 0.08;
  cube.marker_size_m = 0.05;
  write_json(dir.file("cube.json"), vision::cube_model_to_json(cube));

  const double s = std::sqrt(0.5);
  write_file(dir.file("config.json"), R"({
    // comments are allowed
    "device": { "id": "a4cf12f0e1d2",
                "discovery": { "interface_broadcasts": false, "limited_broadcast": false,
                               "loopback_ports": false, "device_port": 40000,
                               "extra": ["10.0.0.7:51730", "192.168.1.255"] } },
    "camera": { "source": "http://127.0.0.1:8090/stream.mjpg", "intrinsics": "cam.yaml",
                "width": 640, "height": 480.0, "fps": 60, "latency_s": 0.02,
                "exposure_ms": 2.5, "gain": 96 },
    "cube_model": "cube.json",
    "registration": { "reference_space": "LOCAL",
                      "T_S_C": { "p": [0.1, 1.2, -0.8], "q": [0.70710678118, 0.70710678118, 0, 0] },
                      "position_without_camera": [-0.2, -0.4, -0.3] },
    "hand": "left",
    "emulated_profiles": ["/interaction_profiles/oculus/touch_controller"],
    "force": { "full_scale_n": 35.5, "press_threshold": 0.7, "release_threshold": 0.3 },
    "tracker": { "fusion_mode": "seed", "tracking_timeout_s": 0.3, "inertial_limit_s": 1.5,
                 "predict_horizon_s": 0.05, "load_device_calibration": false },
    "log": { "level": "debug", "file": "layer.log" }
  })");
  const LayerConfig c = load_layer_config(dir.file("config.json"));

  EXPECT_EQ(c.device.device, "a4cf12f0e1d2");
  EXPECT_FALSE(c.device.targets.interface_broadcasts);
  EXPECT_FALSE(c.device.targets.limited_broadcast);
  EXPECT_FALSE(c.device.targets.loopback_ports);
  EXPECT_EQ(c.device.targets.device_port, 40000);
  ASSERT_EQ(c.device.targets.extra.size(), 2u);
  EXPECT_EQ(protocol::to_string(c.device.targets.extra[0]), "10.0.0.7:51730");
  // Without a port: the configured device port.
  EXPECT_EQ(protocol::to_string(c.device.targets.extra[1]), "192.168.1.255:40000");

  EXPECT_EQ(c.camera_source, "http://127.0.0.1:8090/stream.mjpg");
  EXPECT_EQ(c.camera_options.width, 640);
  EXPECT_EQ(c.camera_options.height, 480);
  EXPECT_EQ(c.camera_options.fps, 60.0);
  EXPECT_EQ(c.camera_options.latency_s, 0.02);
  EXPECT_EQ(c.camera_options.exposure_ms, 2.5);
  EXPECT_EQ(c.camera_options.gain, 96.0);
  EXPECT_EQ(c.intrinsics_path, dir.file("cam.yaml"));
  ASSERT_TRUE(c.intrinsics.has_value());
  EXPECT_EQ(c.intrinsics->width, 640);
  EXPECT_EQ(c.intrinsics->fx(), 500.0);

  EXPECT_EQ(c.cube_model_path, dir.file("cube.json"));
  EXPECT_EQ(c.cube.name, "big");
  EXPECT_EQ(c.cube.edge_m, 0.08);

  EXPECT_EQ(c.reference_space, RegistrationSpace::kLocal);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(s, s, 0, 0).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.1, 1.2, -0.8);
  EXPECT_TRUE(c.T_S_C.isApprox(T, 1e-9));
  EXPECT_TRUE(c.p_S_without_camera.isApprox(Eigen::Vector3d(-0.2, -0.4, -0.3)));

  EXPECT_EQ(c.hand, Hand::kLeft);
  EXPECT_THAT(c.emulated_profiles,
              ::testing::ElementsAre("/interaction_profiles/oculus/touch_controller"));
  EXPECT_EQ(c.tracker.grip.full_scale_n, 35.5);
  EXPECT_EQ(c.tracker.grip.press_threshold, 0.7);
  EXPECT_EQ(c.tracker.grip.release_threshold, 0.3);
  EXPECT_EQ(c.tracker.fusion_mode, "seed");
  EXPECT_EQ(c.tracker.tracking_timeout_s, 0.3);
  EXPECT_EQ(c.tracker.inertial_limit_s, 1.5);
  EXPECT_EQ(c.tracker.predict_horizon_s, 0.05);
  EXPECT_FALSE(c.tracker.load_device_calibration);
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(c.log_file, dir.file("layer.log"));

  // The snapshot reads back as the same configuration (paths absolute by then), from anywhere.
  const Json::Value snapshot = layer_config_to_json(c);
  const LayerConfig again = parse_layer_config(snapshot, "/elsewhere/config.json");
  expect_same_json(layer_config_to_json(again), snapshot);
  EXPECT_TRUE(again.T_S_C.isApprox(c.T_S_C, 1e-12));
  EXPECT_EQ(again.cube.edge_m, 0.08);
  ASSERT_TRUE(again.intrinsics.has_value());
  EXPECT_EQ(again.intrinsics->fx(), 500.0);
}

TEST(LayerConfigRoundTrip, EmptyProfileListMeansCubeProfileOnly) {
  EXPECT_TRUE(parse_text(R"({"emulated_profiles": []})").emulated_profiles.empty());
}

TEST(LayerConfigRoundTrip, NearlyUnitQuaternionIsNormalised) {
  const LayerConfig c =
      parse_text(R"({"registration": {"T_S_C": {"p": [0, 0, 0], "q": [1.0008, 0, 0, 0]}}})");
  EXPECT_TRUE(c.T_S_C.isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  EXPECT_NEAR(Eigen::Quaterniond(c.T_S_C.rotation()).norm(), 1.0, 1e-12);
}

// ---- paths ---------------------------------------------------------------------------------

TEST(LayerConfigPaths, RelativeToTheFilesFolder) {
  const testing::TempDir dir("layer_config");
  const std::string folder = dir.file("conf");
  std::filesystem::create_directories(folder + "/calib");
  std::filesystem::create_directories(folder + "/frames");
  std::filesystem::copy_file(kDefaultIntrinsics, folder + "/calib/cam.yaml");
  std::filesystem::copy_file(kDefaultCube, dir.file("cube.json"));
  write_file(folder + "/config.json", R"({
    "camera": { "source": "frames", "intrinsics": "calib/cam.yaml" },
    "cube_model": "../cube.json",
    "log": { "file": "./logs/layer.log" } })");

  // Read from another working directory: the file's folder counts, not the process's.
  struct WorkingDirectory {
    std::filesystem::path saved = std::filesystem::current_path();
    explicit WorkingDirectory(const std::filesystem::path& p) { std::filesystem::current_path(p); }
    ~WorkingDirectory() { std::filesystem::current_path(saved); }
  };
  LayerConfig c;
  {
    const WorkingDirectory in_dir(dir.path());
    c = load_layer_config("conf/config.json");
  }

  EXPECT_EQ(c.camera_source, folder + "/frames");
  EXPECT_EQ(c.intrinsics_path, folder + "/calib/cam.yaml");
  EXPECT_EQ(c.intrinsics->width, 1280);
  EXPECT_EQ(c.cube_model_path, dir.file("cube.json"));
  EXPECT_EQ(c.log_file, folder + "/logs/layer.log");
}

TEST(LayerConfigPaths, AbsoluteHomeAndDeviceSpecsKept) {
  const testing::TempDir dir("layer_config");
  std::filesystem::copy_file(kDefaultIntrinsics, dir.file("cam.yaml"));
  const EnvVar home("HOME", dir.path().c_str());
  EXPECT_EQ(parse_text(R"({"camera": {"source": "/dev/video2", "intrinsics": "~/cam.yaml"}})")
                .intrinsics_path,
            dir.file("cam.yaml"));
  const std::string intrinsics = R"(", "intrinsics": ")" + kDefaultIntrinsics + R"("}})";
  for (const std::string source : {"/dev/video2", "0", "12", "http://127.0.0.1:8090/stream.mjpg",
                                   "rtsp://10.0.0.3/live"}) {
    const LayerConfig c = parse_text(R"({"camera": {"source": ")" + source + intrinsics);
    EXPECT_EQ(c.camera_source, source);
    EXPECT_EQ(c.intrinsics_path, kDefaultIntrinsics);
  }
  EXPECT_EQ(parse_text(R"({"log": {"file": "/var/log/cubexr.log"}})").log_file,
            "/var/log/cubexr.log");
  // A video file next to the configuration.
  EXPECT_EQ(parse_text(R"({"camera": {"source": "take1.mkv)" + intrinsics).camera_source,
            "/etc/cubexr-test/take1.mkv");
}

// ---- errors --------------------------------------------------------------------------------

struct ErrorCase {
  const char* name;
  std::string json;
  std::string key;
  std::vector<std::string> fragments;  // each in what()
};

void PrintTo(const ErrorCase& c, std::ostream* os) { *os << c.name; }

class LayerConfigError : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(LayerConfigError, NamesFileKeyAndExpectation) {
  const ErrorCase& c = GetParam();
  try {
    parse_text(c.json);
    FAIL() << "no error for " << c.json;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), kSource);
    EXPECT_EQ(e.key(), c.key) << what;
    EXPECT_THAT(what, HasSubstr(kSource + ": " + c.key + ": ")) << what;
    for (const std::string& f : c.fragments) EXPECT_THAT(what, HasSubstr(f));
  }
}

const std::string kIntrinsicsKey = R"("intrinsics": ")" + kDefaultIntrinsics + R"(")";

INSTANTIATE_TEST_SUITE_P(
    LayerConfig, LayerConfigError,
    ::testing::Values(
        // unknown keys, with the closest known one
        ErrorCase{"TopLevelTypo", R"({"camra": {}})", "camra",
                  {"unknown key; did you mean 'camera'?", "expected one of: device, camera"}},
        ErrorCase{"NestedTypo", R"({"camera": {"sorce": ""}})", "camera.sorce",
                  {"did you mean 'source'?"}},
        ErrorCase{"DeepTypo", R"({"device": {"discovery": {"devce_port": 1}}})",
                  "device.discovery.devce_port", {"did you mean 'device_port'?"}},
        ErrorCase{"CaseTypo", R"({"registration": {"t_s_c": {}}})", "registration.t_s_c",
                  {"did you mean 'T_S_C'?"}},
        ErrorCase{"UnknownNoHint", R"({"zzzzzzzzzz": 1})", "zzzzzzzzzz",
                  {"unknown key (expected one of: device, camera, cube_model, registration, "
                   "hand, emulated_profiles, force, tracker, log)"}},
        // wrong types
        ErrorCase{"TopLevelNotObject", "[1, 2]", "(top level)",
                  {"expected an object", "got an array of 2 elements"}},
        ErrorCase{"SectionNotObject", R"({"camera": "/dev/video0"})", "camera",
                  {"expected an object", "got the string \"/dev/video0\""}},
        ErrorCase{"IdNotString", R"({"device": {"id": 12}})", "device.id",
                  {"expected a string", "got the number 12"}},
        ErrorCase{"BoolNotBool", R"({"device": {"discovery": {"loopback_ports": 1}}})",
                  "device.discovery.loopback_ports", {"expected true or false, got the number 1"}},
        ErrorCase{"NumberIsBool", R"({"camera": {"fps": true}})", "camera.fps",
                  {"expected a number of frames per second in [0, 1000], got true"}},
        ErrorCase{"NumberIsString", R"({"force": {"full_scale_n": "20"}})", "force.full_scale_n",
                  {"got the string \"20\""}},
        ErrorCase{"WidthNotInteger", R"({"camera": {"width": 640.5}})", "camera.width",
                  {"expected an integer number of pixels", "got the number 640.5"}},
        ErrorCase{"HandNotString", R"({"hand": 1})", "hand",
                  {"expected one of \"left\" or \"right\", got the number 1"}},
        ErrorCase{"ProfilesNotArray",
                  R"({"emulated_profiles": "/interaction_profiles/khr/simple_controller"})",
                  "emulated_profiles", {"expected an array of interaction profiles"}},
        // unknown enumeration texts: the allowed values, and the closest
        ErrorCase{"HandTypo", R"({"hand": "rigth"})", "hand",
                  {"expected one of \"left\" or \"right\"", "(did you mean \"right\"?)"}},
        ErrorCase{"SpaceCase", R"({"registration": {"reference_space": "stage"}})",
                  "registration.reference_space",
                  {"one of \"STAGE\" or \"LOCAL\"", "did you mean \"STAGE\"?"}},
        ErrorCase{"SpaceUnknown", R"({"registration": {"reference_space": "VIEW"}})",
                  "registration.reference_space", {"got the string \"VIEW\""}},
        ErrorCase{"ProfileUnknown",
                  R"({"emulated_profiles": ["/interaction_profiles/khr/simple_controller",
                                            "/interaction_profiles/htc/vive_controller"]})",
                  "emulated_profiles[1]",
                  {"/interaction_profiles/valve/index_controller",
                   "got the string \"/interaction_profiles/htc/vive_controller\""}},
        ErrorCase{"ProfileTwice",
                  R"({"emulated_profiles": ["/interaction_profiles/khr/simple_controller",
                                            "/interaction_profiles/khr/simple_controller"]})",
                  "emulated_profiles[1]", {"a profile not listed before", "again"}},
        ErrorCase{"FusionMode", R"({"tracker": {"fusion_mode": "kalman"}})", "tracker.fusion_mode",
                  {"\"eskf\" or \"seed\""}},
        ErrorCase{"LogLevel", R"({"log": {"level": "warning"}})", "log.level",
                  {"\"trace\", \"debug\", \"info\", \"warn\", \"error\", \"critical\" or \"off\"",
                   "did you mean \"warn\"?"}},
        // out of range
        ErrorCase{"FullScaleZero", R"({"force": {"full_scale_n": 0}})", "force.full_scale_n",
                  {"expected a number of newtons in (0, 1000], got the number 0"}},
        ErrorCase{"FullScaleNegative", R"({"force": {"full_scale_n": -5}})", "force.full_scale_n",
                  {"got the number -5"}},
        ErrorCase{"ReleaseAbovePress", R"({"force": {"press_threshold": 0.5, "release_threshold": 0.5}})",
                  "force.release_threshold",
                  {"expected a squeeze value below force.press_threshold (0.5), got 0.5"}},
        ErrorCase{"PressOne", R"({"force": {"press_threshold": 1}})", "force.press_threshold",
                  {"below 1"}},
        ErrorCase{"PortRange", R"({"device": {"discovery": {"device_port": 70000}}})",
                  "device.discovery.device_port", {"in [1, 65535]", "got the number 70000"}},
        ErrorCase{"LatencyNegative", R"({"camera": {"latency_s": -0.01}})", "camera.latency_s",
                  {"seconds in [0, 1]"}},
        ErrorCase{"ExposureZero", R"({"camera": {"exposure_ms": 0}})", "camera.exposure_ms",
                  {"expected -1 (automatic) or a manual exposure of 0.05 to 1000 ms, got 0"}},
        ErrorCase{"ExposureTooLong", R"({"camera": {"exposure_ms": 5000}})", "camera.exposure_ms",
                  {"milliseconds (-1: automatic) in [-1, 1000]"}},
        ErrorCase{"GainText", R"({"camera": {"gain": "high"}})", "camera.gain",
                  {"the camera's gain units (-1: as it is)"}},
        ErrorCase{"TrackingTimeoutZero", R"({"tracker": {"tracking_timeout_s": 0}})",
                  "tracker.tracking_timeout_s", {"(0, 10]"}},
        ErrorCase{"InertialBelowTracking",
                  R"({"tracker": {"tracking_timeout_s": 0.5, "inertial_limit_s": 0.2}})",
                  "tracker.inertial_limit_s", {"at least tracker.tracking_timeout_s (0.5 s), got 0.2"}},
        // the registration's pose
        ErrorCase{"QuaternionNotUnit",
                  R"({"registration": {"T_S_C": {"p": [0, 1, 0], "q": [1, 1, 0, 0]}}})",
                  "registration.T_S_C.q",
                  {"expected a unit quaternion [w, x, y, z] (norm within 0.001 of 1), got norm "
                   "1.414213562"}},
        ErrorCase{"QuaternionZero",
                  R"({"registration": {"T_S_C": {"p": [0, 1, 0], "q": [0, 0, 0, 0]}}})",
                  "registration.T_S_C.q", {"got norm 0"}},
        ErrorCase{"QuaternionLength",
                  R"({"registration": {"T_S_C": {"p": [0, 1, 0], "q": [1, 0, 0]}}})",
                  "registration.T_S_C.q",
                  {"expected an array of 4 numbers [w, x, y, z], got an array of 3 elements"}},
        ErrorCase{"QuaternionElement",
                  R"({"registration": {"T_S_C": {"p": [0, 1, 0], "q": [1, 0, "0", 0]}}})",
                  "registration.T_S_C.q[2]", {"expected a number", "got the string \"0\""}},
        ErrorCase{"PositionMissing", R"({"registration": {"T_S_C": {"q": [1, 0, 0, 0]}}})",
                  "registration.T_S_C.p", {"got nothing (the key is missing)"}},
        ErrorCase{"PoseTypo",
                  R"({"registration": {"T_S_C": {"p": [0, 1, 0], "quat": [1, 0, 0, 0]}}})",
                  "registration.T_S_C.quat", {"unknown key", "expected one of: p, q"}},
        // discovery targets
        ErrorCase{"ExtraName", R"({"device": {"discovery": {"extra": ["cube.local"]}}})",
                  "device.discovery.extra[0]",
                  {"expected an IPv4 address", "got the string \"cube.local\""}},
        ErrorCase{"ExtraPort", R"({"device": {"discovery": {"extra": ["10.0.0.7", "10.0.0.8:0"]}}})",
                  "device.discovery.extra[1]", {"the port must be a number in 1..65535"}},
        ErrorCase{"ExtraNotArray", R"({"device": {"discovery": {"extra": "10.0.0.7"}}})",
                  "device.discovery.extra", {"expected an array of addresses"}},
        // the device: checked here, not when the tracker starts (issue 19)
        ErrorCase{"IdElevenDigits", R"({"device": {"id": "a4cf12f0e1d"}})", "device.id",
                  {"expected a device id of 12 hex digits", "got the string \"a4cf12f0e1d\"",
                   "this has 11"}},
        ErrorCase{"IdThirteenDigits", R"({"device": {"id": "a4:cf:12:f0:e1:d2:3"}})", "device.id",
                  {"this has 13"}},
        ErrorCase{"IdNotAHost", R"({"device": {"id": "my cube"}})", "device.id",
                  {"an endpoint \"host[:port]\"", "'my cube' is not a host name"}},
        ErrorCase{"IdBadAddress", R"({"device": {"id": "10.0.0.256"}})", "device.id",
                  {"'10.0.0.256' is not an IPv4 address"}},
        ErrorCase{"IdBadPort", R"({"device": {"id": "cube.local:70000"}})", "device.id",
                  {"the port '70000' is not a number in 1..65535"}},
        ErrorCase{"IdEmptyPort", R"({"device": {"id": "cube.local:"}})", "device.id",
                  {"the port '' is not a number in 1..65535"}},
        ErrorCase{"IdHexWithPort", R"({"device": {"id": "cafe:51730"}})", "device.id",
                  {"hex-only text is a device id, which has 12 hex digits; this has 9"}},
        // absurd numbers: each with the accepted range
        ErrorCase{"CameraPositionAbsurd",
                  R"({"registration": {"T_S_C": {"p": [1e300, 1, 0], "q": [1, 0, 0, 0]}}})",
                  "registration.T_S_C.p[0]",
                  {"expected a number of metres in [-100, 100] (a position in the reference "
                   "space), got the number 1e+300"}},
        ErrorCase{"PositionWithoutCameraAbsurd",
                  R"({"registration": {"position_without_camera": [0, -250, 0]}})",
                  "registration.position_without_camera[1]",
                  {"in [-100, 100]", "got the number -250"}},
        ErrorCase{"PositionWithoutCameraShort",
                  R"({"registration": {"position_without_camera": [0, 1]}})",
                  "registration.position_without_camera",
                  {"expected an array of 3 numbers [x, y, z] in metres"}},
        ErrorCase{"QuaternionHuge",
                  R"({"registration": {"T_S_C": {"p": [0, 1, 0], "q": [1e300, 1e300, 0, 0]}}})",
                  "registration.T_S_C.q", {"norm within 0.001 of 1", "got norm inf"}},
        // the camera and the files it names
        ErrorCase{"CameraWithoutIntrinsics", R"({"camera": {"source": "/dev/video0"}})",
                  "camera.intrinsics",
                  {"expected the path of the camera's intrinsics (OpenCV YAML) since camera.source "
                   "is set, got nothing"}},
        ErrorCase{"IntrinsicsMissingFile",
                  R"({"camera": {"source": "0", "intrinsics": "/nonexistent/cam.yaml"}})",
                  "camera.intrinsics",
                  {"cannot load the camera intrinsics: ", "/nonexistent/cam.yaml"}},
        ErrorCase{"WidthNotTheCalibrated",
                  R"({"camera": {"source": "0", "width": 640, )" + kIntrinsicsKey + "}}",
                  "camera.width", {"expected 0 or the intrinsics' image_width 1280", "got 640"}},
        ErrorCase{"HeightNotTheCalibrated",
                  R"({"camera": {"source": "0", "height": 480, )" + kIntrinsicsKey + "}}",
                  "camera.height", {"image_height 720", "got 480"}},
        ErrorCase{"CubeModelMissingFile", R"({"cube_model": "/nonexistent/cube.json"})",
                  "cube_model", {"cannot load the cube model: /nonexistent/cube.json"}},
        ErrorCase{"CubeModelNotFile", R"({"cube_model": ["cube.json"]})", "cube_model",
                  {"expected a string", "got an array of 1 element"}}),
    [](const ::testing::TestParamInfo<ErrorCase>& param_info) { return std::string(param_info.param.name); });

// A hint only for a likely typo: profiles share long prefixes and suffixes, which do not make
// another vendor's controller a misspelling of a supported one.
TEST(LayerConfigHint, OnlyForLikelyTypos) {
  const auto message = [](const std::string& json) {
    try {
      parse_text(json);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message(R"({"emulated_profiles": ["/interaction_profiles/htc/vive_controller"]})"),
              Not(HasSubstr("did you mean")));
  EXPECT_THAT(message(R"({"emulated_profiles": ["/interaction_profiles/valve/index_controler"]})"),
              HasSubstr("did you mean \"/interaction_profiles/valve/index_controller\"?"));
  EXPECT_THAT(message(R"({"tracker": {"fusion_mod": "eskf"}})"),
              HasSubstr("did you mean 'fusion_mode'?"));
  EXPECT_THAT(message(R"({"log": {"levle": "info"}})"), HasSubstr("did you mean 'level'?"));
  EXPECT_THAT(message(R"({"logging": {}})"), HasSubstr("did you mean 'log'?"));
  EXPECT_THAT(message(R"({"calibration": {}})"), Not(HasSubstr("did you mean")));
}

TEST(LayerConfigFile, LoaderMessageOfABadCubeModelIsKept) {
  const testing::TempDir dir("layer_config");
  Json::Value cube = vision::cube_model_to_json(vision::CubeModel::default_model());
  cube["edge_m"] = -1;
  write_json(dir.file("cube.json"), cube);
  write_file(dir.file("config.json"), R"({"cube_model": "cube.json"})");
  try {
    load_layer_config(dir.file("config.json"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "cube_model");
    EXPECT_THAT(e.what(), HasSubstr(dir.file("config.json") + ": cube_model: cannot load the "
                                    "cube model: " + dir.file("cube.json") + ": key 'edge_m'"));
  }
}

TEST(LayerConfigFile, MissingFile) {
  try {
    load_layer_config("/nonexistent/cubexr/config.json");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/cubexr/config.json");
    EXPECT_EQ(e.key(), "");
    EXPECT_STREQ(e.what(), "/nonexistent/cubexr/config.json: no configuration file there");
  }
}

// Malformed files: jsoncpp's message (with the line) on one line, after the file's name.
TEST(LayerConfigFile, NotJson) {
  const testing::TempDir dir("layer_config");
  const struct {
    const char* text;
    const char* fragment;
  } cases[] = {
      {"{\n  \"hand\": \"left\"\n  \"log\": {}\n}", "Line 3, Column 3: Missing ','"},
      {"{\"hand\": \"left\", \"hand\": \"right\"}", "Duplicate key"},  // the second would win
      {"{\"hand\": \"left\"} {\"hand\": \"right\"}", "Extra non-whitespace"},
      {"", "Line 1"},
  };
  for (const auto& c : cases) {
    write_file(dir.file("config.json"), c.text);
    try {
      load_layer_config(dir.file("config.json"));
      ADD_FAILURE() << "no error for " << c.text;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_THAT(what, HasSubstr(dir.file("config.json") + ": not valid JSON: ")) << what;
      EXPECT_THAT(what, HasSubstr(c.fragment)) << what;
      EXPECT_THAT(what, Not(HasSubstr("\n"))) << what;
    }
  }
}

TEST(LayerConfigFile, CommentsAllowed) {
  const testing::TempDir dir("layer_config");
  write_file(dir.file("config.json"),
             "// my cube\n{\n  \"hand\": \"left\" /* for now */\n}\n// end\n");
  EXPECT_EQ(load_layer_config(dir.file("config.json")).hand, Hand::kLeft);
}

}  // namespace
}  // namespace cubexr::driver

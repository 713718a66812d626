// The fixture of the end-to-end tests: a temporary home (HOME, XDG_DATA_HOME, XDG_CONFIG_HOME;
// never the real one) with the cubexr layer installed by `installer/install.sh --user`, the
// loader's other search folders (XDG_DATA_DIRS, XDG_CONFIG_DIRS, XR_API_LAYER_PATH) at an empty
// folder so nothing installed on the machine is in the chain, XR_RUNTIME_JSON at the headless
// test runtime; the layer's configuration writer; the probe runner. A failed test prints the
// layer's log.
#pragma once

#include <gtest/gtest.h>
#include <json/value.h>

#include <Eigen/Geometry>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tests/support/isolated_xr_home.hpp"
#include "tests/support/scoped_env.hpp"
#include "tests/support/shell.hpp"
#include "tests/support/text_file.hpp"
#include "tools/probe/probe_process.hpp"
#include "tools/sim_rig/sim_rig.hpp"

namespace cubexr::e2e {

inline constexpr const char* kCubeProfile = "/interaction_profiles/cubexr/instrumented_cube";
inline constexpr const char* kSimpleProfile = "/interaction_profiles/khr/simple_controller";

using cubexr::test::read_text;
using cubexr::test::run_shell;
using cubexr::test::sh_quote;
using cubexr::test::ShellResult;
using cubexr::test::write_text;
using cubexr::tools::probe::ProbeProcess;
using cubexr::tools::probe::ProbeResult;
using cubexr::tools::probe::ProbeRow;

// {"p": [x, y, z], "q": [w, x, y, z]} <-> Isometry3d.
inline constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The layer's default registration (docs/configuration.md): 1 m up, 1 m in front, looking back.
Eigen::Isometry3d default_T_S_C();

Json::Value pose_to_json(const Eigen::Isometry3d& T);
Eigen::Isometry3d pose_from_json(const Json::Value& v);

// Position (m) and angle (rad) of a probe row against an expected pose.
struct PoseError {
  double position_m = 0.0;
  double angle_rad = 0.0;
};
PoseError pose_error(const ProbeRow& row, const Eigen::Isometry3d& expected);
int64_t to_ns(double t_host_s);
// A file of the source tree ("manifest/cube-default.json"), as an absolute path.
std::string source_file(const char* relative);
// The simulated camera's profile (sim/camera_profile.hpp) of every end-to-end test, the demo's
// included: "ideal" (the clean render the bounds were set on), unless CUBEXR_E2E_CAMERA_PROFILE
// names another (e.g. webcam), to try the driver on a realistic camera.
std::string e2e_camera_profile();

class DriverE2eTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;

  // The simulated cube for this test, with the camera intrinsics and cube model the layer is
  // configured with.
  tools::SimRigParams sim_params(bool camera) const;
  // Writes $XDG_CONFIG_HOME/cubexr/config.json for `sim` with the camera registered at T_S_C.
  void write_config(const tools::SimRig& sim, const Eigen::Isometry3d& T_S_C);
  Json::Value read_config() const;
  void write_config_json(const Json::Value& config);

  // cubexr-probe with `args`, `env` on top of the fixture's environment.
  std::unique_ptr<ProbeProcess> start_probe(const std::vector<std::string>& args,
                                            const ProbeProcess::Env& env = {});
  ProbeResult run_probe(const std::vector<std::string>& args, const ProbeProcess::Env& env = {},
                        std::chrono::milliseconds timeout = std::chrono::seconds(40));

  std::filesystem::path config_path() const {
    return home_->config_home() / "cubexr" / "config.json";
  }
  std::filesystem::path layer_log() const { return root() / "layer.log"; }
  const std::filesystem::path& root() const { return home_->root(); }
  test::ScopedEnv& env() { return home_->env(); }

  std::unique_ptr<test::IsolatedXrHome> home_;
  std::string intrinsics_path_;
  int probe_runs_ = 0;
};

}  // namespace cubexr::e2e

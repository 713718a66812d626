#include "tests/e2e/e2e_fixture.hpp"

#include <json/reader.h>
#include <json/writer.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace cubexr::e2e {

namespace fs = std::filesystem;

Eigen::Isometry3d default_T_S_C() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(0, 0, 0, 1).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, 1.0, -1.0);
  return T;
}

Json::Value pose_to_json(const Eigen::Isometry3d& T) {
  Json::Value v(Json::objectValue);
  Eigen::Quaterniond q(T.rotation());
  q.normalize();
  for (int i = 0; i < 3; ++i) v["p"].append(T.translation()(i));
  for (double c : {q.w(), q.x(), q.y(), q.z()}) v["q"].append(c);
  return v;
}

Eigen::Isometry3d pose_from_json(const Json::Value& v) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Json::Value& p = v["p"];
  const Json::Value& q = v["q"];
  T.translation() = Eigen::Vector3d(p[0].asDouble(), p[1].asDouble(), p[2].asDouble());
  T.linear() =
      Eigen::Quaterniond(q[0].asDouble(), q[1].asDouble(), q[2].asDouble(), q[3].asDouble())
          .normalized()
          .toRotationMatrix();
  return T;
}

PoseError pose_error(const ProbeRow& row, const Eigen::Isometry3d& expected) {
  PoseError e;
  const Eigen::Vector3d p(row.p[0], row.p[1], row.p[2]);
  e.position_m = (p - expected.translation()).norm();
  const Eigen::Quaterniond q(row.q_wxyz[0], row.q_wxyz[1], row.q_wxyz[2], row.q_wxyz[3]);
  e.angle_rad =
      Eigen::AngleAxisd(Eigen::Quaterniond(expected.rotation()).inverse() * q.normalized()).angle();
  return e;
}

int64_t to_ns(double t_host_s) {
  return std::llround(t_host_s * 1e9);
}

std::string source_file(const char* relative) {
  // A path join, not std::string + literal: GCC 12's -Warray-bounds misfires on the latter at
  // -O2 here (a false positive, an error under -Werror).
  return (fs::path(CUBEXR_E2E_SOURCE_DIR) / relative).string();
}

void DriverE2eTest::SetUp() {
  home_ = std::make_unique<test::IsolatedXrHome>("cubexr-e2e", CUBEXR_E2E_RUNTIME_MANIFEST);
  // 640x360 (the record/replay test's camera): a quarter of the default's pixels to render,
  // encode, decode and search, so that the pipeline keeps up on a loaded or sanitized machine.
  intrinsics_path_ = source_file("manifest/camera-640x360.yaml");
  // What the layer logs before it has read its configuration.
  env().set("CUBEXR_LOG_FILE", layer_log().string());

  const ShellResult installed =
      run_shell("cd " + sh_quote(root().string()) + " && " + sh_quote(CUBEXR_E2E_INSTALL_SCRIPT) +
                " --user --build-dir " + sh_quote(CUBEXR_E2E_BUILD_DIR));
  ASSERT_EQ(installed.status, 0) << installed.output;
  ASSERT_TRUE(fs::exists(home_->data_home() / "openxr/1/api_layers/implicit.d" /
                         "XR_APILAYER_CUBEXR_instrumented_cube.json"))
      << installed.output;
}

void DriverE2eTest::TearDown() {
  if (HasFailure()) {
    std::cerr << "--- layer log " << layer_log() << "\n" << read_text(layer_log()) << "\n";
    std::cerr << "--- configuration " << config_path() << "\n" << read_text(config_path()) << "\n";
  }
  home_.reset();
}

tools::SimRigParams DriverE2eTest::sim_params(bool camera) const {
  tools::SimRigParams p;
  p.camera = camera;
  p.name = "cubexr-e2e-sim";
  p.camera_params.intrinsics_path = intrinsics_path_;
  p.camera_params.cube_path = source_file("manifest/cube-default.json");
  p.camera_params.camera_profile = e2e_camera_profile();
  return p;
}

std::string e2e_camera_profile() {
  const char* chosen = std::getenv("CUBEXR_E2E_CAMERA_PROFILE");
  return chosen != nullptr && *chosen != '\0' ? std::string(chosen) : std::string("ideal");
}

void DriverE2eTest::write_config(const tools::SimRig& sim, const Eigen::Isometry3d& T_S_C) {
  Json::Value c(Json::objectValue);
  c["device"]["id"] = sim.endpoint();
  if (!sim.camera_url().empty()) {
    c["camera"]["source"] = sim.camera_url();
    c["camera"]["intrinsics"] = intrinsics_path_;
  }
  c["cube_model"] = source_file("manifest/cube-default.json");
  c["registration"]["reference_space"] = "STAGE";
  c["registration"]["T_S_C"] = pose_to_json(T_S_C);
  c["hand"] = "right";
  c["force"]["full_scale_n"] = 20.0;
  // A device calibration file in the temporary home would be someone else's cube.
  c["tracker"]["load_device_calibration"] = false;
  c["log"]["level"] = "debug";
  c["log"]["file"] = layer_log().string();
  write_config_json(c);
}

Json::Value DriverE2eTest::read_config() const {
  Json::CharReaderBuilder builder;
  Json::Value value;
  std::string errors;
  std::istringstream in(read_text(config_path()));
  EXPECT_TRUE(Json::parseFromStream(builder, in, &value, &errors)) << errors;
  return value;
}

void DriverE2eTest::write_config_json(const Json::Value& config) {
  Json::StreamWriterBuilder writer;
  writer["indentation"] = "  ";
  writer["precision"] = 15;
  write_text(config_path(), Json::writeString(writer, config) + "\n");
}

std::unique_ptr<ProbeProcess> DriverE2eTest::start_probe(const std::vector<std::string>& args,
                                                         const ProbeProcess::Env& env) {
  const fs::path dir = root() / ("probe" + std::to_string(probe_runs_++));
  fs::create_directories(dir);
  return std::make_unique<ProbeProcess>(CUBEXR_E2E_PROBE, args, env, dir.string());
}

ProbeResult DriverE2eTest::run_probe(const std::vector<std::string>& args,
                                     const ProbeProcess::Env& env,
                                     std::chrono::milliseconds timeout) {
  return start_probe(args, env)->wait(timeout);
}

}  // namespace cubexr::e2e

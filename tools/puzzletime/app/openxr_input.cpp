#include "tools/puzzletime/app/openxr_input.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>

#include "tools/probe/layer_run.hpp"

namespace cubexr::puzzletime {
namespace {

namespace fs = std::filesystem;
constexpr const char* kCubeProfile = "/interaction_profiles/cubexr/instrumented_cube";

}  // namespace

OpenXrInput::OpenXrInput(OpenXrInputParams params)
    : params_(std::move(params)), click_(params_.click) {
  const fs::path dir = fs::absolute(params_.work_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  std::string config_path;
  if (params_.config) {
    config_path = (dir / "config.json").string();
    tools::probe::write_json_file(config_path, *params_.config);
  }
  // Only this build's layer: the loader's other search folders point at an empty one.
  const tools::probe::ProbeProcess::Env env = tools::probe::layer_probe_env(
      params_.runtime_manifest, config_path, params_.layer_data_dir, dir / "empty");
  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", params_.rate_hz);
  probe_ = std::make_unique<tools::probe::ProbeProcess>(
      params_.probe,
      // No --duration: it runs until the interrupt in the destructor.
      std::vector<std::string>{"--rate", rate, "--space", "STAGE", "--hand", "right"}, env,
      dir.string());
  if (!probe_->started()) throw std::runtime_error("cannot start " + params_.probe);
}

OpenXrInput::~OpenXrInput() {
  if (!probe_) return;
  if (running_) probe_->interrupt();
  probe_->wait(std::chrono::seconds(5));
}

void OpenXrInput::poll(double t0_s, std::vector<CubeInput>& fresh) {
  if (!running_) return;
  fresh_.rows.clear();
  fresh_.events.clear();
  fresh_.bad_lines.clear();
  running_ = probe_->poll(fresh_);
  if (!running_) {
    const tools::probe::ProbeResult all = probe_->wait(std::chrono::seconds(2));
    failure_ = "the OpenXR application (cubexr-probe) exited with " +
               std::to_string(all.exit_code) + ": " + all.err.substr(0, 400);
  }
  for (const tools::probe::ProbeRow& row : fresh_.rows) {
    last_ = row;
    have_row_ = true;
    const bool cube = row.profile && *row.profile == kCubeProfile;
    CubeInput in;
    in.t_s = std::max(last_t_s_, row.t_host_s - t0_s);
    last_t_s_ = in.t_s;
    if (cube && row.has_q) {
      in.q_ref_B = Eigen::Quaterniond(row.q_wxyz[0], row.q_wxyz[1], row.q_wxyz[2], row.q_wxyz[3])
                       .normalized();
    }
    position_seen_ = position_seen_ || (cube && row.position_valid);
    in.orientation_valid =
        cube && row.has_q && row.orientation_valid && (!params_.require_position || position_seen_);
    in.grip_force_n = cube && row.squeeze ? *row.squeeze * params_.full_scale_n : 0.0;
    const bool detected = click_.update(in.grip_force_n);
    in.grip_click = cube && (row.click ? *row.click : detected);
    fresh.push_back(in);
  }
}

std::string OpenXrInput::status() const {
  if (!running_) return "the OpenXR application has exited";
  if (!have_row_) return "OpenXR: starting the application (cubexr-probe)";
  if (!last_.profile || *last_.profile != kCubeProfile) {
    return "OpenXR: waiting for the cube's interaction profile";
  }
  if (!last_.orientation_valid) return "OpenXR: the cube's grip pose is not valid";
  if (params_.require_position && !position_seen_) {
    return "OpenXR: cube connected: show it to the camera, held still";
  }
  char s[96];
  std::snprintf(s, sizeof s, "OpenXR: cube %s, squeeze %.2f",
                last_.position_tracked ? "tracked" : "orientation only",
                last_.squeeze ? *last_.squeeze : 0.0);
  return s;
}

bool OpenXrInput::ok() const {
  return running_ && have_row_ && last_.profile && *last_.profile == kCubeProfile &&
         last_.orientation_valid && (!params_.require_position || position_seen_);
}

std::string OpenXrInput::describe() const {
  return "OpenXR actions (cubexr-probe through the loader and the cubexr layer)";
}

}  // namespace cubexr::puzzletime

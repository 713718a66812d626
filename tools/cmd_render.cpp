// `cubexr render`: renders the cube model at each pose of a CSV file (tools/cmd_render.hpp).
// Every row is checked before anything is rendered, so a malformed file writes no images.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/pose_file.hpp"

namespace cubexr::tools {
namespace {

struct RenderOptions {
  std::string intrinsics_path;
  std::string cube_path;
  std::string poses_path;
  std::string out_dir;
  int supersample = 4;
  double noise_grey = 2.0;
  double blur_px = 0.0;
  double gamma = 2.2;
  uint64_t seed = 1;
};

void run_render(const RenderOptions& o) {
  vision::CameraIntrinsics intrinsics;
  vision::CubeModel model;
  try {
    intrinsics = vision::load_intrinsics(o.intrinsics_path);
  } catch (const std::exception& e) {
    fail(std::string("--intrinsics: ") + e.what());
  }
  try {
    model = vision::load_cube_model(o.cube_path);
  } catch (const std::exception& e) {
    fail(std::string("--cube: ") + e.what());
  }
  std::vector<PoseFileRow> rows;
  try {
    rows = read_pose_file(o.poses_path, {.png_only = true});
  } catch (const std::runtime_error& e) {
    fail(e.what());
  }
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) fail("--out " + o.out_dir + ": cannot create the directory (" + ec.message() + ")");

  std::unique_ptr<sim::CubeRenderer> made;
  try {
    made = std::make_unique<sim::CubeRenderer>(model, intrinsics);
  } catch (const std::exception& e) {
    fail("cannot render with --cube " + o.cube_path + " and --intrinsics " + o.intrinsics_path +
         ": " + e.what());
  }
  const sim::CubeRenderer& renderer = *made;
  sim::RenderParams params;
  params.supersample = o.supersample;
  params.read_noise = o.noise_grey / 255.0;
  params.blur_px = o.blur_px;
  params.gamma = o.gamma;
  for (size_t i = 0; i < rows.size(); ++i) {
    params.seed = o.seed + i;  // independent noise per image, reproducible
    const std::string path = (std::filesystem::path(o.out_dir) / rows[i].image).string();
    cv::Mat image;
    try {
      image = renderer.render(rows[i].T_C_B, params);
    } catch (const std::exception& e) {  // cv::Exception or memory, e.g. for huge intrinsics
      fail("cannot render " + path + " (" + std::to_string(intrinsics.width) + "x" +
           std::to_string(intrinsics.height) + " from " + o.intrinsics_path + "): " + e.what());
    }
    bool ok = false;
    try {
      ok = cv::imwrite(path, image);
    } catch (const cv::Exception& e) {
      fail("cannot write " + path + ": " + e.msg);
    }
    if (!ok) fail("cannot write " + path);
  }
  std::cout << "wrote " << rows.size() << " image" << (rows.size() == 1 ? "" : "s") << " to "
            << o.out_dir << "\n";
}

}  // namespace

void register_render(CLI::App& app) {
  auto options = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render ground-truth frames of the cube at the poses of a CSV file");
  cmd->add_option("--intrinsics", options->intrinsics_path, "Camera intrinsics (OpenCV YAML)")
      ->required();
  cmd->add_option("--cube", options->cube_path, "Cube model (JSON)")->required();
  cmd->add_option("--poses", options->poses_path, "CSV: image,px,py,pz,qw,qx,qy,qz (T_C_B, metres)")
      ->required();
  cmd->add_option("--out", options->out_dir, "Directory for the PNG images")->required();
  cmd->add_option("--supersample", options->supersample, "Samples per pixel per axis")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  cmd->add_option("--noise", options->noise_grey,
                  "Read noise std in grey levels of the linear signal (before the tone curve)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->add_option("--blur", options->blur_px, "Gaussian optical blur sigma, pixels")
      ->check(CLI::Range(0.0, 20.0))
      ->capture_default_str();
  cmd->add_option("--gamma", options->gamma, "Tone curve: out = 255 * linear^(1/gamma)")
      ->check(CLI::Range(0.1, 10.0))
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Noise seed (image i uses seed + i)")
      ->capture_default_str();
  cmd->callback(command_callback("render", [options] { run_render(*options); }));
}

}  // namespace cubexr::tools

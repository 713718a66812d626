// cubexr view [--camera DEV|FILE|URL|DIR] [--intrinsics CAM.yaml] [--cube MODEL.json]
//             [--frames N] [--snapshot FILE.png] [--no-window]
// A window with the camera image, the detected markers and the cube's edges and axes drawn over
// it; the previous pose seeds the tracking mode. q or Esc quits.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/detection_overlay.hpp"
#include "core/vision/frame_source.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"
#include "tools/vision_inputs.hpp"

#ifndef CUBEXR_MANIFEST_DIR
#define CUBEXR_MANIFEST_DIR "manifest"
#endif

namespace cubexr::tools {
namespace {

constexpr int kExitNoFrames = 1;
constexpr int kExitDeviceMissing = 2;
constexpr int kExitBadInput = 4;

struct ViewOptions {
  std::string camera = "/dev/video0";
  std::string intrinsics_path = std::string(CUBEXR_MANIFEST_DIR) + "/camera-default.yaml";
  std::string cube_path = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";
  long frames = 0;
  std::string snapshot;
  bool no_window = false;
  double gamma = 2.2;
};

[[noreturn]] void fail(int code, const std::string& message) {
  std::cerr << "cubexr view: " << message << "\n";
  throw CLI::RuntimeError(code);
}

void run_view(const ViewOptions& o) {
  const VisionInputs inputs =
      load_vision_inputs("view", o.intrinsics_path, o.cube_path, kExitBadInput);
  const vision::CameraIntrinsics& intrinsics = inputs.intrinsics;
  const vision::CubeModel& cube = inputs.cube;
  const bool window = !o.no_window;
  if (window && !display_available()) {
    fail(kExitBadInput, "no display (DISPLAY is not set): use --no-window with --snapshot FILE");
  }
  std::unique_ptr<vision::FrameSource> source;
  try {
    source = vision::open_frame_source(o.camera);
  } catch (const std::exception& e) {
    fail(kExitDeviceMissing, e.what());
  }
  vision::CubeDetectorParams params;
  params.markers.gamma = o.gamma;
  vision::CubeDetector detector(cube, intrinsics, params);

  install_interrupt_handler();
  vision::Frame frame;
  std::optional<Eigen::Isometry3d> previous;
  cv::Mat shown;
  long n = 0, with_pose = 0;
  while (!interrupted() && (o.frames <= 0 || n < o.frames)) {
    if (!source->read(frame)) break;
    ++n;
    const vision::CubeDetection& d = detector.detect(frame.image, previous);
    previous = d.pose.ok ? std::optional<Eigen::Isometry3d>(d.pose.T_C_B()) : std::nullopt;
    with_pose += d.pose.ok ? 1 : 0;
    shown = vision::draw_detection(frame.image, d, cube, intrinsics,
                                   source->describe() + " #" + std::to_string(frame.index));
    if (window) {
      cv::imshow("cubexr view", shown);
      const int key = cv::waitKey(1);
      if (key == 'q' || key == 27) break;
    }
  }
  if (n == 0)
    fail(kExitNoFrames, source->describe() + ": no frames" +
                            (source->error().empty() ? "" : " (" + source->error() + ")"));
  std::printf("%s: %ld frames, %ld with the cube's pose\n", source->describe().c_str(), n,
              with_pose);
  if (!o.snapshot.empty() && !cv::imwrite(o.snapshot, shown)) {
    fail(kExitBadInput, "cannot write --snapshot " + o.snapshot);
  }
}

}  // namespace

void register_view(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Show a camera with the detected markers and the cube's pose drawn over it");
  cmd->add_option("--camera", o->camera, "V4L2 device, video file, image folder or http/rtsp URL")
      ->capture_default_str();
  cmd->add_option("--intrinsics", o->intrinsics_path, "Camera intrinsics (OpenCV YAML)")
      ->capture_default_str();
  cmd->add_option("--cube", o->cube_path, "Cube model (JSON)")->capture_default_str();
  cmd->add_option("--frames", o->frames, "Stop after N frames (0: until the end or q)");
  cmd->add_option("--snapshot", o->snapshot, "Write the last shown frame (PNG) on exit");
  cmd->add_flag("--no-window", o->no_window, "Do not open a window (with --snapshot)");
  cmd->add_option("--gamma", o->gamma, "The camera's display gamma (1: linear)")
      ->check(CLI::Range(0.2, 5.0))
      ->capture_default_str();
  cmd->callback([o] { run_view(*o); });
}

}  // namespace cubexr::tools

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
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"
#include "tools/vision_inputs.hpp"

#ifndef CUBEXR_MANIFEST_DIR
#define CUBEXR_MANIFEST_DIR "manifest"
#endif

namespace cubexr::tools {
namespace {

constexpr int kExitDeviceMissing = 2;

struct ViewOptions {
  std::string camera = "/dev/video0";
  std::string intrinsics_path = std::string(CUBEXR_MANIFEST_DIR) + "/camera-default.yaml";
  std::string cube_path = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";
  long frames = 0;
  std::string snapshot;
  bool no_window = false;
  double gamma = 2.2;
};

// "folder:shots (3 images) shot_002.png", "v4l2:/dev/video0 ... #41": which frame failed.
std::string frame_name(const vision::FrameSource& source, const vision::Frame& frame) {
  return source.describe() + " " +
         (frame.name.empty() ? "#" + std::to_string(frame.index) : frame.name);
}

void write_snapshot(const std::string& path, const cv::Mat& image) {
  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    fail(kExitBadInput, "cannot write --snapshot " + path + " (" + e.err + ")");
  }
  if (!written) fail(kExitBadInput, "cannot write --snapshot " + path);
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
  const std::unique_ptr<vision::CubeDetector> detector =
      make_cube_detector("view", inputs, o.cube_path, params, kExitBadInput);

  install_interrupt_handler();
  vision::Frame frame;
  std::optional<Eigen::Isometry3d> previous;
  cv::Mat shown;
  long n = 0, with_pose = 0;
  while (!interrupted() && (o.frames <= 0 || n < o.frames)) {
    if (!source->read(frame)) break;
    ++n;
    try {
      const vision::CubeDetection& d = detector->detect(frame.image, previous);
      previous = d.pose.ok ? std::optional<Eigen::Isometry3d>(d.pose.T_C_B()) : std::nullopt;
      with_pose += d.pose.ok ? 1 : 0;
      shown = vision::draw_detection(frame.image, d, cube, intrinsics,
                                     source->describe() + " #" + std::to_string(frame.index));
    } catch (const std::exception& e) {
      // A frame OpenCV refuses (another size or format than the camera's) ends the view.
      fail(kExitBadInput, frame_name(*source, frame) + ": cannot use the frame (" + e.what() + ")");
    }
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
  if (!o.snapshot.empty()) write_snapshot(o.snapshot, shown);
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
  cmd->callback(command_callback("view", [o] { run_view(*o); }));
}

}  // namespace cubexr::tools

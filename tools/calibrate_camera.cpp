#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/vision/camera_calibration.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/frame_source.hpp"
#include "core/vision/image_folder_source.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
namespace {

struct CalibrateCameraOptions {
  std::string camera;
  std::string images;
  std::string board = "chessboard";
  int cols = 9, rows = 6;
  double square_m = 0.025;
  double marker_m = 0.018;
  std::string dictionary = "DICT_4X4_50";
  std::string out;
  int views = 20;  // live: stop after this many accepted views
  int width = 0, height = 0;
  double fps = 0;
  double timeout_s = 180;  // live: give up after this long
  bool k3 = false;
};

void progress(const vision::CameraCalibrator& calibrator, int target_views) {
  std::fprintf(stderr, "\rviews %d/%d  coverage %3.0f%%  tilt directions %d/4   ",
               calibrator.view_count(), target_views, 100.0 * calibrator.coverage(),
               static_cast<int>(calibrator.tilt_diversity() * 4.0 + 0.5));
  std::fflush(stderr);
}

// OpenCV throws on a frame it cannot take (a huge image, another format): the error names it.
vision::BoardDetection detect_board(vision::CameraCalibrator& calibrator,
                                    const vision::Frame& frame, const std::string& frame_name) {
  try {
    return calibrator.detect(frame.image);
  } catch (const std::exception& e) {
    fail(4, frame_name + ": cannot search the image for the board (" + e.what() + ")");
  }
}

// Live: keep the frames that add coverage until enough views or the timeout.
void collect_live(const CalibrateCameraOptions& o, vision::CameraCalibrator& calibrator) {
  vision::CameraOptions camera;
  camera.width = o.width;
  camera.height = o.height;
  camera.fps = o.fps;
  std::unique_ptr<vision::FrameSource> source;
  try {
    source = vision::open_frame_source(o.camera, camera);
  } catch (const std::exception& e) {
    fail(4, e.what());
  }
  std::cerr << "calibrating from " << source->describe()
            << "; move the board over the whole image, tilted\n";
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(o.timeout_s);
  vision::Frame frame;
  progress(calibrator, o.views);
  while (calibrator.view_count() < o.views && std::chrono::steady_clock::now() < deadline) {
    if (!source->read(frame)) {
      if (!source->error().empty()) std::cerr << "\n" << source->error() << "\n";
      break;
    }
    const vision::BoardDetection detection =
        detect_board(calibrator, frame, source->describe() + " #" + std::to_string(frame.index));
    if (detection.found && calibrator.adds_coverage(detection)) {
      calibrator.add_view(detection);
      progress(calibrator, o.views);
    }
  }
  std::cerr << "\n";
}

void collect_images(const CalibrateCameraOptions& o, vision::CameraCalibrator& calibrator) {
  std::unique_ptr<vision::ImageFolderSource> source;
  try {
    source = std::make_unique<vision::ImageFolderSource>(o.images);
  } catch (const std::exception& e) {
    fail(4, e.what());
  }
  vision::Frame frame;
  int with_board = 0;
  while (source->read(frame)) {
    const vision::BoardDetection detection =
        detect_board(calibrator, frame, (std::filesystem::path(o.images) / frame.name).string());
    if (detection.found) {
      try {
        calibrator.add_view(detection);
      } catch (const std::invalid_argument& e) {
        fail(4, (std::filesystem::path(o.images) / frame.name).string() + ": " + e.what());
      }
      ++with_board;
    }
    std::cout << frame.name << ": " << (detection.found ? "board found" : "no board") << "\n";
  }
  if (!source->error().empty()) fail(4, source->error());
  std::cout << with_board << " of " << source->size() << " images show the board\n";
}

void run(const CalibrateCameraOptions& o) {
  vision::CameraCalibrationParams params;
  try {
    params.board = vision::parse_board_kind(o.board);
  } catch (const std::exception& e) {
    fail(4, std::string("--board: ") + e.what());
  }
  params.cols = o.cols;
  params.rows = o.rows;
  params.square_m = o.square_m;
  params.marker_m = o.marker_m;
  params.dictionary = o.dictionary;
  params.fix_k3 = !o.k3;
  params.min_views = std::min(params.min_views, std::max(3, o.views));
  std::unique_ptr<vision::CameraCalibrator> calibrator;
  try {
    calibrator = std::make_unique<vision::CameraCalibrator>(params);
  } catch (const std::exception& e) {
    fail(4, e.what());
  }
  if (!o.images.empty()) {
    collect_images(o, *calibrator);
  } else {
    collect_live(o, *calibrator);
  }

  vision::CameraCalibrationResult result;
  try {
    result = calibrator->calibrate();
  } catch (const std::exception& e) {
    fail(1, e.what());
  }
  const vision::CameraIntrinsics& k = result.intrinsics;
  std::printf("views %d, coverage %.0f%%, tilt directions %d/4\n", result.views,
              100.0 * result.coverage, static_cast<int>(result.tilt_diversity * 4.0 + 0.5));
  std::printf("RMS reprojection error %.3f px\n", result.rms_px);
  std::printf("fx %.2f fy %.2f cx %.2f cy %.2f (%dx%d)\n", k.fx(), k.fy(), k.cx(), k.cy(), k.width,
              k.height);
  std::printf("distortion k1 %.5f k2 %.5f p1 %.5f p2 %.5f k3 %.5f\n", k.distortion[0],
              k.distortion[1], k.distortion[2], k.distortion[3], k.distortion[4]);
  std::vector<size_t> order(result.per_view_rms_px.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return result.per_view_rms_px[a] > result.per_view_rms_px[b];
  });
  std::printf("worst views:");
  for (size_t i = 0; i < std::min<size_t>(3, order.size()); ++i) {
    std::printf(" #%zu %.3f px", order[i], result.per_view_rms_px[order[i]]);
  }
  std::printf("\n");
  if (result.coverage < 0.6 || result.tilt_diversity < 0.5) {
    std::cerr
        << "warning: low coverage or few tilted views; the intrinsics may be poorly determined\n";
  }
  try {
    vision::save_intrinsics(o.out, k, result.rms_px);
  } catch (const std::exception& e) {
    fail(4, e.what());
  }
  std::printf("saved %s\n", o.out.c_str());
}

}  // namespace

void register_calibrate_camera(CLI::App& calibrate) {
  auto o = std::make_shared<CalibrateCameraOptions>();
  CLI::App* cmd = calibrate.add_subcommand(
      "camera", "Calibrate camera intrinsics from a chessboard or ChArUco board");
  auto* camera =
      cmd->add_option("--camera", o->camera, "Live source: /dev/videoN, N, a URL or a video file");
  auto* images = cmd->add_option("--images", o->images, "Folder of board images (all are used)");
  camera->excludes(images);
  images->excludes(camera);
  cmd->add_option("--board", o->board, "Board kind")
      ->check(CLI::IsMember({"chessboard", "charuco"}))
      ->capture_default_str();
  cmd->add_option("--cols", o->cols, "Squares across the board")
      ->check(CLI::Range(3, 100))
      ->capture_default_str();
  cmd->add_option("--rows", o->rows, "Squares down the board")
      ->check(CLI::Range(3, 100))
      ->capture_default_str();
  cmd->add_option("--square-m", o->square_m, "Square side, metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--marker-m", o->marker_m, "ChArUco marker side, metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--dictionary", o->dictionary, "ChArUco marker dictionary (OpenCV name)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output intrinsics (OpenCV FileStorage YAML)")->required();
  cmd->add_option("--views", o->views,
                  "Live: views to collect (below 8 it also lowers the minimum needed)")
      ->check(CLI::Range(3, 1000))
      ->capture_default_str();
  cmd->add_option("--width", o->width, "Live: requested frame width")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--height", o->height, "Live: requested frame height")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--fps", o->fps, "Live: requested frame rate")->check(CLI::NonNegativeNumber);
  cmd->add_option("--timeout", o->timeout_s, "Live: stop collecting after this many seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--k3", o->k3, "Also estimate k3 (fixed at 0 by default)");
  cmd->callback(command_callback("calibrate camera", [o] {
    if (o->camera.empty() && o->images.empty()) fail(4, "give --camera DEV or --images DIR");
    run(*o);
  }));
}

}  // namespace cubexr::tools

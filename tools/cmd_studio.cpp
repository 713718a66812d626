// cubexr studio [--simulate MOTION [--seed N] [--grip NAME] | --device ID [--camera SPEC
//               --intrinsics CAM.yaml]] [--mode marker|imu|fused|grip] [--record-dir DIR]
//               [--seconds S] [--screenshot FILE.png]
// The motion-tracking studio (seed §4.2.1, Figs. 4.7-4.8): a desktop window that evaluates each
// function of the cube on its own — marker-only pose, IMU-only attitude, fused pose, grip force —
// over a live or simulated cube: the camera image with the detected markers and the virtual cube
// drawn over the real one, live plots, the tracker's state, one-key recording of a session
// (the `cubexr record` format) and guided calibrations (gyroscope, accelerometer, magnetometer,
// force sensors, camera intrinsics from a board) with their progress and plots. Keys: 1-4 modes
// (or click a tab), r record, g / c / m / f / i calibrate, space confirm a weight or calibrate the
// camera with the views so far, x close, a re-align the IMU cube, s save a screenshot, q or Esc
// quit.
//
// Exit codes: 0 closed; 2 no device answered; 4 bad arguments, no display, a file or camera that
// cannot be opened.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>

#include "core/fusion/pose_fusion.hpp"
#include "core/vision/camera_calibration.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"
#include "tools/studio/studio_app.hpp"

#ifndef CUBEXR_MANIFEST_DIR
#define CUBEXR_MANIFEST_DIR "manifest"
#endif

namespace cubexr::tools {
namespace {

constexpr const char* kWindow = "cubexr studio";

struct StudioOptions {
  std::string simulate;
  uint64_t seed = 1;
  std::string grip = "squeeze";
  double hold_s = 2.5;
  std::string camera_profile = "ideal";  // --simulate's camera
  std::string device;
  std::string camera;
  std::string intrinsics_path;
  std::string cube_path = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";
  std::string mode = "fused";
  std::string fusion = "eskf";
  std::string record_dir = ".";
  bool record = false;
  double seconds = 0.0;
  std::string screenshot;
  std::string board = "chessboard";
  int board_cols = 9;
  int board_rows = 6;
  double square_m = 0.025;
  double marker_m = 0.018;
  int width = 1600;
  int height = 900;
  double connect_timeout_s = 10.0;
};

void on_mouse(int event, int x, int y, int /*flags*/, void* user) {
  if (event != cv::EVENT_LBUTTONDOWN) return;
  auto* app = static_cast<studio::StudioApp*>(user);
  if (const std::optional<studio::Mode> mode = studio::tab_at(x, y)) app->set_mode(*mode);
}

void run_studio(const StudioOptions& o) {
  if (!display_available()) {
    fail(kExitBadInput,
         "no display (DISPLAY is not set): the studio is a window; run it on a "
         "desktop, or under a virtual display (xvfb-run cubexr studio ...)");
  }
  if (!o.simulate.empty() && !o.device.empty())
    fail(kExitBadInput, "give --simulate or --device, not both");
  studio::StudioAppParams p;
  p.cube_path = o.cube_path;
  p.tracker.fusion_mode = o.fusion;
  p.record_root = o.record_dir;
  p.mode = *studio::parse_mode(o.mode);
  p.board.board = vision::parse_board_kind(o.board);
  p.board.cols = o.board_cols;
  p.board.rows = o.board_rows;
  p.board.square_m = o.square_m;
  p.board.marker_m = o.marker_m;
  if (!o.simulate.empty()) {
    SimRigParams sp;
    sp.motion = o.simulate;
    sp.seed = o.seed;
    sp.grip = o.grip;
    sp.start_hold_s = o.hold_s;
    sp.name = "cubexr-studio-sim";
    // The cube 0.45 m from the camera (the rig's default is 0.6 m), as held up to a webcam: the
    // figure-eight still stays in view.
    sp.camera_params.cube_offset_C = Eigen::Vector3d(0.0, 0.0, -0.15);
    sp.camera_params.camera_profile = o.camera_profile;
    sp.camera_params.intrinsics_path =
        o.intrinsics_path.empty() ? std::string(CUBEXR_MANIFEST_DIR) + "/camera-640x360.yaml"
                                  : o.intrinsics_path;
    p.simulate = sp;
  } else {
    p.device = o.device;
    p.camera = o.camera;
    p.intrinsics_path = o.intrinsics_path;
  }
  std::unique_ptr<studio::StudioApp> app;
  try {
    app = std::make_unique<studio::StudioApp>(p);
  } catch (const std::exception& e) {
    fail(kExitBadInput, e.what());
  }
  std::printf("studio: %s\n", app->describe_source().c_str());
  std::fflush(stdout);
  if (o.record) {
    const std::filesystem::path dir = app->start_recording();
    if (dir.empty()) fail(kExitBadInput, app->recording_status().last_message);
  }

  install_interrupt_handler();
  // GUI_NORMAL: no Qt tool bar or status bar, the image is the whole window.
  cv::namedWindow(kWindow, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);
  cv::setMouseCallback(kWindow, on_mouse, app.get());
  const auto start = std::chrono::steady_clock::now();
  const auto frame_period = std::chrono::milliseconds(33);  // ~30 Hz: the camera's rate
  auto next = start;
  cv::Mat shown;
  int shots = 0;
  while (!interrupted()) {
    const auto now = std::chrono::steady_clock::now();
    if (o.seconds > 0.0 && now - start >= std::chrono::duration<double>(o.seconds)) break;
    if (app->state().imu_samples() == 0 &&
        now - start > std::chrono::duration<double>(o.connect_timeout_s)) {
      fail(kExitNoDevice, "no IMU sample within " + std::to_string(o.connect_timeout_s) +
                              " s from " + app->describe_source() + " (link " +
                              protocol::to_string(app->tracker().stats().link) + ")");
    }
    app->step();
    shown = app->render(o.width, o.height);
    cv::imshow(kWindow, shown);
    next += frame_period;
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(
        next - std::chrono::steady_clock::now());
    const int key = cv::waitKey(static_cast<int>(std::max<int64_t>(1, wait.count())));
    if (std::chrono::steady_clock::now() > next + frame_period)
      next = std::chrono::steady_clock::now();
    if (key < 0) continue;
    const int k = key & 0xff;
    if (k == 'q' || k == 27) break;
    if (k == 's') {
      const std::string name = "studio-" + std::to_string(++shots) + ".png";
      std::printf("%s %s\n", cv::imwrite(name, shown) ? "saved" : "cannot write", name.c_str());
      continue;
    }
    app->handle_key(k);
  }
  if (app->recording()) app->stop_recording();
  if (!app->recording_status().last_message.empty()) {
    std::printf("%s\n", app->recording_status().last_message.c_str());
  }
  if (!o.screenshot.empty() && !shown.empty() && !cv::imwrite(o.screenshot, shown)) {
    std::cerr << "cubexr studio: cannot write --screenshot " << o.screenshot << "\n";
  }
  cv::destroyAllWindows();
  app.reset();
}

}  // namespace

void register_studio(CLI::App& app) {
  auto o = std::make_shared<StudioOptions>();
  CLI::App* cmd = app.add_subcommand(
      "studio",
      "A window to evaluate the cube: marker, IMU, fused and grip modes, recording, calibrations");
  cmd->add_option("--simulate", o->simulate,
                  "A simulated cube with this motion (rest, slow, fast, figure8, script:FILE.csv) "
                  "and its rendered camera, with ground truth")
      ->check(motion_check());
  add_simulation_options(*cmd, o->seed, o->grip, o->hold_s);
  add_camera_profile_option(*cmd, o->camera_profile);
  cmd->add_option("--device", o->device,
                  "A real cube: device id or HOST:PORT (empty: the first free cube)");
  cmd->add_option("--camera", o->camera,
                  "Its camera: /dev/videoN, N, URL, video file or image folder");
  cmd->add_option("--intrinsics", o->intrinsics_path, "Camera intrinsics (OpenCV YAML)");
  cmd->add_option("--cube", o->cube_path, "Cube model (JSON)")->capture_default_str();
  cmd->add_option("--mode", o->mode, "The mode shown first")
      ->check(CLI::IsMember({"marker", "imu", "fused", "grip"}))
      ->capture_default_str();
  cmd->add_option("--fusion", o->fusion, "Fusion mode of the tracker")
      ->check(CLI::IsMember(fusion::fusion_mode_names()))
      ->capture_default_str();
  cmd->add_option("--record-dir", o->record_dir,
                  "Where recordings (key r) go: DIR/studio-<UTC time>")
      ->capture_default_str();
  cmd->add_flag("--record", o->record, "Start recording at once");
  cmd->add_option("--seconds", o->seconds, "Close after this long (0: at q / Esc)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--screenshot", o->screenshot, "Write the last window image (PNG) on exit");
  cmd->add_option("--board", o->board, "Camera calibration (key i): the board")
      ->check(CLI::IsMember({"chessboard", "charuco"}))
      ->capture_default_str();
  cmd->add_option("--board-cols", o->board_cols, "Its squares across")
      ->check(CLI::Range(3, 100))
      ->capture_default_str();
  cmd->add_option("--board-rows", o->board_rows, "Its squares down")
      ->check(CLI::Range(3, 100))
      ->capture_default_str();
  cmd->add_option("--square-m", o->square_m, "Its square side, metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--marker-m", o->marker_m, "ChArUco marker side, metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--width", o->width, "Window width (px)")
      ->check(CLI::Range(960, 3840))
      ->capture_default_str();
  cmd->add_option("--height", o->height, "Window height (px)")
      ->check(CLI::Range(600, 2160))
      ->capture_default_str();
  cmd->add_option("--connect-timeout", o->connect_timeout_s,
                  "Give up when no sample arrived by then (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback(command_callback("studio", [o] { run_studio(*o); }));
}

}  // namespace cubexr::tools

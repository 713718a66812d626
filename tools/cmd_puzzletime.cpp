// `cubexr puzzletime`: the PuzzleTime serious game (seed §4.2.2) in a desktop window. The game
// logic is tools/puzzletime/logic (a Game per level), the screen tools/puzzletime/app/level_view,
// the cube one of the app's inputs:
//   --input core     core's tracker in this process, on the device and camera;
//   --input openxr   OpenXR actions via the cubexr layer: cubexr-probe as a child through the
//                    loader, a runtime and the layer, set up the way `cubexr demo` does.
// The cube is a real or external one (--device ID|HOST:PORT, --camera, --intrinsics) or a
// simulated one in this process (--simulate: a SimRig, tools/sim_rig) that plays the level by
// itself (--autoplay, the default: the level's script, level_script.hpp) or moves along any
// simulated motion (--motion M).
//
//   cubexr puzzletime --simulate [--autoplay | --motion M] [--input core|openxr]
//   cubexr puzzletime --device ID --camera URL|DEV --intrinsics CAM.yaml [--input core|openxr]
//   common: [--levels FILE] [--level N] [--exit-when-done] [--log FILE.csv] [--player NAME]
//           [--seconds S] [--no-window] [--screenshot FILE.png]
//   cubexr puzzletime script --level N [--levels FILE] --out FILE.csv [--lead-in S]
//            (a level's play-through for `cubexr sim --motion script:FILE.csv`)
//
// Levels are numbered from 1, as on the screen and in the attempt log. After a completed level
// the next one starts (unless --exit-when-done). Keys: q / Esc quit, r restart the level, n next
// level. Exit codes: 0 done; 1 --exit-when-done and the level was not completed; 2 the cube's
// input failed (the OpenXR application exited); 4 bad arguments or files, no display.
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/protocol/host_clock.hpp"
#include "core/sim/motion.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"
#include "tools/probe/layer_run.hpp"
#include "tools/puzzletime/app/cube_input_source.hpp"
#include "tools/puzzletime/app/level_summary.hpp"
#include "tools/puzzletime/app/level_view.hpp"
#include "tools/puzzletime/app/openxr_input.hpp"
#include "tools/puzzletime/app/tracker_input.hpp"
#include "tools/puzzletime/logic/attempt_log.hpp"
#include "tools/puzzletime/logic/game.hpp"
#include "tools/puzzletime/logic/level.hpp"
#include "tools/puzzletime/logic/level_script.hpp"
#include "tools/sim_rig/sim_rig.hpp"
#include "tools/vision_inputs.hpp"
#include "tools/xr_app_paths.hpp"

namespace cubexr::tools {
namespace {

namespace fs = std::filesystem;
using puzzletime::Game;
using puzzletime::Level;
using puzzletime::Phase;

constexpr int kExitNotCompleted = 1;
constexpr int kExitInputFailed = 2;
constexpr const char* kWindowTitle = "cubexr puzzletime";

// Where and how the simulated player holds the cube: the named motions' spot in the simulation's
// world (in front of its camera), turned a little so that the camera sees three faces.
const Eigen::Vector3d kSimP_W(0.0, 0.5, 0.0);
Eigen::Quaterniond sim_neutral_W() {
  return Eigen::Quaterniond(Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()));
}

struct PuzzleOptions {
  bool simulate = false;
  bool autoplay = false;
  std::string motion;  // --simulate without --autoplay
  uint64_t seed = 1;
  std::string device;
  std::string camera;
  std::string intrinsics;
  std::string cube = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";
  std::string input = "core";
  std::string levels = std::string(CUBEXR_MANIFEST_DIR) + "/puzzletime/levels.json";
  int level = 1;
  bool exit_when_done = false;
  std::string log = "puzzletime-attempts.csv";
  std::string player = "player";
  double seconds = 0.0;
  bool no_window = false;
  std::string screenshot;
  // The simulated cube waits this long at the neutral pose before its first grip: the tracker
  // binds it and aligns its world meanwhile.
  double lead_in_s = 4.0;
  // --input openxr
  std::string runtime;
  std::string probe;
  std::string layer = "auto";
};

struct ScriptOptions {
  std::string levels = std::string(CUBEXR_MANIFEST_DIR) + "/puzzletime/levels.json";
  int level = 1;
  std::string out;
  // Long enough to start `cubexr puzzletime` after `cubexr sim` by hand.
  double lead_in_s = 8.0;
};

std::vector<Level> load_levels_or_fail(const std::string& path) {
  try {
    return puzzletime::load_levels(path);
  } catch (const std::exception& e) {
    fail(kExitBadInput, e.what());
  }
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char s[32];
  std::strftime(s, sizeof s, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return s;
}

// The OpenXR pieces of --input openxr, found as `cubexr demo` finds them.
XrAppPaths resolve_xr_paths(const PuzzleOptions& o) {
  try {
    return resolve_xr_app_paths(o.runtime, o.probe, o.layer);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("--input openxr: ") + e.what());
  }
}

// ---- the cube: a simulated rig (optional) and the input reading it ----
class CubeSetup {
 public:
  CubeSetup(const PuzzleOptions& o, const std::vector<Level>& levels, std::string work_dir)
      : o_(o), levels_(levels), work_dir_(std::move(work_dir)) {
    if (o_.input == "openxr") xr_ = resolve_xr_paths(o_);
  }

  // (Re)starts the cube for `level`: with --autoplay the simulated cube's motion is that level's
  // script, so the rig starts anew for each level; otherwise the input is kept.
  void start(int level) {
    if (input_ && !autoplay()) return;
    input_.reset();
    rig_.reset();
    if (o_.simulate) start_rig(level);
    try {
      input_ = o_.input == "openxr" ? make_openxr() : make_core();
    } catch (const CLI::Error&) {
      throw;  // already explained
    } catch (const std::exception& e) {
      fail(kExitBadInput, std::string("cannot read the cube: ") + e.what());
    }
  }
  void stop() {
    input_.reset();
    rig_.reset();
  }
  puzzletime::CubeInputSource& input() { return *input_; }
  bool autoplay() const { return o_.simulate && o_.autoplay; }
  std::string source_name() const {
    return std::string(o_.simulate ? "simulation" : "device") + " via " +
           (o_.input == "openxr" ? "openxr" : "tracker");
  }

 private:
  std::string intrinsics_path() const {
    if (!o_.intrinsics.empty()) return o_.intrinsics;
    // 640x360: the renderer, the detector, the tracker and the window share the machine.
    return std::string(CUBEXR_MANIFEST_DIR) + "/camera-640x360.yaml";
  }

  void start_rig(int level) {
    SimRigParams sp;
    sp.seed = o_.seed;
    sp.name = "cubexr-puzzletime";
    sp.camera_params.intrinsics_path = intrinsics_path();
    sp.camera_params.cube_path = o_.cube;
    if (autoplay()) {
      puzzletime::ScriptTiming timing;
      timing.lead_in_s = o_.lead_in_s;
      const std::string path =
          (fs::path(work_dir_) / ("level" + std::to_string(level + 1) + ".csv")).string();
      try {
        puzzletime::save_script_csv(
            path, puzzletime::script_for_level(levels_[static_cast<size_t>(level)], sim_neutral_W(),
                                               kSimP_W, timing));
      } catch (const std::exception& e) {
        fail(kExitBadInput, e.what());
      }
      sp.motion = "script:" + path;
    } else {
      sp.motion = o_.motion;
    }
    try {
      rig_ = std::make_unique<SimRig>(sp);
    } catch (const std::exception& e) {
      fail(kExitBadInput, std::string("cannot start the simulated cube and camera: ") + e.what());
    }
    spdlog::info("simulated cube {} at {} (motion {}), camera {}", rig_->device_id_string(),
                 rig_->endpoint(), sp.motion, rig_->camera_url());
  }

  std::unique_ptr<puzzletime::CubeInputSource> make_core() {
    puzzletime::TrackerInputParams p;
    p.device.device = rig_ ? rig_->endpoint() : o_.device;
    p.camera = rig_ ? rig_->camera_url() : o_.camera;
    const VisionInputs vision = load_vision_inputs(
        "puzzletime",
        p.camera.empty() ? std::string(CUBEXR_MANIFEST_DIR) + "/camera-640x360.yaml"
                         : intrinsics_path(),
        o_.cube, kExitBadInput);
    if (!p.camera.empty()) p.intrinsics = vision.intrinsics;
    p.model = vision.cube;
    // The simulated cube is ideal: a calibration file of this machine's real cube does not apply.
    p.tracker.load_device_calibration = !rig_;
    return std::make_unique<puzzletime::TrackerInput>(std::move(p));
  }

  std::unique_ptr<puzzletime::CubeInputSource> make_openxr() {
    puzzletime::OpenXrInputParams p;
    p.probe = xr_.probe;
    p.runtime_manifest = xr_.runtime_manifest;
    p.layer_data_dir = xr_.layer_data_dir;
    p.work_dir = (fs::path(work_dir_) / ("openxr" + std::to_string(++xr_runs_))).string();
    probe::LayerConfigParams c;
    c.device = rig_ ? rig_->endpoint() : o_.device;
    c.camera = rig_ ? rig_->camera_url() : o_.camera;
    c.intrinsics_path = intrinsics_path();
    c.cube_path = o_.cube;
    c.full_scale_n = p.full_scale_n;
    // The layer's click at the game's thresholds, so that a grip is the same click either way.
    c.click_press_n = p.click.press_n;
    c.click_release_n = p.click.release_n;
    c.load_device_calibration = !rig_;
    c.log_file = (fs::path(p.work_dir) / "layer.log").string();
    if (rig_) c.T_S_C = rig_->T_C_W().inverse();
    p.require_position = !c.camera.empty();
    // Without a cube of our own the user's layer configuration applies as it is.
    if (rig_ || !o_.device.empty()) p.config = probe::layer_config(c);
    return std::make_unique<puzzletime::OpenXrInput>(std::move(p));
  }

  const PuzzleOptions& o_;
  const std::vector<Level>& levels_;
  std::string work_dir_;
  XrAppPaths xr_;
  int xr_runs_ = 0;
  std::unique_ptr<SimRig> rig_;
  std::unique_ptr<puzzletime::CubeInputSource> input_;
};

void check_options(const PuzzleOptions& o, const std::vector<Level>& levels) {
  if (o.simulate && !o.device.empty()) fail(kExitBadInput, "give --simulate or --device, not both");
  if (!o.simulate && (o.autoplay || !o.motion.empty())) {
    fail(kExitBadInput, "--autoplay and --motion are for the simulated cube (--simulate)");
  }
  if (o.autoplay && !o.motion.empty()) fail(kExitBadInput, "give --autoplay or --motion, not both");
  if (!o.simulate && o.device.empty() && o.input == "core") {
    fail(kExitBadInput,
         "no cube: give --device ID|HOST:PORT (and --camera, --intrinsics) or "
         "--simulate");
  }
  if (!o.camera.empty() && o.intrinsics.empty()) {
    fail(kExitBadInput, "--camera needs --intrinsics CAM.yaml");
  }
  if (o.level < 1 || o.level > static_cast<int>(levels.size())) {
    fail(kExitBadInput, "--level " + std::to_string(o.level) + ": " + o.levels + " has levels 1.." +
                            std::to_string(levels.size()));
  }
  if (!o.no_window && !display_available()) {
    fail(kExitBadInput,
         "no display (DISPLAY is not set): run it on a desktop, or use --no-window "
         "(play and log only, --screenshot FILE.png for a picture)");
  }
}

std::string make_work_dir() {
  std::string tmpl = (fs::temp_directory_path() / "cubexr-puzzletime-XXXXXX").string();
  if (mkdtemp(tmpl.data()) == nullptr) fail(kExitBadInput, "cannot create a temporary folder");
  return tmpl;
}

void run_puzzletime(PuzzleOptions o) {
  keep_stdout_for_data();
  if (o.simulate && o.motion.empty()) o.autoplay = true;  // --simulate alone plays by itself
  const std::vector<Level> levels = load_levels_or_fail(o.levels);
  check_options(o, levels);
  const bool window = !o.no_window;
  // The screen's cube pictures: the cube model of the game.
  vision::CubeModel model;
  try {
    model = vision::load_cube_model(o.cube);
  } catch (const std::exception& e) {
    fail(kExitBadInput, e.what());
  }
  const std::string log_path = fs::absolute(o.log).string();
  puzzletime::AttemptLog log({o.player, utc_now(),
                              (o.simulate ? "simulation" : "device") + std::string("/") + o.input,
                              fs::absolute(o.levels).string()});
  try {
    log.save(log_path);  // fail early on a log that cannot be written
  } catch (const std::exception& e) {
    fail(kExitBadInput, e.what());
  }
  std::printf("attempt log: %s\n", log_path.c_str());
  std::fflush(stdout);

  const std::string work_dir = make_work_dir();
  CubeSetup cube(o, levels, work_dir);
  install_interrupt_handler();
  int level = o.level - 1;
  cube.start(level);
  std::printf("cube: %s\n", cube.input().describe().c_str());
  std::fflush(stdout);

  puzzletime::LevelView view(model);
  puzzletime::ViewInfo info;
  info.level_count = static_cast<int>(levels.size());
  auto game = std::make_unique<Game>(levels[static_cast<size_t>(level)], level);
  size_t logged = 0;  // attempts of `game` in the log
  bool summarised = false;
  int exit_code = 0;
  const double t0_s = static_cast<double>(protocol::host_now_ns()) * 1e-9;
  const auto now_s = [t0_s] { return static_cast<double>(protocol::host_now_ns()) * 1e-9 - t0_s; };
  std::optional<double> ended_at;  // the level ended (complete or game over) at this time
  std::vector<puzzletime::CubeInput> fresh;
  fresh.reserve(64);
  cv::Mat frame;
  // The frame as drawn (no scaling), without highgui's toolbar.
  if (window) cv::namedWindow(kWindowTitle, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);

  const auto finish_level = [&] {
    if (summarised) return;
    summarised = true;
    std::printf("%s\n", puzzletime::summary_line(puzzletime::summarise(*game)).c_str());
    std::fflush(stdout);
  };
  const auto new_game = [&](int next) {
    finish_level();
    level = next;
    cube.start(level);
    game = std::make_unique<Game>(levels[static_cast<size_t>(level)], level);
    logged = 0;
    summarised = false;
    ended_at.reset();
  };
  const double banner_s = o.exit_when_done ? 1.5 : 3.0;
  bool quit = false;
  while (!quit && !interrupted()) {
    const auto frame_start = std::chrono::steady_clock::now();
    fresh.clear();
    cube.input().poll(t0_s, fresh);
    if (!cube.input().failure().empty()) {
      finish_level();
      fail(kExitInputFailed, cube.input().failure());
    }
    for (const puzzletime::CubeInput& in : fresh) {
      for (const puzzletime::GameEvent& e : game->update(in)) {
        if (e.kind == puzzletime::EventKind::kTilePlaced ||
            e.kind == puzzletime::EventKind::kTimeout) {
          const puzzletime::Attempt& a = game->attempts()[static_cast<size_t>(e.attempt)];
          spdlog::info(
              "level {} bridge {}: {} (attempt {}, error {:.1f} deg)", level + 1, a.bridge + 1,
              puzzletime::outcome_name(a.outcome), a.attempt + 1,
              a.outcome == puzzletime::Outcome::kPlaced ? a.pose_error_deg : a.min_error_deg);
        } else if (e.kind == puzzletime::EventKind::kNeutralCaptured) {
          spdlog::info("level {}: neutral pose captured, running", level + 1);
        }
      }
    }
    // Every finished attempt goes to the log file at once (nothing is lost on a crash).
    if (game->attempts().size() > logged) {
      for (; logged < game->attempts().size(); ++logged) log.add(game->attempts()[logged]);
      try {
        log.save(log_path);
      } catch (const std::exception& e) {
        fail(kExitBadInput, e.what());
      }
    }
    const double t = now_s();
    const Phase phase = game->phase();
    const bool ended = phase == Phase::kLevelComplete || phase == Phase::kGameOver;
    if (ended && !ended_at) {
      ended_at = t;
      finish_level();
    }
    const bool last_level = level + 1 >= static_cast<int>(levels.size());
    info.banner_detail.clear();
    if (phase == Phase::kLevelComplete && !o.exit_when_done) {
      info.banner_detail = last_level ? "all levels done!"
                                      : "next level in " +
                                            std::to_string(static_cast<int>(std::ceil(
                                                std::max(0.0, *ended_at + banner_s - t)))) +
                                            " s";
    } else if (phase == Phase::kGameOver && !o.exit_when_done) {
      info.banner_detail = window ? "r: try again    n: next level    q: quit" : "";
    }
    info.input_status = cube.input().status();
    info.input_ok = cube.input().ok();
    // Headless, the screen is drawn only for --screenshot, at the end.
    if (window) view.render(*game, info, frame);
    if (ended && t - *ended_at >= banner_s) {
      if (o.exit_when_done) {
        exit_code = phase == Phase::kLevelComplete ? 0 : kExitNotCompleted;
        quit = true;
      } else if (phase == Phase::kLevelComplete) {
        if (last_level) {
          quit = true;
        } else {
          new_game(level + 1);
        }
      } else if (!window) {
        quit = true;  // game over without a window: nobody can press r
      }
    }
    if (o.seconds > 0.0 && t >= o.seconds) {
      quit = true;
      if (o.exit_when_done && phase != Phase::kLevelComplete) exit_code = kExitNotCompleted;
    }
    if (window) {
      cv::imshow(kWindowTitle, frame);
      // ~30 frames per second: the window's own time, the rest waiting for a key.
      const auto spent = std::chrono::duration_cast<std::chrono::milliseconds>(
          std::chrono::steady_clock::now() - frame_start);
      const int key = cv::waitKey(std::max(1, 33 - static_cast<int>(spent.count())));
      if (key == 'q' || key == 27) {
        quit = true;
        if (o.exit_when_done && phase != Phase::kLevelComplete) exit_code = kExitNotCompleted;
      } else if (key == 'r') {
        new_game(level);
      } else if (key == 'n' && !last_level) {
        new_game(level + 1);
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  if (interrupted() && o.exit_when_done && game->phase() != Phase::kLevelComplete) {
    exit_code = kExitNotCompleted;
  }
  finish_level();
  if (!o.screenshot.empty()) {
    info.input_status = cube.input().status();
    info.input_ok = cube.input().ok();
    view.render(*game, info, frame);
    if (!cv::imwrite(o.screenshot, frame))
      fail(kExitBadInput, "cannot write --screenshot " + o.screenshot);
    std::printf("screenshot: %s\n", fs::absolute(o.screenshot).c_str());
  }
  if (window) cv::destroyAllWindows();
  cube.stop();
  if (exit_code == 0) {
    std::error_code ec;
    fs::remove_all(work_dir, ec);
  } else {
    // What went wrong may be in the OpenXR layer's log and the probe's output.
    std::fprintf(stderr, "cubexr puzzletime: kept %s (scripts, layer log, probe output)\n",
                 work_dir.c_str());
  }
  std::printf("attempt log: %s (%zu attempts)\n", log_path.c_str(), log.attempts().size());
  std::fflush(stdout);
  if (exit_code != 0) throw CLI::RuntimeError(exit_code);
}

void run_script(const ScriptOptions& o) {
  const std::vector<Level> levels = load_levels_or_fail(o.levels);
  if (o.level < 1 || o.level > static_cast<int>(levels.size())) {
    fail(kExitBadInput, "--level " + std::to_string(o.level) + ": " + o.levels + " has levels 1.." +
                            std::to_string(levels.size()));
  }
  puzzletime::ScriptTiming timing;
  timing.lead_in_s = o.lead_in_s;
  const Level& level = levels[static_cast<size_t>(o.level - 1)];
  try {
    const std::vector<puzzletime::ScriptRow> rows =
        puzzletime::script_for_level(level, sim_neutral_W(), kSimP_W, timing);
    puzzletime::save_script_csv(o.out, rows);
    std::printf(
        "%s: level %d (%s), %zu bridges, %.1f s; the cube waits %.1f s before the "
        "start grip\n",
        o.out.c_str(), o.level, level.name.c_str(), level.bridges.size(), rows.back().t_s,
        o.lead_in_s);
  } catch (const std::exception& e) {
    fail(kExitBadInput, e.what());
  }
}

}  // namespace

void register_puzzletime(CLI::App& app) {
  auto o = std::make_shared<PuzzleOptions>();
  CLI::App* cmd = app.add_subcommand(
      "puzzletime",
      "PuzzleTime, the serious game: hold the cube in the pose shown to bridge the gaps of a "
      "runner level (a window; a real cube, or --simulate)");
  cmd->add_flag("--simulate", o->simulate,
                "A simulated cube and camera in this process (it plays the level by itself "
                "unless --motion)");
  cmd->add_flag("--autoplay", o->autoplay,
                "--simulate: the simulated cube plays the level (its play-through script)");
  cmd->add_option("--motion", o->motion,
                  "--simulate: the simulated cube moves along this motion instead (a name or "
                  "script:FILE.csv)")
      ->check(motion_check());
  cmd->add_option("--seed", o->seed, "Seed of the simulation")->capture_default_str();
  cmd->add_option("--device", o->device, "The cube: device id or HOST:PORT");
  cmd->add_option("--camera", o->camera, "Camera: /dev/videoN, N, URL, video file or folder");
  cmd->add_option("--intrinsics", o->intrinsics,
                  "Camera intrinsics (OpenCV YAML); --simulate: of the simulated camera "
                  "(default camera-640x360.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--cube", o->cube, "Cube model (JSON)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd->add_option("--input", o->input,
                  "How the game reads the cube: core (the tracker in this process) or openxr "
                  "(OpenXR actions through the cubexr layer)")
      ->check(CLI::IsMember({"core", "openxr"}))
      ->capture_default_str();
  cmd->add_option("--levels", o->levels, "Levels file (JSON)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd->add_option("--level", o->level, "The level to start with (1 = the first)")
      ->capture_default_str();
  cmd->add_flag("--exit-when-done", o->exit_when_done,
                "Quit after the first level (exit 1 when it was not completed)");
  cmd->add_option("--log", o->log, "The attempt log (CSV, replaced)")->capture_default_str();
  cmd->add_option("--player", o->player, "Player name or code, in the log")->capture_default_str();
  cmd->add_option("--seconds", o->seconds, "Quit after this long (0: never)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-window", o->no_window, "No window: play and log only");
  cmd->add_option("--screenshot", o->screenshot, "Save the last screen (PNG) on exit");
  cmd->add_option("--lead-in", o->lead_in_s,
                  "--autoplay: the simulated cube rests this long before its start grip")
      ->check(CLI::Range(1.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--runtime", o->runtime,
                  "--input openxr: the OpenXR runtime manifest (default: this build's headless "
                  "test runtime)");
  cmd->add_option("--probe", o->probe, "--input openxr: the cubexr-probe executable");
  cmd->add_option("--layer", o->layer,
                  "--input openxr: which cubexr layer: build, installed or auto")
      ->check(CLI::IsMember({"auto", "build", "installed"}))
      ->capture_default_str();

  auto s = std::make_shared<ScriptOptions>();
  CLI::App* script = cmd->add_subcommand(
      "script",
      "Write a level's play-through (the poses and grips of a perfect player) as a motion "
      "script, for `cubexr sim --motion script:FILE.csv`");
  script->add_option("--level", s->level, "The level (1 = the first)")->capture_default_str();
  script->add_option("--levels", s->levels, "Levels file (JSON)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  script->add_option("--out", s->out, "The script (CSV)")->required();
  script
      ->add_option("--lead-in", s->lead_in_s,
                   "The cube rests this long before its start grip (start PuzzleTime meanwhile)")
      ->check(CLI::Range(1.0, 600.0))
      ->capture_default_str();
  script->callback(command_callback("puzzletime", [s] { run_script(*s); }));
  cmd->callback(command_callback("puzzletime", [o, cmd] {
    if (cmd->got_subcommand("script")) return;
    run_puzzletime(*o);
  }));
}

}  // namespace cubexr::tools

// `cubexr record`: runs the tracker on a cube (a real one, or a simulated one in this process)
// with an optional camera and records the session (core/tracker/session_format.hpp) until
// --seconds or Ctrl-C, showing its progress once a second on stderr.
//
//   cubexr record --device ID [--camera DEV --intrinsics CAM.yaml] [--cube MODEL.json] --out DIR
//   cubexr record --simulate MOTION [--seed N] [--grip NAME] [--no-camera] [--camera-profile P]
//                 --seconds S --out DIR
//
// --simulate runs the firmware core on the simulated board over loopback UDP (the real device
// path) and renders its camera (sim::SyntheticCamera), and stores the ground truth (truth.csv).
//
// Exit codes: 0 recorded; 1 no IMU sample arrived; 2 the device was not found or stopped
// streaming before the first sample; 4 bad arguments, the camera or an output that cannot be
// opened or written (a write error, e.g. a full disk, stops the recording at once: the session
// keeps what was written before it).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/fusion/pose_fusion.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/sim/grip_profile.hpp"
#include "core/sim/motion.hpp"
#include "core/sim/synthetic_camera.hpp"
#include "core/tracker/session_recorder.hpp"
#include "core/tracker/tracker.hpp"
#include "firmware/host/simulated_device.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"
#include "tools/sim_rig/sim_camera_server.hpp"
#include "tools/vision_inputs.hpp"

namespace cubexr::tools {
namespace {

struct RecordOptions {
  std::string device;
  std::vector<std::string> targets;
  bool only_targets = false;
  std::string camera;
  std::string intrinsics_path;
  std::string cube_path = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";
  std::string out;
  double seconds = 0.0;
  std::string mode = "eskf";
  bool no_frames = false;
  double connect_timeout_s = 10.0;
  // --simulate
  std::string simulate;
  uint64_t seed = 1;
  std::string grip = "squeeze";
  double hold_s = 3.0;
  bool no_camera = false;
  double camera_fps = 30.0;
  std::string camera_profile = "ideal";  // a dataset's camera; webcam for a realistic one
};

// The simulated cube and its rendered camera, in this process.
struct Simulation {
  std::unique_ptr<fwhost::SimulatedDevice> device;
  const sim::SyntheticCamera* camera = nullptr;  // owned by the tracker
};

void print_progress(const tracker::SessionRecorder& recorder, bool final_line) {
  const tracker::RecorderProgress p = recorder.progress();
  const double seconds = p.imu > 1 ? static_cast<double>(p.last_ns - p.first_ns) * 1e-9 : 0.0;
  std::fprintf(
      stderr,
      "\r%7.1f s  imu %8llu  force %6llu  frames %5llu (cube in %5llu)  poses %7llu  %-13s"
      "  dropped %llu%s",
      seconds, static_cast<unsigned long long>(p.imu), static_cast<unsigned long long>(p.force),
      static_cast<unsigned long long>(p.detections), static_cast<unsigned long long>(p.detected),
      static_cast<unsigned long long>(p.poses), tracker::to_string(p.state),
      static_cast<unsigned long long>(p.dropped), final_line ? "\n" : "");
  std::fflush(stderr);
}

// The recording stopped at a write error: why, and what the session holds up to there (none of
// it, when not one IMU sample was written: then no session is left behind).
[[noreturn]] void fail_at_write_error(const std::string& out, const tracker::SessionInfo& written,
                                      const std::string& error) {
  if (written.counts.imu == 0) {
    std::error_code ec;
    std::filesystem::remove_all(out, ec);
    fail(kExitBadInput, error + "; no IMU sample was written, " + out + " removed");
  }
  char held[160];
  std::snprintf(held, sizeof held, "%.1f s (%llu IMU samples, %llu frames)", written.duration_s,
                static_cast<unsigned long long>(written.counts.imu),
                static_cast<unsigned long long>(written.counts.frames));
  fail(kExitBadInput, error + "\n  " + out + " holds the session up to then: " + held +
                          "; cubexr replay reads it");
}

void run_record(const RecordOptions& o) {
  keep_stdout_for_data();
  const bool simulated = !o.simulate.empty();
  if (simulated && !o.device.empty()) fail(kExitBadInput, "give --device or --simulate, not both");
  if (o.out.empty()) fail(kExitBadInput, "--out DIR is required");
  if (simulated && o.seconds <= 0.0) {
    // A simulated session has no natural end: a bounded one is what a test or a dataset wants,
    // but Ctrl-C still works, so only warn.
    std::fprintf(stderr, "cubexr record: --simulate without --seconds records until Ctrl-C\n");
  }
  const bool want_camera = simulated ? !o.no_camera : !o.camera.empty();
  std::string intrinsics_path = o.intrinsics_path;
  if (intrinsics_path.empty() && simulated)
    intrinsics_path = std::string(CUBEXR_MANIFEST_DIR) + "/camera-default.yaml";
  if (want_camera && intrinsics_path.empty())
    fail(kExitBadInput, "--camera needs --intrinsics CAM.yaml");

  vision::CubeModel model;
  std::optional<vision::CameraIntrinsics> intrinsics;
  if (want_camera) {
    VisionInputs inputs = load_vision_inputs("record", intrinsics_path, o.cube_path, kExitBadInput);
    model = inputs.cube;
    intrinsics = inputs.intrinsics;
  } else {
    try {
      model = vision::load_cube_model(o.cube_path);
    } catch (const std::exception& e) {
      fail(kExitBadInput, e.what());
    }
  }

  tracker::TrackerParams params;
  params.fusion_mode = o.mode;

  tracker::SessionInfo info;
  info.source = simulated ? "simulation" : "device";
  info.tracker = params;
  info.has_camera = want_camera;
  info.camera_source = simulated ? (want_camera ? "synthetic" : "") : o.camera;
  info.intrinsics = intrinsics;
  info.model = model;

  Simulation simulation;
  protocol::DeviceClientParams device_params;
  if (simulated) {
    fwhost::SimulatedDeviceParams sp;
    sp.port = 0;  // the first free simulated-cube port
    sp.cube.motion = o.simulate;
    sp.cube.seed = o.seed;
    sp.cube.grip = o.grip;
    sp.cube.start_hold_s = o.hold_s;
    sp.cube.T_B_I = model.T_B_I;  // the IMU where the cube model says it is
    sp.name = "cubexr-record-sim";
    try {
      simulation.device = std::make_unique<fwhost::SimulatedDevice>(sp);
    } catch (const std::exception& e) {
      fail(kExitBadInput, std::string("cannot start the simulated cube: ") + e.what());
    }
    device_params.device = protocol::to_string({sp.bind_ip, simulation.device->port()});
  } else {
    device_params.device = o.device;
    device_params.targets = discovery_targets("record", o.targets, o.only_targets);
  }

  tracker::TrackerSetup setup;
  setup.model = model;
  std::unique_ptr<vision::FrameSource> frames;
  if (want_camera) {
    setup.intrinsics = intrinsics;
    if (simulated) {
      const sim::SyntheticCameraParams cp =
          device_camera_params(*simulation.device, o.camera_fps, o.camera_profile);
      const std::shared_ptr<const sim::Motion> motion = device_motion(*simulation.device);
      auto camera =
          std::make_unique<sim::SyntheticCamera>(sim::CubeRenderer(model, *intrinsics), motion, cp);
      simulation.camera = camera.get();
      frames = std::move(camera);
    } else {
      try {
        frames = vision::open_frame_source(o.camera);
      } catch (const std::exception& e) {
        fail(kExitBadInput, e.what());
      }
    }
  }
  if (simulated) {
    tracker::SessionSimulation s;
    s.motion = o.simulate;
    s.seed = o.seed;
    s.grip = o.grip;
    if (simulation.camera) s.T_C_W = simulation.camera->T_C_W();
    info.simulation = s;
  }

  std::unique_ptr<tracker::SessionRecorder> recorder;
  try {
    recorder = std::make_unique<tracker::SessionRecorder>(o.out, info);
    if (frames && !o.no_frames) frames = recorder->record_frames(std::move(frames));
  } catch (const std::exception& e) {
    fail(kExitBadInput, e.what());
  }
  if (simulated) {
    const fwhost::SimulatedDevice& device = *simulation.device;
    const Eigen::Isometry3d T_C_W = info.simulation->T_C_W;
    recorder->set_truth([&device, T_C_W](int64_t host_ns) {
      const double t_s = static_cast<double>(host_ns - device.sim_start_host_ns()) * 1e-9;
      const sim::MotionState m = device.cube().truth(t_s);
      tracker::TruthRecord r;
      r.t_ns = host_ns;
      r.T_W_B = Eigen::Isometry3d::Identity();
      r.T_W_B.linear() = m.q_W_B.normalized().toRotationMatrix();
      r.T_W_B.translation() = m.p_W_B;
      r.T_C_B = T_C_W * r.T_W_B;
      for (int c = 0; c < 3; ++c) {
        r.channel_force_n[static_cast<size_t>(c)] = device.cube().grip_force_n(c, t_s);
        r.grip_force_n += r.channel_force_n[static_cast<size_t>(c)];
      }
      return r;
    });
  }
  setup.frames = std::move(frames);
  setup.tap = recorder.get();

  std::unique_ptr<tracker::Tracker> tracker_ptr;
  try {
    tracker_ptr = std::make_unique<tracker::Tracker>(device_params, std::move(setup), params);
  } catch (const std::exception& e) {
    fail(kExitBadInput, e.what());
  }
  tracker::Tracker& tracker = *tracker_ptr;
  install_interrupt_handler();
  if (simulation.device) simulation.device->start();
  tracker.start();
  std::fprintf(stderr, "recording %s into %s (%s; Ctrl-C stops)\n",
               simulated          ? ("simulated cube, motion " + o.simulate).c_str()
               : o.device.empty() ? "the first free cube"
                                  : o.device.c_str(),
               o.out.c_str(), want_camera ? ("camera " + info.camera_source).c_str() : "no camera");

  const auto start = std::chrono::steady_clock::now();
  int exit_code = 0;
  std::string problem;
  auto next_progress = start + std::chrono::seconds(1);
  while (!sleep_or_interrupted(std::chrono::milliseconds(50))) {
    const auto now = std::chrono::steady_clock::now();
    const tracker::RecorderProgress p = recorder->progress();
    if (recorder->write_error()) break;  // finish() reports it: nothing more would be written
    if (p.imu == 0 && now - start > std::chrono::duration<double>(o.connect_timeout_s)) {
      exit_code = kExitNoDevice;
      char seconds[32];
      std::snprintf(seconds, sizeof seconds, "%g", o.connect_timeout_s);
      problem =
          std::string("no IMU sample within ") + seconds + " s (device " +
          (device_params.device.empty() ? std::string("any free cube") : device_params.device) +
          ", link " + protocol::to_string(tracker.stats().link) + ")";
      break;
    }
    if (now >= next_progress) {
      print_progress(*recorder, false);
      next_progress += std::chrono::seconds(1);
    }
    if (o.seconds > 0.0 && p.imu > 0 &&
        static_cast<double>(p.last_ns - p.first_ns) * 1e-9 >= o.seconds) {
      break;
    }
  }
  tracker.stop();
  if (simulation.device) simulation.device->stop();
  std::string write_error;
  try {
    recorder->finish();
  } catch (const std::exception& e) {
    write_error = e.what();
  }
  print_progress(*recorder, true);  // what the files hold
  const tracker::SessionInfo& written = recorder->info();
  if (!write_error.empty()) fail_at_write_error(o.out, written, write_error);
  if (written.counts.imu == 0) {
    // Nothing was recorded: leave no session behind that looks like one.
    std::error_code ec;
    std::filesystem::remove_all(o.out, ec);
    fail(problem.empty() ? kExitNoSamples : exit_code,
         problem.empty() ? "no IMU sample was recorded" : problem);
  }
  if (!problem.empty()) fail(exit_code, problem);
  const tracker::TrackerStats stats = tracker.stats();
  std::printf(
      "recorded %s: %.1f s, %llu IMU samples, %llu force samples, %llu frames (%llu saved), "
      "%llu poses; world %s; dropped %llu\n",
      o.out.c_str(), written.duration_s, static_cast<unsigned long long>(written.counts.imu),
      static_cast<unsigned long long>(written.counts.force),
      static_cast<unsigned long long>(written.counts.detections),
      static_cast<unsigned long long>(written.counts.frames),
      static_cast<unsigned long long>(written.counts.poses),
      stats.world_aligned ? "aligned" : "not aligned (the cube was never seen at rest)",
      static_cast<unsigned long long>(written.counts.dropped_imu + written.counts.dropped_force +
                                      written.counts.dropped_detections +
                                      written.counts.dropped_poses +
                                      written.counts.dropped_frames));
}

}  // namespace

void register_record(CLI::App& app) {
  auto o = std::make_shared<RecordOptions>();
  CLI::App* cmd = app.add_subcommand(
      "record",
      "Track a cube (real or --simulate) and record the session (IMU, force, camera, poses)");
  cmd->add_option("--device", o->device, "Device id or HOST:PORT (empty: the first free cube)");
  cmd->add_option("--target", o->targets, "Extra discovery target HOST:PORT (repeatable)");
  cmd->add_flag("--only-targets", o->only_targets, "Discover only at the --target addresses");
  cmd->add_option("--camera", o->camera, "Camera: /dev/videoN, N, URL, video file or image folder");
  cmd->add_option("--intrinsics", o->intrinsics_path, "Camera intrinsics (OpenCV YAML)");
  cmd->add_option("--cube", o->cube_path, "Cube model (JSON)")->capture_default_str();
  cmd->add_option("--out", o->out, "Session directory (created; must not exist or be empty)")
      ->required();
  cmd->add_option("--seconds", o->seconds, "Stop after this much IMU time (0: at Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--mode", o->mode, "Fusion mode of the live tracker")
      ->check(CLI::IsMember(fusion::fusion_mode_names()))
      ->capture_default_str();
  cmd->add_flag("--no-frames", o->no_frames, "Do not save the camera images (frames/)");
  cmd->add_option("--connect-timeout", o->connect_timeout_s,
                  "Give up when no sample arrived by then (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--simulate", o->simulate,
                  "Record a simulated cube with this motion (and ground truth): rest, slow, fast, "
                  "figure8, or script:FILE.csv (poses over time; --hold does not apply to it)")
      ->check(motion_check());
  add_simulation_options(*cmd, o->seed, o->grip, o->hold_s);
  cmd->add_flag("--no-camera", o->no_camera, "Simulation without a camera (IMU and force only)");
  cmd->add_option("--camera-fps", o->camera_fps, "Simulated camera frame rate")
      ->check(CLI::Range(1.0, 120.0))
      ->capture_default_str();
  add_camera_profile_option(*cmd, o->camera_profile);
  cmd->callback(command_callback("record", [o] { run_record(*o); }));
}

}  // namespace cubexr::tools

// `cubexr sim`: one or more simulated cubes on loopback until interrupted.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "core/protocol/device_id.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/sim/grip_profile.hpp"
#include "core/sim/motion.hpp"
#include "firmware/host/simulated_device.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"
#include "tools/sim_rig/sim_camera_server.hpp"

namespace cubexr::tools {
namespace {

struct SimOptions {
  std::string id = "02cbe0000001";
  int port = wire::kDefaultDevicePort;
  std::string bind = "127.0.0.1";
  std::string motion = "slow";
  uint64_t seed = 1;
  int rate_hz = 1000;
  std::string grip = "squeeze";
  int count = 1;
  double seconds = 0;
  bool imu_missing = false;
  bool mag_missing = false;
  // Rests, so that a tracker started at any time finds one to align its world with gravity in
  // (tracker.hpp): still at the start, then pause_for_s still after every pause_every_s of motion.
  double hold_s = 3.0;
  double pause_every_s = 10.0;  // 0: never pause
  double pause_for_s = 2.5;
  // The simulated camera (first cube only): MJPEG over HTTP, as a phone used as a camera.
  int camera_port = -1;  // < 0: no camera; 0: an ephemeral port
  double camera_fps = 30.0;
  std::string camera_bind = "127.0.0.1";
  std::string camera_profile = "webcam";  // what a user sees: a held cube on a webcam
  std::string intrinsics_path = std::string(CUBEXR_MANIFEST_DIR) + "/camera-default.yaml";
  std::string cube_path = std::string(CUBEXR_MANIFEST_DIR) + "/cube-default.json";
};

// Two 1 s ramps (SimulatedCube, pausing_motion.hpp) must fit in a move segment.
constexpr double kMinPauseEvery_s = 2.0;

int run_sim(const SimOptions& o) {
  const auto id = protocol::parse_device_id(o.id);
  if (!id) {
    std::fprintf(stderr,
                 "cubexr sim: --id '%s' is not a device id (12 hex digits, e.g. 02cbe0000001)\n",
                 o.id.c_str());
    return 2;
  }
  // Cube i gets id + i and port + i: neither may run past its last value (48-bit MAC, 16-bit
  // port) and wrap round onto another cube's id or a low port.
  constexpr uint64_t kLastDeviceId = 0xffffffffffffull;
  const auto extra = static_cast<uint64_t>(o.count - 1);
  if (*id > kLastDeviceId - extra) {
    std::cerr << "cubexr sim: --id " << o.id << " with --count " << o.count
              << ": cube i gets id + i, which runs past the last device id ffffffffffff; give "
                 "an id at most "
              << protocol::format_device_id(kLastDeviceId - extra) << "\n";
    return 2;
  }
  if (o.port != 0 && o.port + o.count - 1 > 65535) {
    std::cerr << "cubexr sim: --port " << o.port << " with --count " << o.count
              << ": cube i listens on port + i, which runs past 65535; give a port at most "
              << 65535 - (o.count - 1) << "\n";
    return 2;
  }
  std::string error;
  const auto bind = protocol::parse_endpoint(o.bind, 0, &error);
  if (!bind) {
    std::fprintf(stderr, "cubexr sim: --bind '%s': %s\n", o.bind.c_str(), error.c_str());
    return 2;
  }
  if (o.pause_every_s != 0.0 && o.pause_every_s < kMinPauseEvery_s) {
    std::fprintf(stderr,
                 "cubexr sim: --pause-every %g: must be 0 (never pause) or >= %g s (the cube eases "
                 "out of and into each rest over 1 s)\n",
                 o.pause_every_s, kMinPauseEvery_s);
    return 2;
  }
  install_interrupt_handler();
  std::vector<std::unique_ptr<fwhost::SimulatedDevice>> devices;
  for (int i = 0; i < o.count; ++i) {
    fwhost::SimulatedDeviceParams p;
    p.device_id = *id + static_cast<uint64_t>(i);
    p.bind_ip = bind->ip;
    p.port = o.port == 0 ? 0 : static_cast<uint16_t>(o.port + i);
    p.imu_rate_hz = static_cast<uint16_t>(o.rate_hz);
    p.cube.motion = o.motion;
    p.cube.seed = o.seed + static_cast<uint64_t>(i);
    p.cube.grip = o.grip;
    p.cube.start_hold_s = o.hold_s;
    p.cube.pause_every_s = o.pause_every_s;
    p.cube.pause_for_s = o.pause_for_s;
    p.imu_missing = o.imu_missing;
    p.mag_missing = o.mag_missing;
    p.name = "cubexr-sim-" + std::to_string(i);
    try {
      devices.push_back(std::make_unique<fwhost::SimulatedDevice>(p));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cubexr sim: cannot start simulated cube %d: %s\n", i, e.what());
      return 1;
    }
    devices.back()->start();
    std::printf("simulated cube %s listening on %s (motion %s, seed %llu, grip %s, %d Hz)\n",
                devices.back()->id_string().c_str(),
                protocol::to_string({bind->ip, devices.back()->port()}).c_str(), o.motion.c_str(),
                static_cast<unsigned long long>(p.cube.seed), o.grip.c_str(), o.rate_hz);
    if (i == 0) {
      if (sim::is_script_motion(o.motion)) {
        std::printf("  playing the script as written (no start hold, no pauses)\n");
      } else if (o.pause_every_s > 0.0 && o.pause_for_s > 0.0) {
        std::printf("  still for %g s, then %g s still after every %g s of motion\n", o.hold_s,
                    o.pause_for_s, o.pause_every_s);
      } else {
        std::printf("  still for %g s, then moving without pauses\n", o.hold_s);
      }
    }
  }
  std::unique_ptr<SimCameraServer> camera;
  if (o.camera_port >= 0 && !devices.empty()) {
    SimCameraParams cp;
    cp.fps = o.camera_fps;
    cp.bind_address = o.camera_bind;
    cp.port = static_cast<uint16_t>(o.camera_port);
    cp.intrinsics_path = o.intrinsics_path;
    cp.cube_path = o.cube_path;
    cp.camera_profile = o.camera_profile;
    try {
      camera = std::make_unique<SimCameraServer>(*devices.front(), cp);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cubexr sim: cannot start the simulated camera: %s\n", e.what());
      for (auto& d : devices) d->stop();
      return 4;
    }
    std::printf("simulated camera of %s: %s (%.0f fps, camera profile %s)\n",
                devices.front()->id_string().c_str(), camera->url().c_str(), o.camera_fps,
                o.camera_profile.c_str());
  }
  std::fflush(stdout);
  std::vector<wire::SessionState> last(devices.size(), wire::SessionState::kUnbound);
  const auto start = std::chrono::steady_clock::now();
  while (!sleep_or_interrupted(std::chrono::milliseconds(50))) {
    for (size_t i = 0; i < devices.size(); ++i) {
      const wire::SessionState s = devices[i]->state();
      if (s != last[i]) {
        std::printf("%s: %s -> %s\n", devices[i]->id_string().c_str(),
                    protocol::session_state_name(last[i]), protocol::session_state_name(s));
        std::fflush(stdout);
        last[i] = s;
      }
    }
    if (o.seconds > 0 &&
        std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(o.seconds)) {
      break;
    }
  }
  camera.reset();
  for (auto& d : devices) d->stop();
  return 0;
}

}  // namespace

void register_sim(CLI::App& app) {
  auto opts = std::make_shared<SimOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sim", "Run simulated cubes (firmware core on a simulated board, real UDP)");
  cmd->add_option("--id", opts->id, "Device id (MAC, 12 hex digits); cube i gets id + i")
      ->capture_default_str();
  cmd->add_option("--port", opts->port,
                  "UDP port (cube i on port + i; 0 = first free of 51730..51745)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--bind", opts->bind, "Address to listen on (0.0.0.0 to be found from the LAN)")
      ->capture_default_str();
  cmd->add_option("--motion", opts->motion,
                  "Ground-truth motion: rest, slow, fast, figure8, or script:FILE.csv (poses over "
                  "time, played as written: --hold and --pause-* do not apply; a grip_n column "
                  "replaces --grip)")
      ->check(motion_check())
      ->capture_default_str();
  cmd->add_option("--seed", opts->seed, "Seed of the motion, sensor errors and forces")
      ->capture_default_str();
  cmd->add_option("--rate", opts->rate_hz, "IMU sample rate in Hz (1000/(1+n))")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--grip", opts->grip, "Grip-force profile")
      ->check(CLI::IsMember(choices(sim::GripProfile::names())))
      ->capture_default_str();
  cmd->add_option("--count", opts->count, "Number of simulated cubes")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  cmd->add_option("--seconds", opts->seconds, "Stop after this long (0 = until Ctrl-C)");
  cmd->add_option("--camera-port", opts->camera_port,
                  "Serve the first cube's rendered camera view as MJPEG over HTTP on this port "
                  "(0: any free port; http://HOST:PORT/stream.mjpg)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--camera-fps", opts->camera_fps, "Simulated camera frame rate")
      ->check(CLI::Range(1.0, 240.0))
      ->capture_default_str();
  cmd->add_option("--camera-bind", opts->camera_bind, "Address the camera server listens on")
      ->capture_default_str();
  add_camera_profile_option(*cmd, opts->camera_profile);
  cmd->add_option("--intrinsics", opts->intrinsics_path,
                  "Simulated camera intrinsics (OpenCV YAML)")
      ->capture_default_str();
  cmd->add_option("--cube", opts->cube_path, "Cube model of the simulated cube (JSON)")
      ->capture_default_str();
  cmd->add_option("--hold", opts->hold_s, "The cube lies still this long first (s)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--pause-every", opts->pause_every_s,
                  "Seconds of motion between rests, each eased in and out over 1 s "
                  "(0 = never pause, else >= 2)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--pause-for", opts->pause_for_s,
                  "Seconds the cube lies still at each rest (the tracker needs >= 0.5 s)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_flag("--imu-missing", opts->imu_missing, "Simulate an MPU-9250 that does not answer");
  cmd->add_flag("--mag-missing", opts->mag_missing, "Simulate a missing AK8963");
  cmd->callback([opts] { throw CLI::RuntimeError(run_sim(*opts)); });
}

}  // namespace cubexr::tools

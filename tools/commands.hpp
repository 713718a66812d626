// The subcommands of the `cubexr` command line. Each register_* adds its subcommand, options and
// callback to the application; main() calls them and runs CLI11_PARSE. A failing command prints its
// reason on stderr and throws CLI::RuntimeError(code) (tools/command_failure.hpp), which
// CLI11_PARSE turns into the process exit code (the codes below; a command may name more of its
// own).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/protocol/discovery.hpp"

namespace CLI {
class App;
class Validator;
class Option;
}  // namespace CLI

namespace cubexr::protocol {
class DeviceClient;
}  // namespace cubexr::protocol

namespace cubexr::tools {

// Exit codes shared by the subcommands (0 is success).
inline constexpr int kExitNoSamples = 1;    // nothing received or read: no samples, nothing found
inline constexpr int kExitNoFrames = 1;     // no camera frame (or none with the cube)
inline constexpr int kExitNoDevice = 2;     // the device is not found or not answering
inline constexpr int kExitDeviceBound = 3;  // the device is bound to another host
inline constexpr int kExitBadInput = 4;     // bad arguments or files, socket errors

// cubexr sim [--id ID] [--port P] [--bind IP] [--motion NAME] [--seed N] [--rate HZ]
//            [--grip NAME] [--count N] [--seconds S] [--imu-missing] [--mag-missing]
//            [--camera-port P [--camera-fps F] [--camera-bind IP] [--intrinsics CAM.yaml]
//             [--cube MODEL.json]]
void register_sim(CLI::App& app);

// cubexr demo [--seconds S] [--motion NAME] [--grip NAME] [--seed N] [--hold S] [--rate HZ]
//             [--table-period S] [--full-scale N] [--out DIR] [--intrinsics CAM.yaml]
//             [--cube MODEL.json] [--runtime MANIFEST] [--probe PATH] [--layer
//             auto|build|installed]
//             [--json]   (tools/cmd_demo.cpp; exit 1 when the application never saw the cube)
void register_demo(CLI::App& app);

// cubexr discover [--timeout S] [--json] [--category C|H|S|G] [--target HOST:PORT]...
//                 [--only-targets] [--stop-after N]
void register_discover(CLI::App& app);

// cubexr stream [--device ID|HOST:PORT] [--seconds S] [--json] [--mode normal|extended|debug]
//               [--category C|H|S|G] [--target HOST:PORT]... [--only-targets]
//               [--connect-timeout S] [--imu-batch N]
void register_stream(CLI::App& app);

// cubexr attitude --input FILE.csv --output OUT.csv [--filter NAME] [--no-mag] [--params FILE.json]
void register_attitude(CLI::App& app);

// cubexr calibrate gyro|mag|accel [--device ID] [--input FILE.csv] [--plot FILE.png] [--out
// FILE.json]
//                  [--method ellipsoid|merayo|minmax] [--seconds S] [--coverage F] [--field-uT F]
//                  [--no-align] [--target HOST:PORT]... [--only-targets] [--connect-timeout S]
void register_calibrate(CLI::App& app);

// cubexr calibrate camera (--camera DEV | --images DIR) --board chessboard|charuco --cols N
//                  --rows N --square-m S [--marker-m M --dictionary D] --out CAM.yaml [--views N]
// Added to the `calibrate` command by register_calibrate (tools/calibrate_camera.cpp).
void register_calibrate_camera(CLI::App& calibrate);

// cubexr detect --intrinsics CAM.yaml --cube MODEL.json --output POSES.csv [--gamma G]
//               [--no-refine] IMAGE...
void register_detect(CLI::App& app);

// cubexr view [--camera DEV|FILE|URL|DIR] [--intrinsics CAM.yaml] [--cube MODEL.json]
//             [--frames N] [--snapshot FILE.png] [--no-window] [--gamma G]
void register_view(CLI::App& app);

// cubexr markers --cube MODEL.json --out FILE.pdf|png [--dpi N]   (tools/cmd_markers.cpp)
void register_markers(CLI::App& app);

// cubexr render --intrinsics CAM.yaml --cube MODEL.json --poses POSES.csv --out DIR ...
void register_render(CLI::App& app);

// cubexr calibrate force --device ID --weights-n 0,2,5,10 [--channel N|all] [--seconds-per-weight
// S]
//                  [--out FILE.json] [--no-prompt] [--target HOST:PORT]... [--only-targets]
//                  [--connect-timeout S]
// cubexr calibrate force --input FILE.csv (force_n,channel,volts) (--device ID | --out FILE.json)
//                  [--channel N|all] [--supply-v V] [--divider-ohm R]
// Added to the `calibrate` command by register_calibrate (tools/calibrate_force.cpp).
void register_calibrate_force(CLI::App& calibrate);

// cubexr fuse --imu IMU.csv --camera CAM.csv --output OUT.csv [--mode eskf|seed]
//             [--lever-arm X,Y,Z] [--stats]   (tools/cmd_fuse.cpp; OUT.csv has one row per IMU
//             row, `nan` before the fusion is valid; --stats prints FusionStats JSON on stdout)
void register_fuse(CLI::App& app);

// cubexr camsim --reference BROAD.csv --out CAM.csv [--rate 30] [--latency-ms 40] [--rot-deg 0.7]
//               [--pos-mm 2,8] [--drop 0.05] [--occlude 1.2,10|0] [--seed N] [--depth-axis X,Y,Z]
//               [--latency-jitter-ms J]   (tools/cmd_camsim.cpp)
void register_camsim(CLI::App& app);

// cubexr record (--device ID | --simulate MOTION [--seed N] [--grip G] [--hold S] [--no-camera])
//               [--camera DEV --intrinsics CAM.yaml] [--cube MODEL.json] --out DIR [--seconds S]
//               [--mode eskf|seed] [--no-frames]   (tools/cmd_record.cpp)
void register_record(CLI::App& app);

// cubexr replay --session DIR --output POSES.csv [--mode eskf|seed] [--redetect] [--stats]
//               (tools/cmd_replay.cpp)
void register_replay(CLI::App& app);

// cubexr register-camera --pairs PAIRS.csv [--offset X,Y,Z] [--config CONFIG.json --write] [--json]
//               (tools/cmd_register_camera.cpp; exit 1 when the pairs do not determine T_S_C)
void register_register_camera(CLI::App& app);

// cubexr puzzletime (--simulate [--autoplay | --motion M] | --device ID [--camera URL|DEV
//                   --intrinsics CAM.yaml]) [--input core|openxr] [--levels FILE] [--level N]
//                   [--exit-when-done] [--log FILE.csv] [--seconds S] [--no-window]
//                   [--screenshot FILE.png]
// cubexr puzzletime script --level N [--levels FILE] --out FILE.csv [--lead-in S]
//               (tools/cmd_puzzletime.cpp; exit 1 when --exit-when-done and the level was not
//               completed, 2 when the cube's input failed)
void register_puzzletime(CLI::App& app);

// cubexr studio: the motion-tracking studio window (marker / IMU / fused / grip modes, live plots,
// recording, guided calibrations) over a live or simulated cube (tools/cmd_studio.cpp).
void register_studio(CLI::App& app);

// Sends the default logger's output to stderr when it writes to stdout, so that stdout carries
// only the command's data (tables, JSON lines). Keeps the logger's level.
void keep_stdout_for_data();

// The discovery targets of --target HOST:PORT options; --only-targets keeps only those.
// Prints "cubexr <command>: bad --target ..." and throws CLI::RuntimeError(4) on a bad one.
protocol::DiscoveryTargets discovery_targets(const char* command,
                                             const std::vector<std::string>& targets,
                                             bool only_targets);

// Finds and binds the cube `device` (id or HOST:PORT) for `command` and leaves it bound, not yet
// streaming. Prints "cubexr <command>: <why>" on stderr and throws CLI::RuntimeError: 4 for
// bad arguments, 3 when another host holds the cube, 2 when it is not found or not answering.
std::unique_ptr<protocol::DeviceClient> connect_device(const char* command,
                                                       const std::string& device,
                                                       const std::vector<std::string>& targets,
                                                       bool only_targets, double timeout_s);

// "a,b,c" → exactly `count` finite numbers; else prints "cubexr <command>: <option> '<text>':
// expected <expected>" and throws CLI::RuntimeError(4).
std::vector<double> number_list(const char* command, const std::string& option,
                                const std::string& text, size_t count, const char* expected);

// CLI11 choices from a list of names.
std::vector<std::string> choices(const std::vector<std::string_view>& names);

// The check of a --motion option: a named motion or script:FILE.csv (sim::motion_name_error).
CLI::Validator motion_check();

// Whether a window can open: DISPLAY or WAYLAND_DISPLAY is set (without one highgui's Qt backend
// aborts the process, so the windowed commands check first and say so).
bool display_available();

// --seed, --grip and --hold of a command that simulates a cube (record, studio).
void add_simulation_options(CLI::App& cmd, uint64_t& seed, std::string& grip, double& hold_s);

// --camera-profile of a command with a simulated camera: a name of sim::camera_profile_names()
// (an unknown one is refused with the list).
CLI::Option* add_camera_profile_option(CLI::App& cmd, std::string& profile);

}  // namespace cubexr::tools

// `cubexr fuse`: runs a visuo-inertial fusion mode offline over an IMU recording (the columns of
// the BROAD sample, core/imu/imu_csv.hpp) and a camera stream (core/fusion/camera_csv.hpp: one
// row per delivered frame, the pose of the body M rigidly attached to the IMU, true at t_s,
// available from arrival_s on). Writes the fused pose of M, one row per IMU row, each estimated
// causally (core/fusion/offline_fusion.hpp); rows before the fusion is valid carry `nan`.
//
// Exit codes: 0 success; 1 the IMU file has no samples, or no camera pose falls within its time
// span (the output is written); 4 bad arguments, an unreadable or malformed input, or an
// unwritable output.
#include <json/value.h>
#include <json/writer.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/fusion/camera_csv.hpp"
#include "core/fusion/offline_fusion.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "core/imu/imu_csv.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
namespace {

constexpr int kExitNoOverlap = 1;

struct FuseOptions {
  std::string imu_path;
  std::string camera_path;
  std::string output_path;
  std::string mode = "eskf";
  std::string lever_arm;  // "X,Y,Z" (m); empty: unknown (estimated online from zero)
  bool stats = false;
};

Json::Value stats_json(const fusion::OfflineFusionResult& result, const std::string& mode) {
  const fusion::FusionStats& s = result.stats;
  size_t valid_rows = 0, position_valid_rows = 0;
  for (const bool v : result.valid) valid_rows += v ? 1 : 0;
  for (const bool v : result.position_valid) position_valid_rows += v ? 1 : 0;
  Json::Value root(Json::objectValue);
  root["mode"] = mode;
  root["rows"] = static_cast<Json::UInt64>(result.poses.size());
  root["valid_rows"] = static_cast<Json::UInt64>(valid_rows);
  root["position_valid_rows"] = static_cast<Json::UInt64>(position_valid_rows);
  root["camera_not_delivered"] = static_cast<Json::UInt64>(result.camera_not_delivered);
  root["imu_samples"] = static_cast<Json::UInt64>(s.imu_samples);
  root["imu_rejected"] = static_cast<Json::UInt64>(s.imu_rejected);
  root["camera_poses"] = static_cast<Json::UInt64>(s.camera_poses);
  root["camera_applied"] = static_cast<Json::UInt64>(s.camera_applied);
  root["camera_rejected_invalid"] = static_cast<Json::UInt64>(s.camera_rejected_invalid);
  root["camera_rejected_old"] = static_cast<Json::UInt64>(s.camera_rejected_old);
  root["camera_rejected_future"] = static_cast<Json::UInt64>(s.camera_rejected_future);
  root["camera_rejected_gate"] = static_cast<Json::UInt64>(s.camera_rejected_gate);
  root["camera_position_resets"] = static_cast<Json::UInt64>(s.camera_position_resets);
  root["reinitialisations"] = static_cast<Json::UInt64>(s.reinitialisations);
  root["camera_returns"] = static_cast<Json::UInt64>(s.camera_returns);
  root["bound_resets"] = static_cast<Json::UInt64>(s.bound_resets);
  root["clock_jumps"] = static_cast<Json::UInt64>(s.clock_jumps);
  return root;
}

// The first and last finite t_s, or nullopt when there is none.
template <typename Row>
std::optional<std::pair<double, double>> finite_time_span(const std::vector<Row>& rows) {
  std::optional<std::pair<double, double>> span;
  for (const Row& row : rows) {
    if (!std::isfinite(row.t_s)) continue;
    if (!span) span = std::make_pair(row.t_s, row.t_s);
    span->first = std::min(span->first, row.t_s);
    span->second = std::max(span->second, row.t_s);
  }
  return span;
}

// Camera poses all before or after the IMU recording (another clock, another session) leave the
// fusion without a position: every output row NaN. That is a mistake to report, not a result;
// the output is written all the same. An empty camera file is a run without camera, and fine.
void require_overlap(const FuseOptions& o, const std::vector<imu::ImuCsvRow>& imu_rows,
                     const std::vector<fusion::CameraCsvRow>& camera_rows) {
  if (camera_rows.empty()) return;
  const auto imu_span = finite_time_span(imu_rows);
  const auto camera_span = finite_time_span(camera_rows);
  const bool overlap = imu_span && camera_span && camera_span->first <= imu_span->second &&
                       camera_span->second >= imu_span->first;
  if (overlap) return;
  std::ostringstream message;
  message << "warning: no camera pose of " << o.camera_path << " falls within the IMU recording "
          << o.imu_path;
  if (imu_span) message << " (t_s " << imu_span->first << " to " << imu_span->second << " s)";
  if (camera_span) {
    message << "; the camera's t_s run from " << camera_span->first << " to " << camera_span->second
            << " s";
  } else {
    message << "; the camera has no finite t_s";
  }
  message << ": the output has no camera position (are both on the same clock?)";
  fail(kExitNoOverlap, message.str());
}

void run_fuse(const FuseOptions& o) {
  fusion::FusionSetup setup;
  if (!o.lever_arm.empty()) {
    const std::vector<double> v =
        number_list("fuse", "--lever-arm", o.lever_arm, 3, "X,Y,Z (three finite numbers, metres)");
    setup.T_I_M.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    setup.lever_arm_known = true;
  } else {
    setup.lever_arm_known = false;
  }
  std::unique_ptr<fusion::PoseFusion> fusion;
  try {
    fusion = fusion::make_pose_fusion(o.mode, setup);
  } catch (const std::invalid_argument& e) {
    fail(kExitBadInput, e.what());
  }

  std::vector<imu::ImuCsvRow> imu_rows;
  try {
    imu_rows = imu::read_imu_csv(o.imu_path);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("cannot read --imu: ") + e.what());
  }
  if (imu_rows.empty()) fail(kExitNoSamples, o.imu_path + ": no samples");
  std::vector<fusion::CameraCsvRow> camera_rows;
  try {
    camera_rows = fusion::read_camera_csv(o.camera_path);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("cannot read --camera: ") + e.what());
  }

  const fusion::OfflineFusionResult result =
      fusion::run_offline_fusion(*fusion, imu_rows, camera_rows);
  try {
    fusion::write_pose_csv(o.output_path, result.poses);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("cannot write --output: ") + e.what());
  }
  if (o.stats) {
    Json::StreamWriterBuilder builder;
    builder["indentation"] = "";
    std::cout << Json::writeString(builder, stats_json(result, o.mode)) << "\n";
  }
  require_overlap(o, imu_rows, camera_rows);
}

}  // namespace

void register_fuse(CLI::App& app) {
  auto options = std::make_shared<FuseOptions>();
  const std::vector<std::string>& modes = fusion::fusion_mode_names();
  CLI::App* cmd = app.add_subcommand(
      "fuse",
      "Fuse an IMU recording with a camera pose stream offline (causally): the pose of the "
      "camera-tracked body, one row per IMU row");
  cmd->add_option("--imu", options->imu_path,
                  "IMU CSV: t_s, gyr_* (rad/s), acc_* (m/s^2), mag_* (uT); other columns ignored")
      ->required();
  cmd->add_option("--camera", options->camera_path,
                  "Camera CSV: t_s,arrival_s,px,py,pz,qw,qx,qy,qz — the pose of the body in W, "
                  "true at t_s (exposure), usable from arrival_s on")
      ->required();
  cmd->add_option("--output", options->output_path,
                  "CSV to write: t_s,px,py,pz,qw,qx,qy,qz, one row per IMU row; rows before the "
                  "fusion is valid have nan in all pose fields")
      ->required();
  cmd->add_option("--mode", options->mode, "Fusion mode")
      ->check(CLI::IsMember(modes))
      ->capture_default_str();
  cmd->add_option("--lever-arm", options->lever_arm,
                  "Known position X,Y,Z (m) of the body's origin in the IMU frame (write "
                  "--lever-arm=-0.1,0,0 for a negative first value); without it the lever arm "
                  "is estimated online, starting from zero");
  cmd->add_flag("--stats", options->stats,
                "Print the fusion's input counters as one JSON object on stdout");
  cmd->callback(command_callback("fuse", [options] { run_fuse(*options); }));
}

}  // namespace cubexr::tools

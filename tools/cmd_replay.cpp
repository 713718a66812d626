// `cubexr replay`: runs a recorded session (core/tracker/session_format.hpp) through the
// tracker's pipeline again, offline and deterministically (core/tracker/session_replay.hpp), and
// writes one pose row per IMU sample (the columns of the session's poses.csv). The same session
// and options give the same file, byte for byte.
//
//   cubexr replay --session DIR --output POSES.csv [--mode seed|eskf] [--redetect] [--stats]
//
// Exit codes: 0 success (warnings on stderr: a session marked incomplete, files shorter than
// session.json counts, frames missing for --redetect); 1 the session has no IMU sample; 4 bad
// arguments, a malformed session (the message names the file and line or key), --redetect
// without frames/, or an output that cannot be written.
#include <json/value.h>
#include <json/writer.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "core/fusion/pose_fusion.hpp"
#include "core/tracker/session_replay.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
namespace {

struct ReplayOptionsCli {
  std::string session;
  std::string output;
  std::string mode;  // empty: the session's
  bool redetect = false;
  bool stats = false;
};

Json::Value stats_json(const tracker::ReplayResult& r, const std::string& mode) {
  const tracker::TrackerStats& s = r.stats;
  Json::Value root(Json::objectValue);
  root["mode"] = mode;
  root["imu_samples"] = static_cast<Json::UInt64>(r.imu_samples);
  root["rows"] = static_cast<Json::UInt64>(r.snapshots);
  root["detections"] = static_cast<Json::UInt64>(r.detections);
  root["redetected"] = static_cast<Json::UInt64>(r.redetected);
  root["frames_missing"] = static_cast<Json::UInt64>(r.frames_missing);
  root["world_aligned"] = s.world_aligned;
  root["camera_to_fusion"] = static_cast<Json::UInt64>(s.camera_to_fusion);
  root["camera_applied"] = static_cast<Json::UInt64>(s.camera_applied);
  root["occlusions"] = static_cast<Json::UInt64>(s.occlusions);
  root["reacquisitions"] = static_cast<Json::UInt64>(s.reacquisitions);
  root["times_lost"] = static_cast<Json::UInt64>(s.times_lost);
  root["imu_gaps"] = static_cast<Json::UInt64>(s.imu_gaps);
  const fusion::FusionStats& f = s.fusion;
  Json::Value fusion(Json::objectValue);
  fusion["imu_samples"] = static_cast<Json::UInt64>(f.imu_samples);
  fusion["imu_rejected"] = static_cast<Json::UInt64>(f.imu_rejected);
  fusion["camera_poses"] = static_cast<Json::UInt64>(f.camera_poses);
  fusion["camera_applied"] = static_cast<Json::UInt64>(f.camera_applied);
  fusion["camera_rejected_invalid"] = static_cast<Json::UInt64>(f.camera_rejected_invalid);
  fusion["camera_rejected_old"] = static_cast<Json::UInt64>(f.camera_rejected_old);
  fusion["camera_rejected_future"] = static_cast<Json::UInt64>(f.camera_rejected_future);
  fusion["camera_rejected_gate"] = static_cast<Json::UInt64>(f.camera_rejected_gate);
  fusion["camera_position_resets"] = static_cast<Json::UInt64>(f.camera_position_resets);
  fusion["reinitialisations"] = static_cast<Json::UInt64>(f.reinitialisations);
  fusion["camera_returns"] = static_cast<Json::UInt64>(f.camera_returns);
  fusion["bound_resets"] = static_cast<Json::UInt64>(f.bound_resets);
  fusion["knocks"] = static_cast<Json::UInt64>(f.knocks);
  fusion["clock_jumps"] = static_cast<Json::UInt64>(f.clock_jumps);
  root["fusion"] = fusion;
  return root;
}

void run_replay(const ReplayOptionsCli& o) {
  keep_stdout_for_data();
  std::FILE* out = std::fopen(o.output.c_str(), "w");
  if (!out) fail(kExitBadInput, "--output '" + o.output + "': cannot create");
  std::string buffer;
  buffer.reserve(1 << 16);
  buffer.append(tracker::poses_csv_header());
  buffer.push_back('\n');
  bool write_failed = false;
  const auto flush = [&] {
    if (!buffer.empty() && std::fwrite(buffer.data(), 1, buffer.size(), out) != buffer.size()) {
      write_failed = true;
    }
    buffer.clear();
  };
  tracker::ReplayOptions options;
  options.fusion_mode = o.mode;
  options.redetect = o.redetect;
  tracker::ReplayResult result;
  try {
    result = tracker::replay_session(o.session, options, [&](const tracker::PoseSnapshot& s) {
      tracker::append_pose_row(buffer, s);
      if (buffer.size() >= (1u << 15)) flush();
    });
  } catch (const std::exception& e) {
    std::fclose(out);
    std::remove(o.output.c_str());  // no half-written output that looks like a result
    fail(kExitBadInput, e.what());
  }
  flush();
  if (std::fclose(out) != 0 || write_failed)
    fail(kExitBadInput, "--output '" + o.output + "': write failed");
  for (const std::string& warning : result.warnings)
    std::cerr << "cubexr replay: warning: " << warning << "\n";
  if (result.imu_samples == 0) fail(kExitNoSamples, o.session + ": the session has no IMU sample");
  if (o.stats) {
    Json::StreamWriterBuilder writer;
    writer["indentation"] = "";
    const std::string mode = o.mode.empty() ? result.info.tracker.fusion_mode : o.mode;
    std::cout << Json::writeString(writer, stats_json(result, mode)) << "\n";
  }
}

}  // namespace

void register_replay(CLI::App& app) {
  auto o = std::make_shared<ReplayOptionsCli>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "Run a recorded session through the tracker again (deterministic) and write its poses");
  cmd->add_option("--session", o->session, "Session directory (cubexr record)")->required();
  cmd->add_option("--output", o->output, "Poses CSV, one row per IMU sample")->required();
  cmd->add_option("--mode", o->mode, "Fusion mode (default: the session's)")
      ->check(CLI::IsMember(fusion::fusion_mode_names()));
  cmd->add_flag("--redetect", o->redetect,
                "Measure the saved frames again instead of the recorded detections");
  cmd->add_flag("--stats", o->stats, "Print the replay's counters as JSON on stdout");
  cmd->callback(command_callback("replay", [o] { run_replay(*o); }));
}

}  // namespace cubexr::tools

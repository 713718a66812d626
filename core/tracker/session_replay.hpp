// Replays a recorded session (session_format.hpp) through the tracker's own pipeline
// (TrackerCore), on one thread, in the order the live tracker received the events (after_imu):
// the same session gives the same poses, bit for bit, on every run and every machine with the
// same build. One snapshot per IMU sample (the live tracker published one per batch).
//
// The session's configuration snapshot is used, not this machine's: its tracker parameters, its
// calibration (none if it had none), its cube model and intrinsics. The fusion mode can be
// overridden (compare seed and ESKF on the same recording), and the camera frames can be
// measured again (redetect: after a detector change) instead of using the recorded detections.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/tracker/camera_input.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "core/tracker/session_format.hpp"
#include "core/tracker/tracker_types.hpp"

namespace cubexr::tracker {

struct ReplayOptions {
  // fusion::fusion_mode_names(); empty: the session's.
  std::string fusion_mode;
  // Measure frames/ with a CubeDetector (the session's intrinsics and model; the replayed
  // estimate as the tracking prior) instead of reading detections.csv. A frame that was not
  // saved keeps its recorded detection.
  bool redetect = false;
  DetectorCameraInput::Params camera;
};

struct ReplayResult {
  SessionInfo info;
  uint64_t imu_samples = 0;
  uint64_t snapshots = 0;
  uint64_t detections = 0;
  uint64_t redetected = 0;        // frames measured again (redetect)
  uint64_t frames_missing = 0;    // redetect: detections whose frame was not saved
  TrackerStats stats;             // the fusion thread's counters at the end
  // What the replay could do but the user should know, each naming the file: a session marked
  // incomplete, a file with fewer (or more) rows than session.json counts, frames missing.
  std::vector<std::string> warnings;
};

// Throws SessionFormatError for a malformed session (naming the file, line or key), a
// --redetect without frames/ (naming it), and std::invalid_argument for a bad fusion mode. A
// session shorter than session.json says is replayed as far as it goes, with a warning.
ReplayResult replay_session(const std::filesystem::path& dir, const ReplayOptions& options,
                            const std::function<void(const PoseSnapshot&)>& on_snapshot);

}  // namespace cubexr::tracker

// A recorded session (CONVENTIONS.md): one directory holding what a tracker received and what it
// published, complete enough that a replay (session_replay.hpp) reproduces the tracker's run.
//
//   session.json    metadata and configuration snapshot (SessionInfo below)
//   imu.csv         every IMU sample as received, raw (before calibration)
//   force.csv       every force sample
//   detections.csv  every camera frame's cube measurement, in the camera frame C
//   link.csv        the link's state changes
//   poses.csv       every published snapshot
//   frames/         the camera images (PNG, lossless) with times.csv (name,t_s: the exposure on
//                   the host clock; core/vision/image_folder_source.hpp reads the folder)
//   camera.yaml     the camera intrinsics (OpenCV YAML), when there is a camera
//   cube.json       the cube model
//   truth.csv       simulated sessions: the true pose and grip at every IMU sample
//
// session.json is written when the recording starts (its "incomplete" key says it has not
// finished) and replaced whole at its end with the counts, so a recording cut short (a full
// disk, a crash) still leaves a session a replay reads. The counts are the rows the files hold:
// a file shorter than its count was cut after the recording (a replay warns).
//
// Times are host steady-clock nanoseconds (`host_ns`, exact integers); `t_s` repeats them in
// seconds for plotting and for `cubexr fuse` (imu.csv has the BROAD column names). Doubles are
// written with 17 significant digits, so a file read back gives the very same numbers.
//
// Ordering: `after_imu` in force.csv, detections.csv and link.csv is the number of IMU samples the
// tracker had received when the event reached it: a replay interleaves the streams as the live
// tracker did.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/imu/calibration_store.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/samples.hpp"
#include "core/tracker/camera_input.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "core/tracker/tracker_types.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::tracker {

inline constexpr const char* kSessionJson = "session.json";
inline constexpr const char* kSessionImu = "imu.csv";
inline constexpr const char* kSessionForce = "force.csv";
inline constexpr const char* kSessionDetections = "detections.csv";
inline constexpr const char* kSessionLink = "link.csv";
inline constexpr const char* kSessionPoses = "poses.csv";
inline constexpr const char* kSessionTruth = "truth.csv";
inline constexpr const char* kSessionFrames = "frames";
inline constexpr const char* kSessionIntrinsics = "camera.yaml";
inline constexpr const char* kSessionCube = "cube.json";

// errno's text ("No space left on device"); 0 (a short write without one): "write failed".
std::string os_error_text(int error);

class SessionFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The simulation a simulated session was recorded from.
struct SessionSimulation {
  std::string motion;
  uint64_t seed = 0;
  std::string grip;
  Eigen::Isometry3d T_C_W =
      Eigen::Isometry3d::Identity();  // the simulated camera in the motion's W
};

struct SessionCounts {
  uint64_t imu = 0, force = 0, detections = 0, link = 0, poses = 0, frames = 0, truth = 0;
  // Lost by the recorder (its queues full: the disk could not keep up); a complete session has 0.
  uint64_t dropped_imu = 0, dropped_force = 0, dropped_detections = 0, dropped_poses = 0,
           dropped_frames = 0;
};

struct SessionInfo {
  static constexpr int kVersion = 1;

  std::string created_utc;        // ISO 8601
  std::string source = "device";  // "device" or "simulation"
  // The device's Hello; `device_after_imu`: IMU samples received before the tracker knew it.
  bool has_device = false;
  protocol::DeviceInfo device;
  uint64_t device_after_imu = 0;
  // The calibration the tracker applied (a replay applies the same, whatever the machine holds).
  std::optional<imu::ImuCalibration> calibration;
  TrackerParams tracker;  // the parameters stored: see write_session_info
  // The camera: its source spec, intrinsics (camera.yaml) and whether frames/ holds its images.
  bool has_camera = false;
  std::string camera_source;
  std::optional<vision::CameraIntrinsics> intrinsics;
  bool has_frames = false;
  vision::CubeModel model = vision::CubeModel::default_model();  // cube.json
  std::optional<SessionSimulation> simulation;
  SessionCounts counts;
  double duration_s = 0.0;
  // Empty for a recording that finished; otherwise why it is not complete (still recording, or
  // the write error that stopped it): the files hold the events up to there.
  std::string incomplete;
};

// session.json (+ camera.yaml, cube.json) into `dir`. Throws SessionFormatError naming the file.
void write_session_info(const std::filesystem::path& dir, const SessionInfo& info);
// session.json alone, replacing the previous one whole (written beside it, then renamed): a
// failed write leaves the previous file. Throws SessionFormatError naming the file and the OS
// error.
void write_session_json(const std::filesystem::path& dir, const SessionInfo& info);
// The current UTC time as ISO 8601 (created_utc).
std::string utc_now_iso8601();
// Throws SessionFormatError naming the file, the key and the expectation (unknown keys, wrong
// types, an unsupported version, a missing file).
SessionInfo read_session_info(const std::filesystem::path& dir);

// ---- rows ----

struct ForceRecord {
  protocol::ForceSample sample;
  uint64_t after_imu = 0;
};
struct DetectionRecord {
  CameraObservation observation;
  uint64_t after_imu = 0;
};
struct LinkRecord {
  int64_t t_ns = 0;
  protocol::LinkState link = protocol::LinkState::kIdle;
  uint64_t after_imu = 0;
};
struct TruthRecord {
  int64_t t_ns = 0;
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();  // the motion's W
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();  // the simulated camera's C
  double grip_force_n = 0.0;
  std::array<double, 3> channel_force_n{0.0, 0.0, 0.0};
};

// Header lines (no newline) and rows appended to `out` (with the newline). Allocation-free once
// `out` has grown.
const char* imu_csv_header();
void append_imu_row(std::string& out, const protocol::ImuSample& s);
const char* force_csv_header();
void append_force_row(std::string& out, const ForceRecord& r);
const char* detections_csv_header();
void append_detection_row(std::string& out, const DetectionRecord& r);
const char* link_csv_header();
void append_link_row(std::string& out, const LinkRecord& r);
const char* poses_csv_header();
void append_pose_row(std::string& out, const PoseSnapshot& s);
const char* truth_csv_header();
void append_truth_row(std::string& out, const TruthRecord& r);

// Readers: columns by header name (extra columns ignored). Throw SessionFormatError
// "file:line: column 'x': ..." for a missing column or a malformed value.
std::vector<protocol::ImuSample> read_imu_records(const std::filesystem::path& path);
std::vector<ForceRecord> read_force_records(const std::filesystem::path& path);
std::vector<DetectionRecord> read_detection_records(const std::filesystem::path& path);
std::vector<LinkRecord> read_link_records(const std::filesystem::path& path);
std::vector<TruthRecord> read_truth_records(const std::filesystem::path& path);

// "streaming" <-> LinkState (protocol::to_string names); nullopt for an unknown name.
std::optional<protocol::LinkState> parse_link_state(std::string_view name);

}  // namespace cubexr::tracker

#include "core/tracker/session_replay.hpp"

#include <cinttypes>
#include <cstdio>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "core/tracker/tracker_core.hpp"
#include "core/vision/cube_detector.hpp"

namespace cubexr::tracker {

namespace {

// Redetect: frame k of the session, measured with the replayed estimate as the prior.
class Redetector {
 public:
  Redetector(const std::filesystem::path& dir, const SessionInfo& info,
             const DetectorCameraInput::Params& params)
      : frames_(dir / kSessionFrames),
        params_(params),
        detector_(info.model, *info.intrinsics, params.detector) {}

  // False when frame `observation.frame_index` was not saved (the observation stays as is).
  bool measure(const PoseSnapshot& latest, double horizon_s, CameraObservation& observation) {
    char name[32];
    std::snprintf(name, sizeof name, "%08" PRIu64 ".png", observation.frame_index);
    const std::filesystem::path path = frames_ / name;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return false;
    image_ = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    if (image_.empty()) throw SessionFormatError(path.string() + ": not a readable image");
    std::optional<Eigen::Isometry3d> prior;
    std::optional<vision::ExposureMotion> motion;
    if (params_.use_prediction) {
      if (const auto p = predict_in_camera(latest, observation.t_exposure_ns, horizon_s)) {
        prior = p->T_C_B;
        if (params_.exposure_s > 0.0) motion = exposure_motion(*p, params_.exposure_s);
      }
    }
    set_measurement(detector_.detect(image_, prior, std::nullopt, motion), observation);
    return true;
  }

 private:
  std::filesystem::path frames_;
  DetectorCameraInput::Params params_;
  vision::CubeDetector detector_;
  cv::Mat image_;
};

// "DIR/imu.csv: 3000 rows, but session.json has counts.imu 5001: ..." when they differ.
void compare_with_count(const std::filesystem::path& file, size_t rows, const char* key,
                        uint64_t counted, std::vector<std::string>& warnings) {
  if (rows == counted) return;
  const std::string why = rows < counted
                              ? "the file is shorter than recorded (cut after the recording?); "
                                "the replay covers the rows it has"
                              : "session.json was not rewritten at the end of the recording";
  warnings.push_back(file.string() + ": " + std::to_string(rows) +
                     " rows, but session.json has counts." + key + " " + std::to_string(counted) +
                     ": " + why);
}

// --redetect needs the saved frames: an error naming what is missing.
void check_redetect_inputs(const std::filesystem::path& dir, const SessionInfo& info) {
  if (!info.has_frames) {
    throw SessionFormatError((dir / kSessionJson).string() +
                             ": the session saved no frames (camera.frames false): --redetect "
                             "has nothing to measure");
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(dir / kSessionFrames, ec)) {
    throw SessionFormatError((dir / kSessionFrames).string() +
                             ": no such directory (--redetect measures the saved frames, and "
                             "session.json's camera.frames says they were saved)");
  }
  if (!info.intrinsics) {
    throw SessionFormatError((dir / kSessionJson).string() +
                             ": no camera intrinsics (camera.intrinsics_file)");
  }
}

}  // namespace

ReplayResult replay_session(const std::filesystem::path& dir, const ReplayOptions& options,
                            const std::function<void(const PoseSnapshot&)>& on_snapshot) {
  ReplayResult result;
  result.info = read_session_info(dir);
  const SessionInfo& info = result.info;
  const std::vector<protocol::ImuSample> imu = read_imu_records(dir / kSessionImu);
  const std::vector<ForceRecord> force = read_force_records(dir / kSessionForce);
  std::vector<DetectionRecord> detections = read_detection_records(dir / kSessionDetections);
  const std::vector<LinkRecord> links = read_link_records(dir / kSessionLink);
  auto check_order = [&](const auto& rows, const char* file) {
    for (size_t i = 1; i < rows.size(); ++i) {
      if (rows[i].after_imu < rows[i - 1].after_imu) {
        throw SessionFormatError((dir / file).string() + ":" + std::to_string(i + 2) +
                                 ": after_imu decreases (the rows are not in the order received)");
      }
    }
  };
  check_order(force, kSessionForce);
  check_order(detections, kSessionDetections);
  check_order(links, kSessionLink);

  std::unique_ptr<Redetector> redetector;
  if (options.redetect) {
    check_redetect_inputs(dir, info);
    redetector = std::make_unique<Redetector>(dir, info, options.camera);
  }
  if (!info.incomplete.empty()) {
    result.warnings.push_back((dir / kSessionJson).string() +
                              ": the recording is incomplete: " + info.incomplete);
  }
  compare_with_count(dir / kSessionImu, imu.size(), "imu", info.counts.imu, result.warnings);
  compare_with_count(dir / kSessionForce, force.size(), "force", info.counts.force,
                     result.warnings);
  compare_with_count(dir / kSessionDetections, detections.size(), "detections",
                     info.counts.detections, result.warnings);
  compare_with_count(dir / kSessionLink, links.size(), "link", info.counts.link, result.warnings);

  TrackerParams params = info.tracker;
  if (!options.fusion_mode.empty()) params.fusion_mode = options.fusion_mode;
  params.load_device_calibration = false;  // the session's calibration, not this machine's
  TrackerCore core(params, info.model, info.calibration);

  // The link as the live tracker last saw it: idle until the first recorded change; a session
  // without link records streamed throughout.
  protocol::LinkState link =
      links.empty() ? protocol::LinkState::kStreaming : protocol::LinkState::kIdle;
  size_t next_force = 0, next_detection = 0, next_link = 0;
  bool device_set = false;
  PoseSnapshot latest;
  const auto events_up_to = [&](uint64_t received) {
    if (info.has_device && !device_set && info.device_after_imu <= received) {
      core.set_device(info.device);
      device_set = true;
    }
    while (next_force < force.size() && force[next_force].after_imu <= received) {
      core.add_force(force[next_force++].sample);
    }
    while (next_detection < detections.size() && detections[next_detection].after_imu <= received) {
      CameraObservation& observation = detections[next_detection++].observation;
      if (redetector) {
        if (redetector->measure(latest, params.predict_horizon_s, observation)) {
          ++result.redetected;
        } else {
          ++result.frames_missing;
        }
      }
      core.add_observation(observation);
      ++result.detections;
    }
    while (next_link < links.size() && links[next_link].after_imu <= received) {
      link = links[next_link++].link;
    }
    core.apply_pending();
  };

  // Sample k, then what arrived before sample k + 1, then the snapshot: the live tracker too
  // handles the events of a loop iteration before it publishes.
  events_up_to(0);
  for (uint64_t k = 0; k < imu.size(); ++k) {
    core.add_imu(imu[k]);
    core.apply_pending();
    events_up_to(k + 1);
    latest = core.snapshot(link);
    ++result.snapshots;
    if (on_snapshot) on_snapshot(latest);
  }
  result.imu_samples = imu.size();
  result.stats = core.stats();
  if (result.frames_missing > 0) {
    result.warnings.push_back(
        (dir / kSessionFrames).string() + ": " + std::to_string(result.frames_missing) + " of " +
        std::to_string(result.detections) +
        " detections have no saved frame (their recorded measurement is used)");
  }
  return result;
}

}  // namespace cubexr::tracker

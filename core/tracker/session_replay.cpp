#include "core/tracker/session_replay.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cinttypes>
#include <cstdio>
#include <memory>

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
    if (params_.use_prediction) prior = predict_T_C_B(latest, observation.t_exposure_ns, horizon_s);
    set_measurement(detector_.detect(image_, prior), observation);
    return true;
  }

 private:
  std::filesystem::path frames_;
  DetectorCameraInput::Params params_;
  vision::CubeDetector detector_;
  cv::Mat image_;
};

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
    if (!info.has_frames) {
      throw SessionFormatError((dir / kSessionJson).string() + ": the session saved no frames (camera.frames false)");
    }
    if (!info.intrinsics) {
      throw SessionFormatError((dir / kSessionJson).string() + ": no camera intrinsics (camera.intrinsics_file)");
    }
    redetector = std::make_unique<Redetector>(dir, info, options.camera);
  }

  TrackerParams params = info.tracker;
  if (!options.fusion_mode.empty()) params.fusion_mode = options.fusion_mode;
  params.load_device_calibration = false;  // the session's calibration, not this machine's
  TrackerCore core(params, info.model, info.calibration);

  // The link as the live tracker last saw it: idle until the first recorded change; a session
  // without link records streamed throughout.
  protocol::LinkState link = links.empty() ? protocol::LinkState::kStreaming : protocol::LinkState::kIdle;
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
  return result;
}

}  // namespace cubexr::tracker

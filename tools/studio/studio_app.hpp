// `cubexr studio` without its window: the cube (a simulated one in this process, or a real one
// with its camera), the tracker, the feed to the window thread, the state the modes show, the
// one-key recording (a session in the #5 format) and the guided calibration in progress. The
// command line drives it from a highgui window (keys, clicks) and shows render(); the tests drive
// it directly.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "core/tracker/session_recorder.hpp"
#include "core/tracker/tracker.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "tools/sim_rig/sim_rig.hpp"
#include "tools/studio/calibration_guide.hpp"
#include "tools/studio/camera_calibration_guide.hpp"
#include "tools/studio/studio_feed.hpp"
#include "tools/studio/studio_state.hpp"
#include "tools/studio/studio_view.hpp"

namespace cubexr::tools::studio {

struct StudioAppParams {
  // A simulated cube (SimRig: the firmware core over loopback UDP and its rendered MJPEG camera)
  // when `simulate` is set; else the device and camera below.
  std::optional<SimRigParams> simulate;
  std::string device;           // id or HOST:PORT (empty: the first free cube)
  std::string camera;           // /dev/videoN, URL, file, folder; empty: no camera
  std::string intrinsics_path;  // required with a camera (the simulation's own otherwise)
  std::string cube_path;        // the cube model
  tracker::TrackerParams tracker;
  // Recordings go to record_root/studio-<UTC time>, camera calibrations to
  // record_root/camera-<UTC time>.yaml.
  std::filesystem::path record_root = ".";
  vision::CameraCalibrationParams board;  // the board of the camera calibration
  Mode mode = Mode::kFused;
};

class StudioApp {
 public:
  // Starts the cube (if simulated), the tracker and its camera. Throws std::runtime_error /
  // std::invalid_argument naming what could not be opened (a file, the camera, a port).
  explicit StudioApp(const StudioAppParams& params);
  // Stops a recording (saved) and a calibration (dropped), then the tracker and the cube.
  ~StudioApp();
  StudioApp(const StudioApp&) = delete;
  StudioApp& operator=(const StudioApp&) = delete;

  // One window frame: drains the feed, advances the calibration, updates the recording status.
  void step();
  cv::Mat render(int width_px = 1600, int height_px = 900) const;

  void set_mode(Mode mode) { mode_ = mode; }
  Mode mode() const { return mode_; }
  // A key from the window (highgui's code); false for a key it does not use. q/Esc are the
  // caller's.
  bool handle_key(int key);

  // Recording: start() into a new directory (returns it), stop() saves it.
  std::filesystem::path start_recording();
  void stop_recording();
  bool recording() const { return recorder_ != nullptr; }
  const RecordingStatus& recording_status() const { return recording_; }

  // One guided calibration at a time: starting one drops the one in progress.
  void start_calibration(CalibrationKind kind);
  // Throws nothing: without a camera the status line says so.
  void start_camera_calibration();
  void cancel_calibration();
  const CalibrationGuide* calibration() const { return calibration_.get(); }
  const CameraCalibrationGuide* camera_calibration() const { return camera_calibration_.get(); }

  const StudioState& state() const { return state_; }
  const tracker::Tracker& tracker() const { return *tracker_; }
  std::string describe_source() const { return source_; }
  const SimRig* rig() const { return rig_.get(); }

 private:
  StudioAppParams params_;
  Mode mode_;
  vision::CubeModel model_;
  std::optional<vision::CameraIntrinsics> intrinsics_;
  std::string source_;
  std::unique_ptr<SimRig> rig_;
  StudioFeed feed_;
  StudioState state_;
  std::unique_ptr<tracker::Tracker> tracker_;
  FrameView frame_;
  std::unique_ptr<tracker::SessionRecorder> recorder_;
  std::unique_ptr<FrameSink> recorder_frames_;
  RecordingStatus recording_;
  std::unique_ptr<CalibrationGuide> calibration_;
  std::unique_ptr<CameraCalibrationGuide> camera_calibration_;
};

}  // namespace cubexr::tools::studio

// The studio's window image, drawn from what the window's thread holds (a pure function: the
// tests render it without a display). Layout:
//   top bar      the title, the four mode tabs (keys 1-4; the active one filled), the recording
//                indicator
//   left         the camera image with the detected markers and the mode's virtual cube drawn over
//                the real one (marker: the frame's own pose; imu: the IMU-only attitude at the last
//                camera position; fused / grip: the tracker's pose predicted to the frame's
//                exposure), the grip gauges in grip mode; below it the tracker's state and figures,
//                the guided calibration in progress, the keys
//   right        the mode's live plots (core/plot)
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/tracker/tracker_types.hpp"
#include "core/vision/camera_calibration.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "tools/studio/studio_feed.hpp"
#include "tools/studio/studio_state.hpp"

namespace cubexr::tools::studio {

// The virtual cube's colour (BGR): magenta, absent from the marker cube and the plots' palette,
// so that a screenshot shows where it was drawn.
inline const cv::Scalar kVirtualCubeBgr(255, 0, 255);

struct RecordingStatus {
  bool active = false;
  std::string dir;
  double seconds = 0.0;
  uint64_t imu = 0, frames = 0, poses = 0, dropped = 0;
  std::string last_message;  // "saved DIR (12.0 s)" or an error, shown after a recording
};

// A guided calibration, as the panel shows it.
struct CalibrationPanel {
  std::string title;  // "gyroscope: keep the cube still"
  double fraction = 0.0;
  std::string advice;                     // the engine's progress text
  std::vector<std::string> result_lines;  // after it finished
  cv::Mat plot;                           // the result's plot (BGR), may be empty
  bool finished = false;
  bool failed = false;
};

struct StudioViewInputs {
  Mode mode = Mode::kFused;
  const StudioState* state = nullptr;
  const FrameView* frame = nullptr;  // nullptr or empty image: no camera
  const vision::CubeModel* model = nullptr;
  const vision::CameraIntrinsics* intrinsics = nullptr;
  tracker::TrackerStats stats;
  std::string source;  // "simulated cube (motion slow)", "cube a4cf12f0e1d2 at 10.0.0.7:51730"
  RecordingStatus recording;
  std::optional<CalibrationPanel> calibration;
  // The calibration board as found in the shown frame (camera calibration), drawn over it.
  const vision::BoardDetection* board = nullptr;
  int width_px = 1600;
  int height_px = 900;
};

cv::Mat render_studio(const StudioViewInputs& in);

// Where the mode tabs are (for mouse clicks): the tab's mode at window pixel (x, y), if any.
std::optional<Mode> tab_at(int x, int y, int width_px = 1600);

}  // namespace cubexr::tools::studio

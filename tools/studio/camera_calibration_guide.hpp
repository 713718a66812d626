// The studio's guided camera calibration (issue 4's intrinsics, vision::CameraCalibrator): the
// user shows a chessboard or ChArUco board to the camera; each new frame is searched for it (at
// most every search_interval_s, as the search on a frame without a board takes a while), a view is
// kept when it adds coverage (new image cells or a new tilt direction) and the board has moved
// since the last one; the panel shows the views, the coverage and tilt diversity, and the
// coverage map as its plot. At target_views views with target_coverage (or on space, from
// min_views on) it calibrates, writes the intrinsics YAML and shows the figures.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

#include "core/vision/camera_calibration.hpp"
#include "tools/studio/studio_view.hpp"

namespace cubexr::tools::studio {

struct CameraCalibrationGuideParams {
  vision::CameraCalibrationParams board;  // the board shown (default: 9 x 6 squares of 25 mm)
  int target_views = 15;
  double target_coverage = 0.7;
  double search_interval_s = 0.25;
  double min_view_interval_s = 0.6;  // the user moves the board between views
  std::filesystem::path out;         // the intrinsics written (OpenCV FileStorage YAML)
};

class CameraCalibrationGuide {
 public:
  // Throws std::invalid_argument for a bad board (CameraCalibrator) or an empty `out`.
  explicit CameraCalibrationGuide(const CameraCalibrationGuideParams& params);

  // A camera frame (grey or BGR) at t_s (seconds, any origin, non-decreasing).
  void add_frame(const cv::Mat& image, double t_s);
  // Calibrate with the views so far (space): refused below the calibrator's min_views.
  void calibrate_now();
  bool finished() const { return panel_.finished; }
  const CalibrationPanel& panel() const { return panel_; }
  // The board as last found (found false when the last search missed it), for drawing.
  const vision::BoardDetection& last_detection() const { return last_; }
  const vision::CameraCalibrator& calibrator() const { return calibrator_; }

 private:
  void update_panel();
  void finish();
  cv::Mat coverage_map() const;

  CameraCalibrationGuideParams params_;
  vision::CameraCalibrator calibrator_;
  vision::BoardDetection last_;
  std::vector<std::vector<cv::Point2f>> kept_corners_;
  cv::Size image_size_;
  double last_search_s_ = -1e9;
  double last_view_s_ = -1e9;
  CalibrationPanel panel_;
};

}  // namespace cubexr::tools::studio

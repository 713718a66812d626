#include "tools/studio/camera_calibration_guide.hpp"

#include <algorithm>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/vision/camera_model.hpp"

namespace cubexr::tools::studio {
namespace {

std::string format(const char* pattern, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char text[200];
  std::snprintf(text, sizeof text, pattern, a, b, c, d);
  return text;
}

}  // namespace

CameraCalibrationGuide::CameraCalibrationGuide(const CameraCalibrationGuideParams& params)
    : params_(params), calibrator_(params.board) {
  if (params.out.empty()) throw std::invalid_argument("camera calibration guide: no output file");
  panel_.title = format("camera calibration: show the %.0f x %.0f board, tilted every way",
                        params.board.cols, params.board.rows);
  update_panel();
}

void CameraCalibrationGuide::add_frame(const cv::Mat& image, double t_s) {
  if (panel_.finished || image.empty() || t_s - last_search_s_ < params_.search_interval_s) return;
  last_search_s_ = t_s;
  last_ = calibrator_.detect(image);
  image_size_ = image.size();
  if (last_.found && t_s - last_view_s_ >= params_.min_view_interval_s &&
      calibrator_.adds_coverage(last_)) {
    try {
      calibrator_.add_view(last_);
      kept_corners_.push_back(last_.corners_px);
      last_view_s_ = t_s;
    } catch (const std::exception& e) {
      panel_.advice = e.what();  // another image size: the camera changed mode
      return;
    }
  }
  update_panel();
  if (calibrator_.view_count() >= params_.target_views &&
      calibrator_.coverage() >= params_.target_coverage) {
    finish();
  }
}

void CameraCalibrationGuide::calibrate_now() {
  if (panel_.finished) return;
  if (calibrator_.view_count() < params_.board.min_views) {
    panel_.advice = format("%.0f views so far: at least %.0f are needed", calibrator_.view_count(),
                           params_.board.min_views);
    return;
  }
  finish();
}

void CameraCalibrationGuide::update_panel() {
  const double views = static_cast<double>(calibrator_.view_count());
  panel_.fraction =
      std::min(views / params_.target_views, calibrator_.coverage() / params_.target_coverage);
  panel_.advice =
      format("%.0f views, coverage %.0f %%, tilts %.0f %%; ", views, 100.0 * calibrator_.coverage(),
             100.0 * calibrator_.tilt_diversity()) +
      (last_.found ? "board seen: move it to an uncovered part, tilt it" : "no board in view") +
      (views >= params_.board.min_views ? " (space: calibrate now)" : "");
  panel_.plot = coverage_map();
}

// The image's coverage grid: cells holding a kept corner green, the kept views' corners drawn.
cv::Mat CameraCalibrationGuide::coverage_map() const {
  if (image_size_.area() == 0) return {};
  const double scale = 480.0 / std::max(image_size_.width, image_size_.height);
  const cv::Size size(static_cast<int>(image_size_.width * scale),
                      static_cast<int>(image_size_.height * scale));
  cv::Mat map(size, CV_8UC3, cv::Scalar(250, 250, 250));
  const int cols = params_.board.coverage_cols, rows = params_.board.coverage_rows;
  std::vector<bool> covered(static_cast<std::size_t>(cols * rows), false);
  for (const auto& view : kept_corners_) {
    for (const cv::Point2f& p : view) {
      const int cx =
          std::clamp(static_cast<int>(double(p.x) * cols / image_size_.width), 0, cols - 1);
      const int cy =
          std::clamp(static_cast<int>(double(p.y) * rows / image_size_.height), 0, rows - 1);
      covered[static_cast<std::size_t>(cy * cols + cx)] = true;
    }
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const cv::Rect cell(c * size.width / cols, r * size.height / rows, size.width / cols,
                          size.height / rows);
      if (covered[static_cast<std::size_t>(r * cols + c)]) {
        cv::rectangle(map, cell, cv::Scalar(170, 225, 170), cv::FILLED);
      }
      cv::rectangle(map, cell, cv::Scalar(200, 200, 200), 1);
    }
  }
  for (const auto& view : kept_corners_) {
    for (const cv::Point2f& p : view) {
      cv::circle(map, cv::Point(static_cast<int>(p.x * scale), static_cast<int>(p.y * scale)), 2,
                 cv::Scalar(180, 90, 30), cv::FILLED, cv::LINE_AA);
    }
  }
  return map;
}

void CameraCalibrationGuide::finish() {
  panel_.finished = true;
  try {
    const vision::CameraCalibrationResult r = calibrator_.calibrate();
    vision::save_intrinsics(params_.out.string(), r.intrinsics, r.rms_px);
    const vision::CameraIntrinsics& k = r.intrinsics;
    panel_.result_lines = {
        format("%.0f views, reprojection %.3f px RMS, coverage %.0f %%, tilts %.0f %%",
               static_cast<double>(r.views), r.rms_px, 100.0 * r.coverage,
               100.0 * r.tilt_diversity),
        format("fx %.1f  fy %.1f  cx %.1f  cy %.1f px", k.fx(), k.fy(), k.cx(), k.cy()),
        format("k1 %.4f  k2 %.4f  p1 %.5f  p2 %.5f", k.distortion[0], k.distortion[1],
               k.distortion[2], k.distortion[3])};
    panel_.fraction = 1.0;
    panel_.advice = "saved " + params_.out.string() + " (use it with --intrinsics)";
  } catch (const std::exception& e) {
    panel_.failed = true;
    panel_.advice = std::string("not calibrated: ") + e.what();
  }
}

}  // namespace cubexr::tools::studio

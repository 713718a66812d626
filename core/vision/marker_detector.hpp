// One small interface for every marker family (ArUco through OpenCV's contrib aruco, AprilTag
// through libapriltag, the seed's own marker), so the cube pose and the tracker never see which
// library found a marker. OpenCV's aruco API changed in 4.7 (objdetect): it stays behind this.
#pragma once

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <span>
#include <string_view>
#include <vector>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::vision {

// The sigma of corners that could not be edge-refined: they keep the library's estimate
// (0.1-0.7 px inward).
inline constexpr double kUnrefinedCornerSigmaPx = 0.5;

struct MarkerObservation {
  int id = -1;
  // Distorted image pixels, OpenCV's pixel convention (centre of the top-left pixel = (0, 0)),
  // in the marker image's order: corner 0 is the top-left of the marker as drawn by
  // marker_image() (core/vision/marker_image.hpp), then clockwise as seen in that image:
  // top-right, bottom-right, bottom-left.
  std::array<cv::Point2d, 4> corners_px;
  // 1-sigma corner uncertainty estimated by the refinement (edge-fit residual), pixels; the
  // cube pose weights corners with it.
  double corner_sigma_px = 0.5;
};

struct DetectorParams {
  // Sub-pixel corners from lines fitted along the marker's four edges (corner_refinement.hpp);
  // false: the family's own corner refinement only.
  bool refine_edges = true;
  // Display gamma of the camera's tone curve: intensities are linearised as (I/255)^gamma before
  // edge fitting, since a 50 % crossing is only unbiased on a linear scale. 1: linear sensor.
  double gamma = 2.2;
  // Smallest marker side considered, pixels (outer square).
  double min_marker_px = 12.0;
};

class MarkerDetector {
 public:
  virtual ~MarkerDetector() = default;
  virtual std::string_view name() const = 0;
  // Markers in an 8-bit single-channel image, appended to `out` (cleared first). With `rois`,
  // only markers inside those rectangles are searched (tracking mode; clipped to the image);
  // an empty span searches the whole frame. Never throws on image content; an image that is
  // not CV_8UC1 gives std::invalid_argument.
  virtual void detect(const cv::Mat& gray, std::vector<MarkerObservation>& out,
                      std::span<const cv::Rect> rois = {}) = 0;
};

// The detector for a family (ArUco, AprilTag 36h11, seed). `intrinsics` (may be nullptr: no
// distortion) is used by the edge refinement and must outlive the detector. Throws
// std::invalid_argument for a family it cannot build.
std::unique_ptr<MarkerDetector> make_marker_detector(const MarkerFamily& family,
                                                     const DetectorParams& params = {},
                                                     const CameraIntrinsics* intrinsics = nullptr);

}  // namespace cubexr::vision

#include "core/vision/cube_detector.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>


namespace cubexr::vision {

CubeDetector::CubeDetector(CubeModel model, CameraIntrinsics intrinsics, CubeDetectorParams params)
    : params_(params),
      estimator_(std::move(model), std::move(intrinsics), params.pose),
      lut_(make_linearisation_lut(params.markers.gamma)),
      edge_bias_(estimator_.model().family, &estimator_.intrinsics(), params.edge_bias) {
  DetectorParams raw = params_.markers;
  raw.refine_edges = false;  // refined here, so that a marker whose edges fail is dropped
  markers_ = make_marker_detector(estimator_.model().family, raw, &estimator_.intrinsics());
}

void CubeDetector::find_markers(const cv::Mat& gray, std::span<const cv::Rect> rois) {
  markers_->detect(gray, last_.markers, rois);
  if (!params_.markers.refine_edges || last_.markers.empty()) return;
  const int cells = estimator_.model().family.cells();
  edge_bias_.begin_frame();
  for (MarkerObservation& m : last_.markers) {
    const MarkerRefinement r =
        refine_marker_corners(gray, m.corners_px, cells, &estimator_.intrinsics(), lut_);
    // Edges that do not give a clean quad (a small, oblique or partly hidden marker): the
    // detector's corners stay, weighted as what they are, so the joint pose barely leans on
    // them but a marker that is all there is still counts.
    m.corner_sigma_px = r.ok ? r.corner_sigma_px : params_.unrefined_corner_sigma_px;
    if (r.ok) edge_bias_.measure(gray, m, lut_);
  }
  edge_bias_.apply(last_.markers);
}

const CubeDetection& CubeDetector::detect(const cv::Mat& image,
                                          const std::optional<Eigen::Isometry3d>& predicted_T_C_B,
                                          const std::optional<CubePosePrior>& prior) {
  const cv::Mat* gray = &image;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
    gray = &gray_;
  } else if (image.type() != CV_8UC1) {
    throw std::invalid_argument("CubeDetector: expected an 8-bit grey or BGR image");
  }

  std::optional<CubePosePrior> used_prior = prior;
  if (!used_prior && predicted_T_C_B) {
    CubePosePrior p;
    p.q_C_B = Eigen::Quaterniond(predicted_T_C_B->linear());
    p.p_C_B = predicted_T_C_B->translation();
    used_prior = p;
  }

  last_.searched_rois = false;
  last_.fell_back_to_full_frame = false;
  if (predicted_T_C_B) {
    rois_ = estimator_.predicted_rois(*predicted_T_C_B, params_.roi_margin_px,
                                      params_.roi_margin_fraction);
    if (!rois_.empty()) {
      last_.searched_rois = true;
      find_markers(*gray, rois_);
      last_.pose = estimator_.estimate(last_.markers, used_prior);
      if (last_.pose.ok) return last_;
      last_.fell_back_to_full_frame = true;
    }
  }
  find_markers(*gray, {});
  last_.pose = estimator_.estimate(last_.markers, used_prior);
  return last_;
}

}  // namespace cubexr::vision

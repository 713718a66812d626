#include "core/vision/cube_detector.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>


namespace cubexr::vision {

CubeDetector::CubeDetector(CubeModel model, CameraIntrinsics intrinsics, CubeDetectorParams params)
    : params_(params),
      estimator_(model, intrinsics, params.pose),
      edge_tracker_(std::move(model), std::move(intrinsics), params.edges),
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

bool CubeDetector::edge_fit(const cv::Mat& gray, const Eigen::Isometry3d& start_T_C_B,
                            const std::vector<MarkerObservation>& decoded,
                            const std::optional<ExposureMotion>& motion) {
  last_.edges = edge_tracker_.track(gray, lut_, start_T_C_B, decoded, motion);
  if (!last_.edges.pose.ok || last_.edges.samples == 0) return false;
  last_.pose = last_.edges.pose;
  last_.path = DetectionPath::kEdgeTracking;
  return true;
}

const CubeDetection& CubeDetector::detect(const cv::Mat& image,
                                          const std::optional<Eigen::Isometry3d>& predicted_T_C_B,
                                          const std::optional<CubePosePrior>& prior,
                                          const std::optional<ExposureMotion>& motion) {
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
  last_.edges = EdgeTrackResult{};
  if (predicted_T_C_B) {
    last_.searched_rois = true;
    // 1. The edges alone at the prediction: no decode (what a finger or the smear leaves of the
    //    markers is enough, and it is the cheap path).
    if (params_.edge_tracking && edge_fit(*gray, *predicted_T_C_B, no_markers_, motion)) {
      last_.markers.clear();
      return last_;
    }
    rois_ = estimator_.predicted_rois(*predicted_T_C_B, params_.roi_margin_px,
                                      params_.roi_margin_fraction);
    find_markers(*gray, rois_);
    last_.pose = rois_.empty() ? PoseEstimate{} : estimator_.estimate(last_.markers, used_prior);
    // 2. Markers decoded in the predicted regions anchor the edge fit (a prediction beyond its
    //    capture range), their corners in it; not a smeared frame's: its decoded corners sit on
    //    the blurred outline.
    const bool anchored =
        last_.pose.ok &&
        (!motion || smear_px(*predicted_T_C_B, *motion, Eigen::Vector3d::Zero(),
                             estimator_.intrinsics()) <= params_.edges.max_corner_smear_px);
    if (params_.edge_tracking && anchored) {
      const PoseEstimate markers_pose = last_.pose;
      if (edge_fit(*gray, markers_pose.T_C_B(), last_.markers, motion)) return last_;
      last_.pose = markers_pose;
    }
    // 3. The decoded markers alone.
    if (last_.pose.ok) {
      last_.path = DetectionPath::kMarkersInRois;
      return last_;
    }
    last_.fell_back_to_full_frame = true;
  }
  last_.path = DetectionPath::kFullFrame;
  find_markers(*gray, {});
  last_.pose = estimator_.estimate(last_.markers, used_prior);
  return last_;
}

}  // namespace cubexr::vision

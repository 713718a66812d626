// The cube from one camera image: markers (any family, marker_detector.hpp) and the joint cube
// pose (cube_pose.hpp), with a tracking mode given a predicted pose (from fusion), in this order:
// the model-based edge fit at the prediction (edge_tracker.hpp, issue 14: fingers and blur);
// markers decoded in the predicted regions of interest (issue 4), anchoring the edge fit again,
// then alone; the full frame when all that fails. CubeDetection::path says which gave the pose.
// Owns its buffers: after the first frames, detect() allocates only what OpenCV does inside.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/corner_refinement.hpp"
#include "core/vision/cube_pose.hpp"
#include "core/vision/edge_tracker.hpp"
#include "core/vision/edge_bias.hpp"
#include "core/vision/marker_detector.hpp"
#include "core/vision/pose_types.hpp"

namespace cubexr::vision {

struct CubeDetectorParams {
  // markers.refine_edges is applied here, after detection; markers whose edges do not give a
  // clean quad keep the detector's corners with unrefined_corner_sigma_px. markers.gamma is the
  // linearisation; a wrong tone curve moves every edge (assuming 2.2 on a linear camera: ~0.4 px
  // at blur 0.6 px), which edge_bias removes.
  DetectorParams markers;
  // The edges' bias from the tone curve and sharpening, measured on each marker's own pattern
  // and removed from its refined corners (edge_bias.hpp): the pose does not depend on
  // markers.gamma being the camera's.
  EdgeBiasParams edge_bias;
  double unrefined_corner_sigma_px = 0.7;
  CubePoseParams pose;
  // Tracking mode: each predicted face's box grows by margin_px + margin_fraction of its size
  // (the prediction's error and the motion during the frame).
  double roi_margin_px = 12.0;
  double roi_margin_fraction = 0.3;
  // Tracking mode's model-based edge fit (edge_tracker.hpp, issue 14): every visible marker's
  // edges at the prediction, decoded markers' corners where the ROIs gave some. false: markers in
  // the ROIs only (issue 4's tracking mode).
  bool edge_tracking = true;
  EdgeTrackerParams edges;
};

// How a detection's pose was found.
enum class DetectionPath {
  kFullFrame,      // markers over the whole image (no prediction, or tracking mode failed)
  kMarkersInRois,  // markers decoded in the predicted regions; the edge fit refused
  kEdgeTracking,   // the edge fit (at the prediction, or anchored on the ROIs' decoded markers)
};

struct CubeDetection {
  PoseEstimate pose;                        // ok false when no pose was found
  // Every marker found (on the cube or not); empty when the edge fit at the prediction gave the
  // pose (nothing decoded: pose.marker_ids names the markers whose edges it used).
  std::vector<MarkerObservation> markers;
  bool searched_rois = false;               // tracking mode was tried (a prediction was given)
  bool fell_back_to_full_frame = false;     // ... and failed, so the whole frame was searched
  DetectionPath path = DetectionPath::kFullFrame;
  EdgeTrackResult edges;                    // the edge fit's figures when it was tried
};

class CubeDetector {
 public:
  // Throws std::invalid_argument when the model's family has no detector.
  CubeDetector(CubeModel model, CameraIntrinsics intrinsics, CubeDetectorParams params = {});

  // `image` is grey (CV_8UC1) or BGR (CV_8UC3); another type throws std::invalid_argument.
  // `predicted_T_C_B`: tracking mode (and the prior for the planar ambiguity unless `prior` is
  // given). `motion`: the predicted velocities over the exposure, for the blur-aware edge model.
  const CubeDetection& detect(const cv::Mat& image,
                              const std::optional<Eigen::Isometry3d>& predicted_T_C_B = std::nullopt,
                              const std::optional<CubePosePrior>& prior = std::nullopt,
                              const std::optional<ExposureMotion>& motion = std::nullopt);

  const CubePoseEstimator& estimator() const { return estimator_; }
  const CubeDetection& last() const { return last_; }
  // The edge bias of the last frame and the running per-camera estimate (edge_bias.hpp).
  const EdgeBiasCorrector& edge_bias() const { return edge_bias_; }

 private:
  void find_markers(const cv::Mat& gray, std::span<const cv::Rect> rois);
  // The edge fit from `start_T_C_B`; true (and last_.pose, path set) when it is accepted.
  bool edge_fit(const cv::Mat& gray, const Eigen::Isometry3d& start_T_C_B,
                const std::vector<MarkerObservation>& decoded,
                const std::optional<ExposureMotion>& motion);

  CubeDetectorParams params_;
  CubePoseEstimator estimator_;
  EdgeTracker edge_tracker_;
  std::vector<MarkerObservation> no_markers_;
  std::unique_ptr<MarkerDetector> markers_;
  cv::Mat gray_;
  std::vector<cv::Rect> rois_;
  CubeDetection last_;
  cv::Mat lut_;  // linearisation of markers.gamma
  EdgeBiasCorrector edge_bias_;
};

}  // namespace cubexr::vision

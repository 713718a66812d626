// The cube from one camera image: markers (any family, marker_detector.hpp) and the joint cube
// pose (cube_pose.hpp), with the tracking mode of issue 4: given a predicted pose (from fusion),
// only the predicted regions of interest are searched, and the full frame when that fails.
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
};

struct CubeDetection {
  PoseEstimate pose;                        // ok false when no pose was found
  std::vector<MarkerObservation> markers;   // every marker found (on the cube or not)
  bool searched_rois = false;               // tracking mode was tried
  bool fell_back_to_full_frame = false;     // ... and failed, so the whole frame was searched
};

class CubeDetector {
 public:
  // Throws std::invalid_argument when the model's family has no detector.
  CubeDetector(CubeModel model, CameraIntrinsics intrinsics, CubeDetectorParams params = {});

  // `image` is grey (CV_8UC1) or BGR (CV_8UC3); another type throws std::invalid_argument.
  // `predicted_T_C_B`: tracking mode (and the prior for the planar ambiguity unless `prior` is
  // given).
  const CubeDetection& detect(const cv::Mat& image,
                              const std::optional<Eigen::Isometry3d>& predicted_T_C_B = std::nullopt,
                              const std::optional<CubePosePrior>& prior = std::nullopt);

  const CubePoseEstimator& estimator() const { return estimator_; }
  const CubeDetection& last() const { return last_; }
  // The edge bias of the last frame and the running per-camera estimate (edge_bias.hpp).
  const EdgeBiasCorrector& edge_bias() const { return edge_bias_; }

 private:
  void find_markers(const cv::Mat& gray, std::span<const cv::Rect> rois);

  CubeDetectorParams params_;
  CubePoseEstimator estimator_;
  std::unique_ptr<MarkerDetector> markers_;
  cv::Mat gray_;
  std::vector<cv::Rect> rois_;
  CubeDetection last_;
  cv::Mat lut_;  // linearisation of markers.gamma
  EdgeBiasCorrector edge_bias_;
};

}  // namespace cubexr::vision

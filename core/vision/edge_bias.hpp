// Edge bias (issue 14): how far every black/white edge of a marker is located from the true edge,
// towards its white side. A tone curve other than the one the refinement linearises
// (DetectorParams::gamma) or the camera's sharpening makes the profile across an edge
// asymmetric, so its located step moves by about the same distance towards white (or black) on
// every edge of the same blur and contrast. On the outer square (black inside) that is a scale
// error of the quad, i.e. a depth error of the pose (assuming gamma 2.2 on a linear camera:
// ~0.3 px, 4 mm at 0.5 m). Edges of the opposite polarity move the other way relative to the
// marker: the border's inner edge where a bit cell is white, and every edge between a black and
// a white bit cell. Their positions against the outer quad measure the bias; the marker's
// decoded id gives where they are. The outer edges are then moved back by it.
//
// Model, in marker units (x, y in cells from the top-left corner of the black square, 0..n;
// n = MarkerFamily::cells): if the outer quad was fitted from edges each located δ px outwards,
// its homography predicts an edge x = c (its white side towards +x: s = +1, towards -x: s = -1)
// at x_true - δ (1 - 2c/n) along +x (to first order), while its step is located at x_true + s δ.
// The residual r = measured - predicted is δ (s + 1 - 2c/n) =: δ a. Least squares over a marker's
// crossings gives δ (one for the edges x = c with the sides x = 0, n, one for y = c, where the
// cells are wide enough: a step's bias depends on its direction against the pixel grid); the
// quad is moved by it (each side inwards by its δ) and the step repeated against the moved
// quad: r - s δ_applied = a (δ - δ_applied), which removes what the first order misses
// (perspective). Profiles run along the marker's axes (they stay in their row or column of
// cells however sheared the view) and are centred on their own steps, as the outer edges'
// second refinement pass is (with sharpening the step found depends a little on where the
// profile's ends fall in the overshoot).
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <span>
#include <utility>
#include <vector>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/marker_detector.hpp"

namespace cubexr::vision {

struct EdgeBiasParams {
  bool enabled = true;  // false: corners as the edge refinement gives them (the fixed tone curve)
  // A marker's own estimate needs this many crossings; with fewer (small or oblique markers, few
  // white cells at the border) it takes the frame's estimate, else the running one.
  int min_crossings = 8;
  // |bias| beyond this fraction of a cell is not a tone-curve bias (a wrong quad, an occluder):
  // that marker's estimate is not used.
  double max_bias_cells = 0.2;
  // Running per-camera estimate: weight of each frame's estimate in the exponential average
  // (the camera's pipeline changes slowly; ~1/weight frames).
  double running_weight = 0.1;
  // Crossings farther than max(floor, sigmas * RMS) from the fitted model are dropped (a finger
  // across the cell, noise).
  double outlier_floor_px = 0.15;
  double outlier_sigmas = 3.0;
};

struct EdgeBiasEstimate {
  bool valid = false;
  double bias_px = 0;   // towards the white side (> 0: black shapes look larger than they are)
  // A marker's, per direction: of its edges x = c (its sides x = 0 and x = n included) and of
  // y = c (marker units, MarkerObservation's corner order); bias_px is their weighted mean.
  std::array<double, 2> axis_bias_px = {0, 0};
  double sigma_px = 0;  // 1-sigma uncertainty of bias_px from the crossings' scatter
  int crossings = 0;    // crossings the estimate rests on
};

// One edge between a black and a white region of a marker's pattern, in marker units.
struct PatternEdge {
  bool constant_x = true;  // the edge is x = c (else y = c)
  double c = 0;
  double from = 0, to = 0;  // its extent along the other axis
  int white_side = 1;       // +1: white towards +x (or +y); -1: towards -x (-y)
};

// The opposite-polarity edges of marker `id`: ArUco and AprilTag every edge between a black and
// a white cell of its grid (marker_image at one pixel per cell; the border's inner edges
// included), the seed marker the middle of its inner square's four sides. Throws
// std::invalid_argument for an id the family cannot encode.
std::vector<PatternEdge> marker_pattern_edges(const MarkerFamily& family, int id);

// The quad with each side moved inwards by `bias_px` (in the undistorted image; corners
// distorted back). `intrinsics` may be nullptr (no distortion).
void remove_edge_bias(std::array<cv::Point2d, 4>& corners_px, double bias_px,
                      const CameraIntrinsics* intrinsics);

// Per frame: measure() each marker whose corners the edge refinement gave, then apply() moves
// each one's outer edges by its own estimate, or the frame's (the markers' pooled, weighted by
// their information), or the running per-camera estimate. Holds its buffers: after warm-up no
// allocation. The pattern edges of every id are built at construction.
class EdgeBiasCorrector {
 public:
  // `intrinsics` may be nullptr (no distortion); it must outlive the corrector.
  EdgeBiasCorrector(const MarkerFamily& family, const CameraIntrinsics* intrinsics,
                    EdgeBiasParams params = {});

  void begin_frame();
  // Measures marker `m` (its corners refined by refine_marker_corners) and remembers it for
  // apply(). `linear_lut`: make_linearisation_lut's table.
  void measure(const cv::Mat& gray, const MarkerObservation& m, const cv::Mat& linear_lut);
  // Moves the outer edges of the measured markers among `markers` (the same objects, unmoved
  // since measure()); updates the frame's and the running estimate.
  void apply(std::span<MarkerObservation> markers);

  // The measurement alone, for one marker.
  EdgeBiasEstimate measure_marker(const cv::Mat& gray, const std::array<cv::Point2d, 4>& corners_px,
                                  int id, const cv::Mat& linear_lut);

  const EdgeBiasEstimate& frame_estimate() const { return frame_; }
  const EdgeBiasEstimate& running_estimate() const { return running_; }
  const EdgeBiasParams& params() const { return params_; }

 private:
  struct Crossing {
    cv::Point2d point_px;  // undistorted
    const PatternEdge* edge;
  };
  double residual_px(const Eigen::Matrix3d& H_inv, const Crossing& k) const;

  EdgeBiasParams params_;
  const CameraIntrinsics* intrinsics_;
  int cells_;
  std::vector<std::vector<PatternEdge>> edges_by_id_;
  std::vector<std::pair<const MarkerObservation*, EdgeBiasEstimate>> measured_;
  EdgeBiasEstimate frame_, running_;
  // Scratch.
  std::vector<cv::Point2d> distorted_, undistorted_, samples_, sample_steps_;
  std::vector<const PatternEdge*> sample_edges_;
  std::vector<double> sample_half_px_;
  std::vector<Crossing> crossings_;
  std::vector<double> residuals_;
  std::vector<float> profile_;
};

}  // namespace cubexr::vision

// Model-based tracking of the cube from a predicted pose (issue 14): every visible marker's edges
// — the four sides of its outer square and the bit grid's boundaries between cells of different
// colour, known from the marker's id — are projected at the prediction and searched for along
// their normals, without a decode; the 6-DoF pose is fitted to all of them at once. A moving-edge
// tracker in the manner of RAPID (Harris 1992) and its robust descendants (Drummond & Cipolla
// 2002; Marchand et al.'s ViSP moving edges), with a blur-aware edge model.
//
// Per edge sample (a point on a model edge, a few per cell side):
//   - model profile: the face's pattern (black and white cells, the white margin) along the
//     image normal through the sample, averaged along the smear of that point over the exposure
//     (the 2D smear vector from the predicted velocities, so a smear along the edge that mixes in
//     neighbouring cells is modelled too) and an optical Gaussian: a blurred edge is a ramp whose
//     centre is the edge at mid-exposure, its length grown by the smear;
//   - the observed profile (linearised intensity) along the same normal; the shift δ that best
//     matches the two (normalised cross-correlation, so gain and offset are free; a parabola
//     through the best three shifts) is the edge's displacement along its normal;
//   - rejected: no match of the expected polarity (NCC below ncc_min: a finger, skin's uniform
//     grey or its own outline, the wrong edge), a model profile without contrast (blurred flat).
// The pose: Gauss-Newton on the point-to-line distances nᵢᵀ(xᵢ − π(T pᵢ)) through the full camera
// model (distortion included), iteratively reweighted (Tukey's biweight on residuals scaled by
// their MAD), re-projecting and searching again a few times with a shrinking search range.
// Decoded markers' corners, when given, enter as point residuals (strong; their markers' edges
// are not sampled). Before the fine search, when no decoded marker anchors the prediction, a
// coarse search over image translations aligns the projected edges with the image (the
// prediction's lateral error, ~20 px for 1 cm at 0.5 m, is beyond the fine range and the bit
// grid's period).
// A result is refused (ok false) when too few samples or too small a fraction agree, the
// residual is large, or the covariance says the pose is not determined: the caller then falls
// back to full detection.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/marker_detector.hpp"
#include "core/vision/pose_types.hpp"

namespace cubexr::vision {

// The cube's motion over the exposure (the fusion's predicted velocities): the pose at time t
// from mid-exposure is R(t) = exp([w_C t]) R, p(t) = p + v_C t (turning about its own centre,
// as core/sim's renderer and the body kinematics have it).
struct ExposureMotion {
  double exposure_s = 0.0;
  Eigen::Vector3d w_C_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_C_m_s = Eigen::Vector3d::Zero();
};

// How far the point p_B of the cube moves over the exposure (metres, in C), and the length of
// its smear in the image (pixels, pinhole).
Eigen::Vector3d displacement_over_exposure(const Eigen::Isometry3d& T_C_B,
                                           const ExposureMotion& motion, const Eigen::Vector3d& p_B);
double smear_px(const Eigen::Isometry3d& T_C_B, const ExposureMotion& motion,
                const Eigen::Vector3d& p_B, const CameraIntrinsics& intrinsics);

struct EdgeTrackerParams {
  double max_view_angle_rad = 1.30;   // 75°: faces seen more obliquely are not sampled
  int samples_per_cell_side = 3;      // at 1/4, 1/2, 3/4 along each cell side
  double optical_blur_px = 0.8;       // sigma of the model's optical blur (lens + pixel area)
  double profile_half_px = 2.5;       // model window either side of the edge, plus half the smear
  double max_profile_half_px = 16.0;  // ... at most
  double profile_step_px = 0.5;       // sample spacing along a profile
  double min_model_contrast = 0.15;   // model profile's max - min below this: no edge left
  double ncc_min = 0.85;              // match of the expected profile (polarity included)
  double gain_tolerance = 0.3;        // a match's contrast within this of its face's median
  // Coarse translation search (no decoded marker): ±coarse_range_px in steps of coarse_step_px,
  // then ±coarse_step_px in 1 px steps.
  double coarse_range_px = 32.0;
  double coarse_step_px = 4.0;
  // Fine search per outer iteration, pixels either side of the projected edge.
  std::array<double, 3> search_px = {4.0, 2.0, 1.5};
  int irls_iterations = 6;
  double tukey_c = 4.685;              // in units of the residuals' robust sigma
  double min_residual_sigma_px = 0.25; // floor of that sigma (clean edges are better than this)
  double decoded_corner_weight = 4.0;  // a decoded corner counts as this many edge samples
  double max_corner_smear_px = 3.0;    // decoded corners of a marker smeared more are not used
  // Acceptance.
  int min_inliers = 24;
  int min_inliers_per_marker = 8;      // a marker is listed in pose.marker_ids from this many
  double min_inlier_fraction = 0.35;   // of the samples on predicted-visible, contrasted edges
  double max_rms_px = 1.0;             // inliers' RMS distance to their edges
  double max_position_sigma_m = 0.01;
  double max_rotation_sigma_rad = 0.035;  // 2°
  double max_correction_rad = 0.26;    // 15°: farther from the start is not a track
  double max_correction_m = 0.08;
  // Edge samples are correlated along an edge (one line's error moves all its samples): the
  // covariance from the residuals is inflated by this factor (variance).
  double covariance_inflation = 4.0;
};

struct EdgeTrackResult {
  PoseEstimate pose;     // ok false: refused (see EdgeTrackerParams' acceptance)
  int samples = 0;       // edge samples tried (on predicted-visible faces, with model contrast)
  int inliers = 0;       // edge samples that agreed at the end
  int decoded_corners = 0;
  double rms_px = 0.0;   // inliers' RMS residual
  bool coarse_search = false;
};

class EdgeTracker {
 public:
  // Throws std::invalid_argument for a model whose family has no marker image.
  EdgeTracker(CubeModel model, CameraIntrinsics intrinsics, EdgeTrackerParams params = {});

  // `gray`: 8-bit grey image; `linear_lut`: 256-entry CV_32F linearisation (corner_refinement's
  // make_linearisation_lut). `start_T_C_B`: the prediction (or a pose from decoded markers);
  // `decoded`: markers decoded in this frame (only those on the cube are used).
  const EdgeTrackResult& track(const cv::Mat& gray, const cv::Mat& linear_lut,
                               const Eigen::Isometry3d& start_T_C_B,
                               const std::vector<MarkerObservation>& decoded,
                               const std::optional<ExposureMotion>& motion = std::nullopt);

  const EdgeTrackResult& last() const { return result_; }
  const EdgeTrackerParams& params() const { return params_; }

 private:
  // A model edge sample, on face `face`, at p_M in the marker frame (metres), along an edge of
  // unit direction dir_M with unit normal normal_M towards the brighter side.
  struct ModelSample {
    int face;
    Eigen::Vector2d p_M, dir_M, normal_M;
  };
  // Per face: the pattern of cells (+1 ring of white margin cells), 1 = white, 0 = black.
  struct FacePattern {
    int marker_id;
    int cells;
    std::vector<unsigned char> white;  // (cells + 2)², row-major, row 0 = top (+v)
  };
  // A sample in one frame: where it projects, its model profile, its measurement.
  struct Active {
    int model;
    Eigen::Vector3d p_B;
    cv::Point2d px;      // projection at the current pose
    cv::Point2d normal;  // unit, towards the brighter side
    int half;            // model window: profile indices [-half, half]
    int lo, hi;          // known part of the model window (outside the face: unknown)
    double delta_px;     // measured shift along the normal at the current projection
    double ncc;
    double gain;         // the observed profile's contrast against the unit model profile
    bool found;
    double weight;
  };

  double pattern_at(const FacePattern& f, const Eigen::Vector2d& p_M) const;  // NaN off the face
  void activate(const Eigen::Isometry3d& T_C_B, const std::optional<ExposureMotion>& motion);
  void project(const Eigen::Isometry3d& T_C_B);
  void measure(const cv::Mat& gray, const float* lut, double search_px);
  cv::Point2d coarse_shift(const cv::Mat& gray, const float* lut) const;
  bool solve(Eigen::Isometry3d& T_C_B, Eigen::Matrix<double, 6, 6>& information, double& sigma2);

  CubeModel model_;
  CameraIntrinsics intrinsics_;
  EdgeTrackerParams params_;
  std::vector<FacePattern> patterns_;  // per model face
  std::vector<ModelSample> samples_;
  double cell_m_ = 0;
  std::vector<double> gaussian_;  // the optical blur's kernel in profile steps, normalised

  // Per-frame buffers (reused).
  std::vector<Active> active_;
  std::vector<float> model_profiles_;  // per active sample: 2*max_half+1 values
  int max_half_ = 0;
  std::vector<float> observed_;
  std::vector<double> prefix_, prefix_sq_;
  std::vector<cv::Point3d> rotated_;
  std::vector<cv::Point2d> projected_;
  cv::Mat jacobian_;
  std::vector<Eigen::Matrix<double, 2, 6>> point_jacobians_;
  std::vector<int> decoded_ids_;
  std::vector<cv::Point3d> corner_p_B_;  // decoded corners, projected after the samples
  std::vector<cv::Point2d> corner_px_;
  std::vector<double> corner_sigma_;
  std::vector<double> abs_residuals_;
  EdgeTrackResult result_;
};

}  // namespace cubexr::vision

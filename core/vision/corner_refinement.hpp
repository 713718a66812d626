// Sub-pixel marker corners from the marker's edges (issue 4: corner localisation limits the pose).
// For each of the four sides: intensity profiles across the edge at several points along it, the
// 50 % crossing between the black and white levels of each profile (on linearised intensity;
// located by the profile's area, which for a symmetric blur is the 50 % crossing without the
// grid-phase bias of interpolating between two samples),
// those crossings undistorted, one line fitted through them (cv::fitLine), corners at the
// intersections of adjacent lines, distorted back. Reaches ~0.05 px on clean edges where corner
// windows (cornerSubPix) sit 0.1-0.3 px inward.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "core/vision/camera_model.hpp"

namespace cubexr::vision {

struct EdgeRefinementParams {
  double gamma = 2.2;            // linearisation (I/255)^gamma; 1: already linear
  int samples_per_edge = 12;     // profiles per side, spread over its middle
  double edge_margin = 0.15;     // fraction of the side skipped at each end (corners, bits)
  double profile_half_px = 3.0;  // profile length either side of the edge, pixels
  double max_shift_px = 2.0;     // a corner moving further than this is kept where it was
};

struct EdgeRefinementResult {
  bool ok = false;          // false: corners left as given
  double residual_px = 0;   // RMS distance of the crossings to their lines
};

// Refines `corners_px` (distorted pixels, in order around the outer black square, any
// orientation) in place on an 8-bit grey image. `intrinsics` may be nullptr (no distortion).
// `linear_lut` is an optional 256-entry CV_32F table of linearised intensities (build it once
// with make_linearisation_lut(gamma)); nullptr computes (I/255)^gamma per sample.
EdgeRefinementResult refine_corners_by_edges(const cv::Mat& gray,
                                             std::array<cv::Point2d, 4>& corners_px,
                                             const CameraIntrinsics* intrinsics,
                                             const EdgeRefinementParams& params = {},
                                             const cv::Mat* linear_lut = nullptr);

cv::Mat make_linearisation_lut(double gamma);

// One profile across an edge: sampled on linearised intensity (`linear_lut`: 256 floats) from
// `on_edge - half_px * dark_to_light` (the dark side) to `on_edge + half_px * dark_to_light`
// (unit direction, towards the light side), the step located as refine_corners_by_edges does.
// false: the profile leaves the image, has too little contrast or is not one clean step.
// `profile` is a scratch buffer (resized, reused).
bool locate_edge_crossing(const cv::Mat& gray, const float* linear_lut, cv::Point2d on_edge,
                          cv::Point2d dark_to_light, double half_px, std::vector<float>& profile,
                          cv::Point2d& crossing);

// How the marker detectors use it, on a quad a library found for a marker with `cells` cells
// across its black square (MarkerFamily::cells): profiles sized to stay within the one-cell
// border and the margin; a first pass that may move a corner by up to 0.6 cell (a corner the
// library put on an occluder's outline is recovered from its two edges); a second pass, centred
// on the fitted edges, that must agree within 0.5 px with a small residual. ok = false: the
// edges do not support the quad and the marker should not be reported; corners unchanged.
struct MarkerRefinement {
  bool ok = false;
  double corner_sigma_px = 0;  // 1-sigma corner uncertainty from the edge-fit residual
  double max_shift_px = 0;     // largest corner move from the library's quad
};
// The profile half-length those passes use for a marker whose cells are `cell_px` wide: within
// the one-cell border, at most EdgeRefinementParams::profile_half_px.
double marker_profile_half_px(double cell_px);
MarkerRefinement refine_marker_corners(const cv::Mat& gray, std::array<cv::Point2d, 4>& corners_px,
                                       int cells, const CameraIntrinsics* intrinsics,
                                       const cv::Mat& linear_lut);

}  // namespace cubexr::vision

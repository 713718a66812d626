#include "core/vision/corner_refinement.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "core/vision/linear_sampling.hpp"

namespace cubexr::vision {
namespace {

constexpr double kProfileStepPx = 0.5;     // spacing of the samples along a profile
constexpr double kMinContrast = 0.02;      // linear white - black below this: no edge there
constexpr double kOutlierFloorPx = 0.2;    // crossings closer than this to the line are kept
constexpr double kOutlierSigmas = 3.0;     // ... and those within this many RMS residuals
constexpr int kMinCrossingsPerSide = 4;
constexpr double kMaxStepToCrossingPx = 1.0;  // area-based step vs. 50 % crossing: one edge

// Where a step from `black` to `white` sits along the profile. The profile's area above the
// black level fixes it: for an edge blurred by any point-spread function that conserves light
// (optics, pixel integration, the bilinear sampling here) that area equals the ideal step's,
// so the result is the step's position, which for a symmetric blur is the 50 % crossing;
// interpolating between the two samples around 50 % instead is biased by up to 0.08 px on
// sharp edges, depending on the edge's phase against the pixel grid. The profile must be
// monotone enough to be an edge: the 50 % crossing must exist, and near it.
bool locate_step(const std::vector<float>& profile, double black, double white, double& pos) {
  const size_t n = profile.size();
  const double scale = 1.0 / (white - black);
  double area = 0;  // trapezoid rule over the normalised profile, in samples
  int crossings = 0;
  double crossing = 0;
  for (size_t k = 0; k < n; ++k) {
    const double u = (profile[k] - black) * scale;
    area += (k == 0 || k + 1 == n) ? 0.5 * u : u;
    if (k > 0) {
      const double u0 = (profile[k - 1] - black) * scale;
      if ((u0 < 0.5) != (u < 0.5)) {
        ++crossings;
        crossing = static_cast<double>(k - 1) + (0.5 - u0) / (u - u0);
      }
    }
  }
  if (crossings == 0) return false;
  // A white step of the ideal profile spans from the step to the end: area = (n - 1) - step.
  const double step = static_cast<double>(n - 1) - area;
  // Far from the 50 % crossing: the profile is not one clean edge (noise, a neighbouring bit).
  if (std::abs(step - crossing) * kProfileStepPx > kMaxStepToCrossingPx) return false;
  pos = step * kProfileStepPx;
  return true;
}

struct Line {
  cv::Point2d point;      // a point on the line
  cv::Point2d direction;  // unit
};

// Fits a line through `points` (cv::fitLine, L2), drops crossings far from it (profiles hit by
// an occluder, a neighbouring bit, noise) and fits again. Returns false with too few points.
bool fit_edge_line(std::vector<cv::Point2d>& points, Line& line, double& sum_sq, int& n_used) {
  if (static_cast<int>(points.size()) < kMinCrossingsPerSide) return false;
  std::vector<cv::Point2f> pts;
  for (int pass = 0; pass < 2; ++pass) {
    pts.clear();
    for (const cv::Point2d& p : points) {
      pts.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    }
    cv::Vec4f l;
    cv::fitLine(pts, l, cv::DIST_L2, 0, 0.001, 0.001);
    line.direction = {l[0], l[1]};
    line.point = {l[2], l[3]};
    const cv::Point2d normal(-line.direction.y, line.direction.x);
    std::vector<double> dist(points.size());
    double ss = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      dist[i] = (points[i] - line.point).dot(normal);
      ss += dist[i] * dist[i];
    }
    const double rms = std::sqrt(ss / static_cast<double>(points.size()));
    sum_sq = ss;
    n_used = static_cast<int>(points.size());
    if (pass == 1) break;
    const double limit = std::max(kOutlierFloorPx, kOutlierSigmas * rms);
    std::vector<cv::Point2d> kept;
    for (size_t i = 0; i < points.size(); ++i) {
      if (std::abs(dist[i]) <= limit) kept.push_back(points[i]);
    }
    if (kept.size() == points.size()) break;
    if (static_cast<int>(kept.size()) < kMinCrossingsPerSide) return false;
    points.swap(kept);
  }
  return true;
}

bool intersect(const Line& a, const Line& b, cv::Point2d& out) {
  const double det = a.direction.x * b.direction.y - a.direction.y * b.direction.x;
  if (std::abs(det) < 1e-6) return false;  // (nearly) parallel sides: not a quad corner
  const cv::Point2d d = b.point - a.point;
  const double t = (d.x * b.direction.y - d.y * b.direction.x) / det;
  out = a.point + t * a.direction;
  return true;
}

}  // namespace

cv::Mat make_linearisation_lut(double gamma) {
  if (!(gamma > 0) || !std::isfinite(gamma)) {
    throw std::invalid_argument("make_linearisation_lut: gamma must be finite and > 0, got " +
                                std::to_string(gamma));
  }
  cv::Mat lut(1, 256, CV_32F);
  for (int i = 0; i < 256; ++i) {
    lut.at<float>(i) = static_cast<float>(std::pow(i / 255.0, gamma));
  }
  return lut;
}

bool locate_edge_crossing(const cv::Mat& gray, const float* linear_lut, cv::Point2d on_edge,
                          cv::Point2d dark_to_light, double half_px, std::vector<float>& profile,
                          cv::Point2d& crossing) {
  const int n_steps = 2 * static_cast<int>(std::ceil(half_px / kProfileStepPx)) + 1;
  const double half = kProfileStepPx * (n_steps - 1) / 2;
  const int n_level = std::max(1, n_steps / 6);  // samples averaged at each end for the levels
  const double x_max = gray.cols - 1.001;
  const double y_max = gray.rows - 1.001;
  const cv::Point2d start = on_edge - half * dark_to_light;  // the dark side
  const cv::Point2d end = on_edge + half * dark_to_light;    // the light side
  if (std::min(start.x, end.x) < 0 || std::max(start.x, end.x) > x_max ||
      std::min(start.y, end.y) < 0 || std::max(start.y, end.y) > y_max) {
    return false;
  }
  profile.resize(static_cast<size_t>(n_steps));
  for (int k = 0; k < n_steps; ++k) {
    const cv::Point2d p = start + (k * kProfileStepPx) * dark_to_light;
    profile[static_cast<size_t>(k)] = sample_linear(gray, linear_lut, p.x, p.y);
  }
  double black = 0, white = 0;
  for (int k = 0; k < n_level; ++k) {
    black += profile[static_cast<size_t>(k)];
    white += profile[static_cast<size_t>(n_steps - 1 - k)];
  }
  black /= n_level;
  white /= n_level;
  if (white - black < kMinContrast) return false;
  double along = 0;
  if (!locate_step(profile, black, white, along)) return false;
  crossing = start + along * dark_to_light;
  return true;
}

EdgeRefinementResult refine_corners_by_edges(const cv::Mat& gray,
                                             std::array<cv::Point2d, 4>& corners_px,
                                             const CameraIntrinsics* intrinsics,
                                             const EdgeRefinementParams& params,
                                             const cv::Mat* linear_lut) {
  if (gray.empty() || gray.type() != CV_8UC1) {
    throw std::invalid_argument("refine_corners_by_edges: expected a non-empty CV_8UC1 image");
  }
  if (params.samples_per_edge < kMinCrossingsPerSide || !(params.profile_half_px > 0) ||
      !(params.edge_margin >= 0 && params.edge_margin < 0.5)) {
    throw std::invalid_argument(
        "refine_corners_by_edges: expected samples_per_edge >= 4, profile_half_px > 0 and "
        "edge_margin in [0, 0.5)");
  }
  cv::Mat own_lut;
  if (linear_lut == nullptr || linear_lut->type() != CV_32F || linear_lut->total() != 256 ||
      !linear_lut->isContinuous()) {
    own_lut = make_linearisation_lut(params.gamma);
    linear_lut = &own_lut;
  }
  const float* lut = linear_lut->ptr<float>();

  EdgeRefinementResult result;
  for (const cv::Point2d& c : corners_px) {
    if (!std::isfinite(c.x) || !std::isfinite(c.y)) return result;
  }
  cv::Point2d centre(0, 0);
  for (const cv::Point2d& c : corners_px) centre += 0.25 * c;

  std::vector<float> profile;
  std::vector<cv::Point2d> crossings;
  std::vector<cv::Point2d> undistorted;
  std::array<Line, 4> lines;
  double sum_sq = 0;
  int n_total = 0;

  for (int side = 0; side < 4; ++side) {
    const cv::Point2d a = corners_px[static_cast<size_t>(side)];
    const cv::Point2d b = corners_px[static_cast<size_t>((side + 1) % 4)];
    const cv::Point2d ab = b - a;
    const double length = std::hypot(ab.x, ab.y);
    if (length < 2.0) return result;
    const cv::Point2d dir = ab / length;
    cv::Point2d outward(-dir.y, dir.x);
    if ((0.5 * (a + b) - centre).dot(outward) < 0) outward = -outward;

    crossings.clear();
    for (int s = 0; s < params.samples_per_edge; ++s) {
      const double t = params.edge_margin + (1.0 - 2.0 * params.edge_margin) * (s + 0.5) /
                                                params.samples_per_edge;
      cv::Point2d crossing;
      if (locate_edge_crossing(gray, lut, a + t * ab, outward, params.profile_half_px, profile,
                               crossing)) {
        crossings.push_back(crossing);  // the profile runs from the black border outwards
      }
    }
    // Lines are straight only in the ideal pinhole image.
    if (intrinsics != nullptr) {
      undistort_pixels(*intrinsics, crossings, undistorted);
    } else {
      undistorted = crossings;
    }
    double ss = 0;
    int n = 0;
    if (!fit_edge_line(undistorted, lines[static_cast<size_t>(side)], ss, n)) return result;
    sum_sq += ss;
    n_total += n;
  }

  std::vector<cv::Point2d> refined_undistorted(4);
  for (int i = 0; i < 4; ++i) {
    // Corner i joins side i - 1 (corner i-1 -> i) and side i (corner i -> i+1).
    if (!intersect(lines[static_cast<size_t>((i + 3) % 4)], lines[static_cast<size_t>(i)],
                   refined_undistorted[static_cast<size_t>(i)])) {
      return result;
    }
  }
  std::vector<cv::Point2d> refined;
  if (intrinsics != nullptr) {
    distort_pixels(*intrinsics, refined_undistorted, refined);
  } else {
    refined = refined_undistorted;
  }
  result.residual_px = std::sqrt(sum_sq / std::max(1, n_total));
  for (int i = 0; i < 4; ++i) {
    const cv::Point2d shift = refined[static_cast<size_t>(i)] - corners_px[static_cast<size_t>(i)];
    if (!std::isfinite(shift.x) || !std::isfinite(shift.y) ||
        std::hypot(shift.x, shift.y) > params.max_shift_px) {
      return result;  // a corner jumped: an occluder or a wrong quad, keep what we were given
    }
  }
  for (int i = 0; i < 4; ++i) corners_px[static_cast<size_t>(i)] = refined[static_cast<size_t>(i)];
  result.ok = true;
  return result;
}

double marker_profile_half_px(double cell_px) {
  return std::clamp(0.45 * cell_px, 1.5, EdgeRefinementParams{}.profile_half_px);
}

MarkerRefinement refine_marker_corners(const cv::Mat& gray, std::array<cv::Point2d, 4>& corners_px,
                                       int cells, const CameraIntrinsics* intrinsics,
                                       const cv::Mat& linear_lut) {
  // Beyond this residual the "edges" are not straight black/white steps (clutter, occluders).
  constexpr double kMaxResidualPx = 0.3;
  constexpr double kMaxSecondPassShiftPx = 0.5;
  // The residual understates systematic effects (blur asymmetry, tone-curve error).
  constexpr double kMinCornerSigmaPx = 0.03;

  MarkerRefinement out;
  double side = 1e300;
  for (size_t i = 0; i < 4; ++i) {
    const cv::Point2d d = corners_px[(i + 1) % 4] - corners_px[i];
    side = std::min(side, std::hypot(d.x, d.y));
  }
  if (!(side > 0) || cells < 3) return out;
  const double cell_px = side / cells;
  EdgeRefinementParams p;
  p.profile_half_px = marker_profile_half_px(cell_px);
  p.max_shift_px = std::max(p.max_shift_px, 0.6 * cell_px);
  std::array<cv::Point2d, 4> refined = corners_px;
  if (!refine_corners_by_edges(gray, refined, intrinsics, p, &linear_lut).ok) return out;
  p.max_shift_px = kMaxSecondPassShiftPx;
  const EdgeRefinementResult r = refine_corners_by_edges(gray, refined, intrinsics, p, &linear_lut);
  if (!r.ok || r.residual_px > kMaxResidualPx) return out;
  for (size_t i = 0; i < 4; ++i) {
    const cv::Point2d d = refined[i] - corners_px[i];
    out.max_shift_px = std::max(out.max_shift_px, std::hypot(d.x, d.y));
  }
  corners_px = refined;
  out.corner_sigma_px = std::max(kMinCornerSigmaPx, r.residual_px);
  out.ok = true;
  return out;
}

}  // namespace cubexr::vision

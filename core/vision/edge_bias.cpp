#include "core/vision/edge_bias.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/vision/corner_refinement.hpp"
#include "core/vision/marker_image.hpp"
#include "core/vision/seed_marker.hpp"

namespace cubexr::vision {
namespace {

// A crossing farther than this fraction of a cell from its predicted edge caught something else.
constexpr double kMaxResidualCells = 0.3;
// Profiles along an edge: in the middle of each cell, and where the cells leave room, also where
// two cells of the same edge meet (clear of the perpendicular edges at the edge's ends).
constexpr double kJunctionSamplesMinCellPx = 8.0;
constexpr int kIterations = 3;
constexpr int kCentringPasses = 3;
// An axis's own estimate needs at least this much information (sum of a^2: ~2 crossings).
constexpr double kMinAxisInformation = 2.0;
// Cells at least this wide (pixels) for one estimate per direction.
constexpr double kPerAxisMinCellPx = 8.0;
// Cells narrower than this across an edge (pixels) leave no room for a profile's levels.
constexpr double kMinCellWidthPx = 3.5;

bool is_grid_family(const MarkerFamily& family) { return family.kind != MarkerKind::kSeed; }

// The homography of the marker square [0, n]^2 (corner order of MarkerObservation) onto `quad`.
Eigen::Matrix3d square_to_quad(double n, const std::array<cv::Point2d, 4>& quad) {
  const double square[4][2] = {{0, 0}, {n, 0}, {n, n}, {0, n}};
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> b;
  for (int i = 0; i < 4; ++i) {
    const double X = square[i][0], Y = square[i][1];
    const double x = quad[static_cast<size_t>(i)].x, y = quad[static_cast<size_t>(i)].y;
    A.row(2 * i) << X, Y, 1, 0, 0, 0, -x * X, -x * Y;
    A.row(2 * i + 1) << 0, 0, 0, X, Y, 1, -y * X, -y * Y;
    b(2 * i) = x;
    b(2 * i + 1) = y;
  }
  const Eigen::Matrix<double, 8, 1> h = A.partialPivLu().solve(b);
  Eigen::Matrix3d H;
  H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  return H;
}

cv::Point2d map_point(const Eigen::Matrix3d& H, double X, double Y) {
  const Eigen::Vector3d p = H * Eigen::Vector3d(X, Y, 1.0);
  return {p.x() / p.z(), p.y() / p.z()};
}

// The (undistorted) quad with its sides x = 0 and x = n moved inwards by axis_d[0] pixels, y = 0
// and y = n by axis_d[1] (side i runs from corner i to i + 1: y = 0, x = n, y = n, x = 0).
std::array<cv::Point2d, 4> shrink_quad(const std::array<cv::Point2d, 4>& q,
                                       const std::array<double, 2>& axis_d) {
  cv::Point2d centre(0, 0);
  for (const cv::Point2d& c : q) centre += 0.25 * c;
  std::array<Eigen::Vector3d, 4> lines;
  for (size_t i = 0; i < 4; ++i) {
    const cv::Point2d a = q[i], b = q[(i + 1) % 4];
    const cv::Point2d dir = (b - a) / std::hypot(b.x - a.x, b.y - a.y);
    cv::Point2d inward(-dir.y, dir.x);
    if ((centre - a).dot(inward) < 0) inward = -inward;
    const double d = axis_d[i % 2 == 0 ? 1 : 0];
    const cv::Point2d a2 = a + d * inward, b2 = b + d * inward;
    lines[i] = Eigen::Vector3d(a2.x, a2.y, 1.0).cross(Eigen::Vector3d(b2.x, b2.y, 1.0));
  }
  std::array<cv::Point2d, 4> out;
  for (size_t i = 0; i < 4; ++i) {
    // Corner i joins side i - 1 and side i.
    const Eigen::Vector3d c = lines[(i + 3) % 4].cross(lines[i]);
    out[i] = {c.x() / c.z(), c.y() / c.z()};
  }
  return out;
}

// A quad between the distorted and the undistorted image (in place; `in`, `out`: buffers).
void convert_quad(std::array<cv::Point2d, 4>& quad, bool to_undistorted,
                  const CameraIntrinsics& intrinsics, std::vector<cv::Point2d>& in,
                  std::vector<cv::Point2d>& out) {
  in.assign(quad.begin(), quad.end());
  if (to_undistorted) {
    undistort_pixels(intrinsics, in, out);
  } else {
    distort_pixels(intrinsics, in, out);
  }
  std::copy(out.begin(), out.end(), quad.begin());
}

// remove_edge_bias with the caller's buffers.
void shift_outer_edges(std::array<cv::Point2d, 4>& corners_px, const std::array<double, 2>& bias_px,
                       const CameraIntrinsics* intrinsics, std::vector<cv::Point2d>& in,
                       std::vector<cv::Point2d>& out) {
  const bool distorted = intrinsics != nullptr && intrinsics->has_distortion();
  if (distorted) convert_quad(corners_px, true, *intrinsics, in, out);
  corners_px = shrink_quad(corners_px, bias_px);
  if (distorted) convert_quad(corners_px, false, *intrinsics, in, out);
}

std::vector<PatternEdge> grid_edges(const cv::Mat& cells_image) {
  const int n = cells_image.rows;
  const auto white = [&](int x, int y) { return cells_image.at<uchar>(y, x) > 127; };
  std::vector<PatternEdge> edges;
  for (const bool constant_x : {true, false}) {
    for (int c = 1; c < n; ++c) {
      // Along the line x = c (or y = c): cell by cell, runs of the same polarity as one edge.
      size_t run = edges.size();  // the run being extended; edges.size(): none
      for (int t = 0; t < n; ++t) {
        const bool before = constant_x ? white(c - 1, t) : white(t, c - 1);
        const bool after = constant_x ? white(c, t) : white(t, c);
        if (before == after) {
          run = edges.size();
          continue;
        }
        const int side = after ? 1 : -1;
        if (run < edges.size() && edges[run].white_side == side) {
          edges[run].to = t + 1.0;
          continue;
        }
        run = edges.size();
        edges.push_back({constant_x, double(c), double(t), t + 1.0, side});
      }
    }
  }
  return edges;
}

std::vector<PatternEdge> seed_edges() {
  // The inner square's sides, their middle three units (clear of the orientation dot, whose
  // disc comes within 0.4 of the side near the top-left corner, and of the corners).
  using namespace seed_marker;
  const double from = 3.5, to = 6.5;
  return {{true, kInnerMin, from, to, 1},
          {true, kInnerMax, from, to, -1},
          {false, kInnerMin, from, to, 1},
          {false, kInnerMax, from, to, -1}};
}

}  // namespace

std::vector<PatternEdge> marker_pattern_edges(const MarkerFamily& family, int id) {
  if (!is_grid_family(family)) {
    if (id < 0 || id >= family.id_count()) {
      throw std::invalid_argument("marker_pattern_edges: id " + std::to_string(id) + " for " +
                                  family.spec() + ": expected 0.." +
                                  std::to_string(family.id_count() - 1));
    }
    return seed_edges();
  }
  return grid_edges(marker_image(family, id, 1));
}

void remove_edge_bias(std::array<cv::Point2d, 4>& corners_px, double bias_px,
                      const CameraIntrinsics* intrinsics) {
  std::vector<cv::Point2d> in, out;
  shift_outer_edges(corners_px, {bias_px, bias_px}, intrinsics, in, out);
}

EdgeBiasCorrector::EdgeBiasCorrector(const MarkerFamily& family,
                                     const CameraIntrinsics* intrinsics, EdgeBiasParams params)
    : params_(params), intrinsics_(intrinsics), cells_(family.cells()) {
  if (params_.min_crossings < 2 || !(params_.max_bias_cells > 0) ||
      !(params_.running_weight > 0 && params_.running_weight <= 1) ||
      !(params_.outlier_floor_px >= 0) || !(params_.outlier_sigmas > 0)) {
    throw std::invalid_argument(
        "EdgeBiasCorrector: expected EdgeBiasParams.min_crossings >= 2, max_bias_cells > 0, "
        "running_weight in (0, 1], outlier_floor_px >= 0 and outlier_sigmas > 0");
  }
  if (!params_.enabled) return;
  edges_by_id_.resize(static_cast<size_t>(family.id_count()));
  for (int id = 0; id < family.id_count(); ++id) {
    edges_by_id_[static_cast<size_t>(id)] = marker_pattern_edges(family, id);
  }
}

double EdgeBiasCorrector::residual_px(const Eigen::Matrix3d& H_inv, const Crossing& k) const {
  // The edge x = c in the image: the line l_m^T H^-1 p = 0 with l_m = (1, 0, -c); its value at
  // p is w (x - c) for H^-1 p = w (x, y, 1), so sign(w) makes +x positive.
  const Eigen::Vector3d l_m = k.edge->constant_x ? Eigen::Vector3d(1, 0, -k.edge->c)
                                                 : Eigen::Vector3d(0, 1, -k.edge->c);
  const Eigen::Vector3d l = H_inv.transpose() * l_m;
  const Eigen::Vector3d p(k.point_px.x, k.point_px.y, 1.0);
  const double w = (H_inv * p).z();
  return (w < 0 ? -1.0 : 1.0) * l.dot(p) / std::hypot(l.x(), l.y());
}

EdgeBiasEstimate EdgeBiasCorrector::measure_marker(const cv::Mat& gray,
                                                   const std::array<cv::Point2d, 4>& corners_px,
                                                   int id, const cv::Mat& linear_lut) {
  EdgeBiasEstimate out;
  if (!params_.enabled || id < 0 || id >= static_cast<int>(edges_by_id_.size()) ||
      linear_lut.type() != CV_32F || linear_lut.total() != 256 || !linear_lut.isContinuous()) {
    return out;
  }
  const bool distorted = intrinsics_ != nullptr && intrinsics_->has_distortion();
  std::array<cv::Point2d, 4> quad = corners_px;
  if (distorted) convert_quad(quad, true, *intrinsics_, distorted_, undistorted_);
  double side = 1e300;
  for (size_t i = 0; i < 4; ++i) {
    const cv::Point2d d = quad[(i + 1) % 4] - quad[i];
    side = std::min(side, std::hypot(d.x, d.y));
  }
  const double n = cells_;
  const double cell_px = side / n;
  if (!(cell_px > 1.0)) return out;

  const double outer_half_px = marker_profile_half_px(cell_px);
  // Profile positions on the edges the quad predicts and the direction across each (+x or +y of
  // the marker), in the undistorted image.
  const Eigen::Matrix3d H0 = square_to_quad(n, quad);
  const double sample_step = cell_px >= kJunctionSamplesMinCellPx ? 0.5 : 1.0;
  samples_.clear();
  sample_edges_.clear();
  sample_half_px_.clear();
  for (const PatternEdge& e : edges_by_id_[static_cast<size_t>(id)]) {
    for (double along = e.from + 0.5; along < e.to - 0.25; along += sample_step) {
      const double X = e.constant_x ? e.c : along, Y = e.constant_x ? along : e.c;
      const cv::Point2d p = map_point(H0, X, Y);
      // Along the marker's axis across the edge (the image of +x for an edge x = c): the
      // profile then stays in its row or column of cells however sheared the grid looks (one
      // perpendicular to the edge would cut into the neighbouring cells). Where it crosses the
      // edge is all that counts; its distance to the predicted edge is taken perpendicularly.
      const cv::Point2d next = e.constant_x ? map_point(H0, X + 1, Y) : map_point(H0, X, Y + 1);
      const cv::Point2d prev = e.constant_x ? map_point(H0, X - 1, Y) : map_point(H0, X, Y - 1);
      const cv::Point2d across = next - p;
      const double across_px = std::hypot(across.x, across.y);
      const cv::Point2d normal = across / across_px;
      // The profile stays within the two cells: a level read in the next cell pulls the step
      // towards black.
      const double width_px = std::min(across_px, std::hypot(prev.x - p.x, prev.y - p.y));
      if (width_px < kMinCellWidthPx) continue;
      // As long as the outer edges' profiles (with sharpening the step found depends a little
      // on where the profile's ends fall in the overshoot), shorter where the cells are.
      sample_half_px_.push_back(std::min(outer_half_px, marker_profile_half_px(width_px)));
      samples_.push_back(p);
      samples_.push_back(p + normal);
      sample_edges_.push_back(&e);
    }
  }
  if (distorted) {
    distort_pixels(*intrinsics_, samples_, distorted_);
  } else {
    distorted_ = samples_;
  }
  // The profiles, in the image as it is (distorted).
  sample_steps_.clear();
  crossings_.clear();
  for (size_t i = 0; i < sample_edges_.size(); ++i) {
    const cv::Point2d p = distorted_[2 * i];
    cv::Point2d dir = distorted_[2 * i + 1] - p;
    dir *= sample_edges_[i]->white_side / std::hypot(dir.x, dir.y);
    // Centred on the step found, as the outer edges' second refinement pass is: with
    // sharpening the located step depends a little on where the profile's ends (its levels)
    // fall in the overshoot, so both polarities are measured the same way.
    cv::Point2d centre = p, crossing;
    bool found = true;
    for (int pass = 0; pass < kCentringPasses && found; ++pass) {
      found = locate_edge_crossing(gray, linear_lut.ptr<float>(), centre, dir,
                                   sample_half_px_[i], profile_, crossing);
      centre = crossing;
    }
    if (found) {
      sample_steps_.push_back(crossing);
      crossings_.push_back({crossing, sample_edges_[i]});
    }
  }
  if (distorted) {
    undistort_pixels(*intrinsics_, sample_steps_, undistorted_);
    for (size_t i = 0; i < crossings_.size(); ++i) crossings_[i].point_px = undistorted_[i];
  }
  // Gross misses (a neighbouring edge, an occluder) against the quad as it is.
  const Eigen::Matrix3d H0_inv = H0.inverse();
  std::erase_if(crossings_, [&](const Crossing& k) {
    return std::abs(residual_px(H0_inv, k)) > kMaxResidualCells * cell_px;
  });

  // r - s δ_applied = a (δ - δ_applied), a = s + 1 - 2c/n, against the quad moved by δ_applied;
  // one δ for the edges x = c (and the sides x = 0, n), one for y = c: how a step is blurred
  // differs with its direction against the pixel grid, and so does its bias.
  const auto coefficient = [n](const PatternEdge& e) { return e.white_side + 1.0 - 2.0 * e.c / n; };
  // On small markers the difference between the directions drowns in the noise of halving the
  // crossings (a 30 px marker's depth rests on a few hundredths of a pixel): one for both.
  const bool per_axis = cell_px >= kPerAxisMinCellPx;
  std::array<double, 2> bias = {0, 0}, sum_aa = {0, 0};
  double rms = 0;
  for (int iter = 0; iter < kIterations; ++iter) {
    const Eigen::Matrix3d H_inv =
        iter == 0 ? H0_inv : square_to_quad(n, shrink_quad(quad, bias)).inverse();
    residuals_.resize(crossings_.size());
    std::array<double, 2> step = {0, 0};
    // Per axis, least squares; an axis with too little of its own takes both axes' together.
    const auto solve = [&]() {
      std::array<double, 2> sum_ay = {0, 0};
      sum_aa = {0, 0};
      for (size_t k = 0; k < crossings_.size(); ++k) {
        const PatternEdge& e = *crossings_[k].edge;
        const double a = coefficient(e);
        sum_ay[e.constant_x ? 0 : 1] += a * residuals_[k];
        sum_aa[e.constant_x ? 0 : 1] += a * a;
      }
      const double total_aa = sum_aa[0] + sum_aa[1];
      if (crossings_.size() < 2 || !(total_aa > 0)) return false;
      const double pooled = (sum_ay[0] + sum_ay[1]) / total_aa;
      for (size_t i = 0; i < 2; ++i) {
        step[i] = per_axis && sum_aa[i] >= kMinAxisInformation ? sum_ay[i] / sum_aa[i] : pooled;
      }
      return true;
    };
    // The scatter about the model; on the first pass, crossings far off it are dropped.
    const auto scatter = [&]() {
      double ss = 0;
      for (size_t k = 0; k < crossings_.size(); ++k) {
        const PatternEdge& e = *crossings_[k].edge;
        const double res = residuals_[k] - coefficient(e) * step[e.constant_x ? 0 : 1];
        ss += res * res;
      }
      return std::sqrt(ss / static_cast<double>(crossings_.size()));
    };
    for (size_t k = 0; k < crossings_.size(); ++k) {
      const PatternEdge& e = *crossings_[k].edge;
      residuals_[k] = residual_px(H_inv, crossings_[k]) - e.white_side * bias[e.constant_x ? 0 : 1];
    }
    if (!solve()) return out;
    rms = scatter();
    if (iter == 0) {
      const double limit = std::max(params_.outlier_floor_px, params_.outlier_sigmas * rms);
      size_t kept = 0;
      for (size_t k = 0; k < crossings_.size(); ++k) {
        const PatternEdge& e = *crossings_[k].edge;
        if (std::abs(residuals_[k] - coefficient(e) * step[e.constant_x ? 0 : 1]) > limit) continue;
        crossings_[kept] = crossings_[k];
        residuals_[kept] = residuals_[k];
        ++kept;
      }
      crossings_.resize(kept);
      residuals_.resize(kept);
      if (!solve()) return out;
      rms = scatter();
    }
    bias[0] += step[0];
    bias[1] += step[1];
  }
  const double total_aa = sum_aa[0] + sum_aa[1];
  out.axis_bias_px = bias;
  out.bias_px = (sum_aa[0] * bias[0] + sum_aa[1] * bias[1]) / total_aa;
  out.crossings = static_cast<int>(crossings_.size());
  out.sigma_px = rms / std::sqrt(total_aa);
  const double max_bias_px = params_.max_bias_cells * cell_px;
  out.valid = out.crossings >= params_.min_crossings && std::abs(bias[0]) <= max_bias_px &&
              std::abs(bias[1]) <= max_bias_px && std::isfinite(bias[0]) && std::isfinite(bias[1]);
  return out;
}

void EdgeBiasCorrector::begin_frame() { measured_.clear(); }

void EdgeBiasCorrector::measure(const cv::Mat& gray, const MarkerObservation& m,
                                const cv::Mat& linear_lut) {
  if (!params_.enabled) return;
  measured_.emplace_back(&m, measure_marker(gray, m.corners_px, m.id, linear_lut));
}

void EdgeBiasCorrector::apply(std::span<MarkerObservation> markers) {
  if (!params_.enabled) return;
  // The frame's estimate: the markers' own, weighted by their information.
  double sum_w = 0, sum_wb = 0;
  int crossings = 0;
  for (const auto& [m, e] : measured_) {
    if (!e.valid) continue;
    const double w = 1.0 / (e.sigma_px * e.sigma_px + 1e-8);
    sum_w += w;
    sum_wb += w * e.bias_px;
    crossings += e.crossings;
  }
  frame_ = {};
  if (sum_w > 0) {
    frame_.valid = true;
    frame_.bias_px = sum_wb / sum_w;
    frame_.sigma_px = 1.0 / std::sqrt(sum_w);
    frame_.crossings = crossings;
    if (running_.valid) {
      const double w = params_.running_weight;
      running_.bias_px += w * (frame_.bias_px - running_.bias_px);
      running_.sigma_px = std::hypot((1 - w) * running_.sigma_px, w * frame_.sigma_px);
      running_.crossings += crossings;
    } else {
      running_ = frame_;
    }
  }
  for (MarkerObservation& m : markers) {
    for (const auto& [measured, e] : measured_) {
      if (measured != &m) continue;
      // Its own per axis; the frame's or the camera's (pooled over directions) in its place.
      const EdgeBiasEstimate& pooled = frame_.valid ? frame_ : running_;
      if (e.valid) {
        shift_outer_edges(m.corners_px, e.axis_bias_px, intrinsics_, distorted_, undistorted_);
      } else if (pooled.valid) {
        shift_outer_edges(m.corners_px, {pooled.bias_px, pooled.bias_px}, intrinsics_, distorted_,
                          undistorted_);
      }
      break;
    }
  }
}

}  // namespace cubexr::vision

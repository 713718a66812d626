#include "core/vision/edge_tracker.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <utility>

#include "core/vision/linear_sampling.hpp"
#include "core/vision/marker_image.hpp"

namespace cubexr::vision {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kAcrossSamples = 2;  // pattern samples per model profile step (at ±1/4 step)
constexpr double kSmearStepPx = 2.0;  // spacing of the pattern samples along the smear
constexpr size_t kCoarseStride = 3;   // the coarse search uses every third sample
constexpr double kMinObservedVariance = 1e-6;  // a flat observed window: no edge (a finger)

bool inside(const cv::Mat& gray, double x, double y) {
  return x >= 0.0 && y >= 0.0 && x < gray.cols - 1 && y < gray.rows - 1;
}

// Tukey's biweight for a residual already divided by its cut-off.
double tukey_weight(double u) {
  if (std::abs(u) >= 1.0) return 0.0;
  const double a = 1.0 - u * u;
  return a * a;
}

Eigen::Matrix3d small_rotation(const Eigen::Vector3d& dtheta) {
  const double angle = dtheta.norm();
  return angle > 0.0 ? Eigen::AngleAxisd(angle, dtheta / angle).toRotationMatrix()
                     : Eigen::Matrix3d::Identity();
}

}  // namespace

Eigen::Vector3d displacement_over_exposure(const Eigen::Isometry3d& T_C_B,
                                           const ExposureMotion& motion,
                                           const Eigen::Vector3d& p_B) {
  const Eigen::Vector3d p_C = T_C_B * p_B;
  return (motion.w_C_rad_s.cross(p_C - T_C_B.translation()) + motion.v_C_m_s) *
         motion.exposure_s;
}

double smear_px(const Eigen::Isometry3d& T_C_B, const ExposureMotion& motion,
                const Eigen::Vector3d& p_B, const CameraIntrinsics& intrinsics) {
  const Eigen::Vector3d p_C = T_C_B * p_B;
  const Eigen::Vector3d d = displacement_over_exposure(T_C_B, motion, p_B);
  if (!(p_C.z() > 0)) return 0.0;
  // Pinhole Jacobian: enough for a gate on the smear's length.
  const double z = p_C.z();
  const double dx = intrinsics.fx() * (d.x() / z - p_C.x() * d.z() / (z * z));
  const double dy = intrinsics.fy() * (d.y() / z - p_C.y() * d.z() / (z * z));
  return std::hypot(dx, dy);
}

EdgeTracker::EdgeTracker(CubeModel model, CameraIntrinsics intrinsics, EdgeTrackerParams params)
    : model_(std::move(model)), intrinsics_(std::move(intrinsics)), params_(params) {
  if (!(params_.profile_step_px > 0) || params_.samples_per_cell_side < 1 ||
      !(params_.max_profile_half_px >= params_.profile_half_px)) {
    throw std::invalid_argument(
        "EdgeTracker: params profile_step_px > 0, samples_per_cell_side >= 1 and "
        "max_profile_half_px >= profile_half_px are required");
  }
  const int cells = model_.family.cells();
  const double s = model_.marker_size_m;
  cell_m_ = s / cells;
  for (size_t f = 0; f < model_.faces.size(); ++f) {
    FacePattern p;
    p.marker_id = model_.faces[f].marker_id;
    p.cells = cells;
    p.white.assign(static_cast<size_t>(cells * cells), 1);
    // The seed marker is not a grid of cells (a square in a square, an orientation dot): only
    // its outer square is modelled, the inside taken as black.
    if (p.marker_id >= 0 && model_.family.kind == MarkerKind::kSeed) {
      std::fill(p.white.begin(), p.white.end(), 0);
    } else if (p.marker_id >= 0) {
      const cv::Mat image = marker_image(model_.family, p.marker_id, 1);
      for (int r = 0; r < cells; ++r) {
        for (int c = 0; c < cells; ++c) {
          p.white[static_cast<size_t>(r * cells + c)] = image.at<uchar>(r, c) > 127 ? 1 : 0;
        }
      }
    }
    patterns_.push_back(std::move(p));
    if (patterns_.back().marker_id < 0) continue;

    // Cell r, c of the marker (row 0 at the top, +v); outside it the face is white.
    const FacePattern& pat = patterns_.back();
    const auto white = [&](int r, int c) {
      return (r < 0 || c < 0 || r >= cells || c >= cells) ? 1
                                                          : pat.white[static_cast<size_t>(r * cells + c)];
    };
    const auto add_side = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                              const Eigen::Vector2d& normal_to_white) {
      const int n = params_.samples_per_cell_side;
      for (int k = 0; k < n; ++k) {
        // (k + 1) / (n + 1): away from the cell's corners, where another edge may meet.
        const double a = static_cast<double>(k + 1) / (n + 1);
        samples_.push_back({static_cast<int>(f), from + a * (to - from), (to - from).normalized(),
                            normal_to_white});
      }
    };
    const double half = 0.5 * s;
    for (int r = 0; r < cells; ++r) {
      for (int c = -1; c < cells; ++c) {  // between cell (r, c) and (r, c + 1)
        if (white(r, c) == white(r, c + 1)) continue;
        const double x = -half + (c + 1) * cell_m_;
        add_side({x, half - r * cell_m_}, {x, half - (r + 1) * cell_m_},
                 Eigen::Vector2d(white(r, c + 1) ? 1.0 : -1.0, 0.0));
      }
    }
    for (int r = -1; r < cells; ++r) {
      for (int c = 0; c < cells; ++c) {  // between cell (r, c) and (r + 1, c) below it
        if (white(r, c) == white(r + 1, c)) continue;
        const double y = half - (r + 1) * cell_m_;
        add_side({-half + c * cell_m_, y}, {-half + (c + 1) * cell_m_, y},
                 Eigen::Vector2d(0.0, white(r + 1, c) ? -1.0 : 1.0));
      }
    }
  }
  max_half_ = static_cast<int>(std::ceil(params_.max_profile_half_px / params_.profile_step_px));
  const double sigma = params_.optical_blur_px / params_.profile_step_px;  // in profile steps
  if (sigma > 0.0) {
    const int radius = static_cast<int>(std::ceil(3.0 * sigma));
    double sum = 0;
    for (int d = -radius; d <= radius; ++d) {
      gaussian_.push_back(std::exp(-0.5 * d * d / (sigma * sigma)));
      sum += gaussian_.back();
    }
    for (double& w : gaussian_) w /= sum;
  }
  active_.reserve(samples_.size());
  model_profiles_.reserve(samples_.size() * static_cast<size_t>(2 * max_half_ + 1));
}

double EdgeTracker::pattern_at(const FacePattern& f, const Eigen::Vector2d& p_M) const {
  const double face_half = 0.5 * model_.edge_m;
  if (std::abs(p_M.x()) > face_half || std::abs(p_M.y()) > face_half) return kNaN;
  const double half = 0.5 * model_.marker_size_m;
  if (std::abs(p_M.x()) >= half || std::abs(p_M.y()) >= half) return 1.0;
  const int c = std::clamp(static_cast<int>((p_M.x() + half) / cell_m_), 0, f.cells - 1);
  const int r = std::clamp(static_cast<int>((half - p_M.y()) / cell_m_), 0, f.cells - 1);
  return f.white[static_cast<size_t>(r * f.cells + c)];
}

// Projects the active samples' points (then the decoded corners) at T_C_B: pixels, the normals
// and the pixel Jacobians in PoseEstimate's parametrisation. cv::projectPoints on the rotated
// points with rvec = 0, tvec = p: its Jacobian wrt rvec is then the left rotation in C
// (marker_pose.cpp's reproject does the same).
void EdgeTracker::project(const Eigen::Isometry3d& T_C_B) {
  rotated_.clear();
  const Eigen::Matrix3d R = T_C_B.linear();
  for (const Active& a : active_) {
    const Eigen::Vector3d y = R * a.p_B;
    rotated_.emplace_back(y.x(), y.y(), y.z());
  }
  for (const cv::Point3d& c : corner_p_B_) {
    const Eigen::Vector3d y = R * Eigen::Vector3d(c.x, c.y, c.z);
    rotated_.emplace_back(y.x(), y.y(), y.z());
  }
  point_jacobians_.resize(rotated_.size());
  projected_.resize(rotated_.size());
  if (rotated_.empty()) return;
  const Eigen::Vector3d p = T_C_B.translation();
  cv::projectPoints(rotated_, cv::Vec3d::all(0.0), cv::Vec3d(p.x(), p.y(), p.z()),
                    intrinsics_.camera_matrix, intrinsics_.distortion, projected_, jacobian_);
  for (size_t i = 0; i < rotated_.size(); ++i) {
    for (int r = 0; r < 2; ++r) {
      const double* row = jacobian_.ptr<double>(static_cast<int>(2 * i) + r);
      for (int k = 0; k < 6; ++k) point_jacobians_[i](r, k) = row[k];
    }
  }
  for (size_t i = 0; i < active_.size(); ++i) active_[i].px = projected_[i];
}

// The samples on faces predicted visible, with their model profiles at T_C_B (kept for the
// frame: a few millimetres and degrees of pose change do not change a profile's shape).
void EdgeTracker::activate(const Eigen::Isometry3d& T_C_B,
                           const std::optional<ExposureMotion>& motion) {
  active_.clear();
  model_profiles_.clear();
  std::array<bool, 6> face_on{};
  for (size_t f = 0; f < model_.faces.size(); ++f) {
    const CubeFace& face = model_.faces[f];
    if (face.marker_id < 0) continue;
    const Eigen::Vector3d centre_C = T_C_B * model_.face_centre_B(face);
    const Eigen::Vector3d normal_C = T_C_B.linear() * face.normal_B;
    const double c = normal_C.dot(-centre_C.normalized());
    face_on[f] = centre_C.z() > 0 && std::acos(std::clamp(c, -1.0, 1.0)) < params_.max_view_angle_rad;
  }
  for (size_t i = 0; i < samples_.size(); ++i) {
    const ModelSample& m = samples_[i];
    if (!face_on[static_cast<size_t>(m.face)]) continue;
    const CubeFace& face = model_.faces[static_cast<size_t>(m.face)];
    Active a{};
    a.model = static_cast<int>(i);
    a.p_B = model_.face_centre_B(face) + m.p_M.x() * face.u_B + m.p_M.y() * face.v_B;
    active_.push_back(a);
  }
  project(T_C_B);

  const Eigen::Matrix3d R = T_C_B.linear();
  const double step = params_.profile_step_px;
  const int stride = 2 * max_half_ + 1;
  size_t kept = 0;
  for (size_t i = 0; i < active_.size(); ++i) {
    Active a = active_[i];
    const ModelSample& m = samples_[static_cast<size_t>(a.model)];
    const CubeFace& face = model_.faces[static_cast<size_t>(m.face)];
    const FacePattern& pattern = patterns_[static_cast<size_t>(m.face)];
    const Eigen::Matrix<double, 2, 3> d_px_d_C = point_jacobians_[i].rightCols<3>();
    Eigen::Matrix2d J_face;  // pixels per metre along the marker's x, y
    J_face.col(0) = d_px_d_C * (R * face.u_B);
    J_face.col(1) = d_px_d_C * (R * face.v_B);
    if (!(std::abs(J_face.determinant()) > 1e-9)) continue;
    const Eigen::Matrix2d face_per_px = J_face.inverse();
    Eigen::Vector2d tangent = J_face * m.dir_M;
    Eigen::Vector2d normal(-tangent.y(), tangent.x());
    normal.normalize();
    if (normal.dot(J_face * m.normal_M) < 0) normal = -normal;
    a.normal = cv::Point2d(normal.x(), normal.y());

    const Eigen::Vector2d smear_px =
        motion ? Eigen::Vector2d(d_px_d_C * displacement_over_exposure(T_C_B, *motion, a.p_B))
               : Eigen::Vector2d::Zero();
    const double smear_normal = std::abs(smear_px.dot(normal));
    a.half = std::min(
        max_half_,
        static_cast<int>(std::ceil((params_.profile_half_px + 0.5 * smear_normal) / step)));
    const int sub = std::max(1, static_cast<int>(std::ceil(smear_px.norm() / kSmearStepPx)));

    // Sharp pattern averaged along the smear, then the optical Gaussian; unknown off the face.
    // Written in slot `kept` (reserved for every sample: no reallocation).
    model_profiles_.resize((kept + 1) * static_cast<size_t>(stride));
    float* profile = model_profiles_.data() + kept * static_cast<size_t>(stride) + max_half_;
    a.lo = -a.half;
    a.hi = a.half;
    for (int k = -a.half; k <= a.half; ++k) {
      double sum = 0;
      bool known = true;
      // Each profile value is the pattern's mean over its step (kAcrossSamples points placed
      // symmetrically, never on an edge: a point sample at the edge would shift the model's
      // step by half a profile step) and along the smear.
      for (int q = 0; q < kAcrossSamples && known; ++q) {
        const double across = (k + (q + 0.5) / kAcrossSamples - 0.5) * step;
        for (int j = 0; j < sub && known; ++j) {
          const double tau = (j + 0.5) / sub - 0.5;
          const Eigen::Vector2d offset_px = across * normal + tau * smear_px;
          const double v = pattern_at(pattern, m.p_M + face_per_px * offset_px);
          known = std::isfinite(v);
          sum += v;
        }
      }
      if (!known) {
        if (k < 0) a.lo = k + 1;
        else if (k < a.hi) a.hi = k - 1;
        profile[k] = 0.0f;
        continue;
      }
      profile[k] = static_cast<float>(sum / (sub * kAcrossSamples));
    }
    const int min_side = static_cast<int>(std::ceil(1.0 / step));
    if (a.lo > -min_side || a.hi < min_side) continue;
    if (!gaussian_.empty()) {
      const int radius = static_cast<int>(gaussian_.size() / 2);
      float blurred[2 * 64 + 1];
      const int n = a.hi - a.lo + 1;
      if (n > 2 * 64 + 1) continue;
      for (int k = a.lo; k <= a.hi; ++k) {
        double acc = 0;
        for (int d = -radius; d <= radius; ++d) {
          acc += gaussian_[static_cast<size_t>(d + radius)] * profile[std::clamp(k + d, a.lo, a.hi)];
        }
        blurred[k - a.lo] = static_cast<float>(acc);
      }
      for (int k = a.lo; k <= a.hi; ++k) profile[k] = blurred[k - a.lo];
    }
    float lo_v = 1.0f, hi_v = 0.0f;
    for (int k = a.lo; k <= a.hi; ++k) {
      lo_v = std::min(lo_v, profile[k]);
      hi_v = std::max(hi_v, profile[k]);
    }
    if (hi_v - lo_v < params_.min_model_contrast) continue;
    // Zero mean, unit norm over the known window: the NCC's model side, once.
    double mean = 0;
    for (int k = a.lo; k <= a.hi; ++k) mean += profile[k];
    mean /= (a.hi - a.lo + 1);
    double norm = 0;
    for (int k = a.lo; k <= a.hi; ++k) {
      profile[k] = static_cast<float>(profile[k] - mean);
      norm += profile[k] * profile[k];
    }
    norm = std::sqrt(norm);
    for (int k = a.lo; k <= a.hi; ++k) profile[k] = static_cast<float>(profile[k] / norm);
    active_[kept++] = a;
  }
  active_.resize(kept);
  model_profiles_.resize(kept * static_cast<size_t>(stride));
}

// For each active sample: the shift along its normal (within ±search_px) where the observed
// profile matches the model's best (NCC), with a parabola through the best three shifts.
void EdgeTracker::measure(const cv::Mat& gray, const float* lut, double search_px) {
  const double step = params_.profile_step_px;
  const int shifts = static_cast<int>(std::ceil(search_px / step));
  const int stride = 2 * max_half_ + 1;
  for (size_t i = 0; i < active_.size(); ++i) {
    Active& a = active_[i];
    a.found = false;
    const float* model = model_profiles_.data() + i * static_cast<size_t>(stride) + max_half_;
    const int first = a.lo - shifts, last = a.hi + shifts;
    const double x0 = a.px.x + first * step * a.normal.x, y0 = a.px.y + first * step * a.normal.y;
    const double x1 = a.px.x + last * step * a.normal.x, y1 = a.px.y + last * step * a.normal.y;
    if (!inside(gray, x0, y0) || !inside(gray, x1, y1)) continue;
    observed_.resize(static_cast<size_t>(last - first + 1));
    for (int k = first; k <= last; ++k) {
      observed_[static_cast<size_t>(k - first)] = sample_linear(
          gray, lut, a.px.x + k * step * a.normal.x, a.px.y + k * step * a.normal.y);
    }
    const int n = a.hi - a.lo + 1;
    // Running sums of the observed profile: each shift's mean and variance in O(1).
    prefix_.resize(observed_.size() + 1);
    prefix_sq_.resize(observed_.size() + 1);
    prefix_[0] = prefix_sq_[0] = 0;
    for (size_t k = 0; k < observed_.size(); ++k) {
      prefix_[k + 1] = prefix_[k] + observed_[k];
      prefix_sq_[k + 1] = prefix_sq_[k] + static_cast<double>(observed_[k]) * observed_[k];
    }
    double best = -2.0, before = 0, after = 0, best_gain = 0;
    int best_j = 0;
    double prev = -2.0;
    for (int j = -shifts; j <= shifts; ++j) {
      const int start = a.lo + j - first;
      const float* o = observed_.data() + start;
      double dot = 0;
      for (int k = 0; k < n; ++k) dot += o[k] * model[a.lo + k];
      const double sum = prefix_[static_cast<size_t>(start + n)] - prefix_[static_cast<size_t>(start)];
      const double sum_sq =
          prefix_sq_[static_cast<size_t>(start + n)] - prefix_sq_[static_cast<size_t>(start)];
      const double var = sum_sq - sum * sum / n;
      // The model is zero-mean with unit norm: Σ (o - ō) m = Σ o m.
      const double ncc = var > kMinObservedVariance ? dot / std::sqrt(var) : -1.0;
      if (ncc > best) {
        best = ncc;
        best_gain = dot;  // least-squares gain of o against the unit model
        best_j = j;
        before = prev;
        after = -2.0;
      } else if (j == best_j + 1) {
        after = ncc;
      }
      prev = ncc;
    }
    // At the end of the range: the edge is farther than searched (or another edge is better).
    if (best < params_.ncc_min || std::abs(best_j) == shifts) continue;
    const double denom = before - 2.0 * best + after;
    const double frac = denom < 0 ? std::clamp(0.5 * (before - after) / denom, -0.5, 0.5) : 0.0;
    // Observed o(t + δ) matches the model m(t): the edge sits at +δ along the normal.
    a.delta_px = (best_j + frac) * step;
    a.ncc = best;
    a.gain = best_gain;
    a.found = true;
  }
  // Ink under one face's light has one contrast: a match of another gain is not this edge (a
  // finger's outline against the white, a shadow).
  for (size_t f = 0; f < model_.faces.size(); ++f) {
    abs_residuals_.clear();
    for (const Active& a : active_) {
      if (a.found && samples_[static_cast<size_t>(a.model)].face == static_cast<int>(f)) {
        abs_residuals_.push_back(a.gain);
      }
    }
    if (abs_residuals_.empty()) continue;
    auto mid = abs_residuals_.begin() + static_cast<std::ptrdiff_t>(abs_residuals_.size() / 2);
    std::nth_element(abs_residuals_.begin(), mid, abs_residuals_.end());
    const double median_gain = *mid;
    for (Active& a : active_) {
      if (a.found && samples_[static_cast<size_t>(a.model)].face == static_cast<int>(f) &&
          std::abs(a.gain - median_gain) > params_.gain_tolerance * median_gain) {
        a.found = false;
      }
    }
  }
}

// The image translation that best aligns the projected edges: Σ over samples of the linear
// contrast across each edge, in its expected polarity, at the shifted position.
cv::Point2d EdgeTracker::coarse_shift(const cv::Mat& gray, const float* lut) const {
  const auto score = [&](double dx, double dy) {
    double s = 0;
    for (size_t i = 0; i < active_.size(); i += kCoarseStride) {
      const Active& a = active_[i];
      const double h = 0.6 * params_.coarse_step_px;  // the probe spans the step: no shift missed
      const double xb = a.px.x + dx + h * a.normal.x, yb = a.px.y + dy + h * a.normal.y;
      const double xd = a.px.x + dx - h * a.normal.x, yd = a.px.y + dy - h * a.normal.y;
      if (!inside(gray, xb, yb) || !inside(gray, xd, yd)) continue;
      s += lut[gray.at<uchar>(static_cast<int>(yb + 0.5), static_cast<int>(xb + 0.5))] -
           lut[gray.at<uchar>(static_cast<int>(yd + 0.5), static_cast<int>(xd + 0.5))];
    }
    return s;
  };
  const double range = params_.coarse_range_px, step = params_.coarse_step_px;
  cv::Point2d best(0, 0);
  double best_score = score(0, 0);
  for (double dy = -range; dy <= range + 1e-9; dy += step) {
    for (double dx = -range; dx <= range + 1e-9; dx += step) {
      const double s = score(dx, dy);
      if (s > best_score) {
        best_score = s;
        best = {dx, dy};
      }
    }
  }
  const cv::Point2d centre = best;
  for (double dy = -step; dy <= step + 1e-9; dy += 1.0) {
    for (double dx = -step; dx <= step + 1e-9; dx += 1.0) {
      const double s = score(centre.x + dx, centre.y + dy);
      if (s > best_score) {
        best_score = s;
        best = {centre.x + dx, centre.y + dy};
      }
    }
  }
  return best;
}

// IRLS at the current projection: edge samples (residual δ − nᵀJξ) and decoded corners
// (observed − projected − Jξ), Tukey weights on residuals scaled by their robust sigma. Applies
// the step to T_C_B; `information` = Σ w JᵀJ (unscaled), `sigma2` the weighted residual variance.
bool EdgeTracker::solve(Eigen::Isometry3d& T_C_B, Eigen::Matrix<double, 6, 6>& information,
                        double& sigma2) {
  Eigen::Matrix<double, 6, 1> xi = Eigen::Matrix<double, 6, 1>::Zero();
  const size_t n_edges = active_.size();
  const auto edge_residual = [&](size_t i, const Eigen::Matrix<double, 6, 1>& x,
                                 Eigen::Matrix<double, 1, 6>& row) {
    const Active& a = active_[i];
    row = Eigen::Vector2d(a.normal.x, a.normal.y).transpose() * point_jacobians_[i];
    return a.delta_px - row.dot(x);
  };
  double sigma = params_.min_residual_sigma_px;
  bool any = false;
  for (int it = 0; it < params_.irls_iterations; ++it) {
    // Robust scale from the residuals at the current step.
    abs_residuals_.clear();
    Eigen::Matrix<double, 1, 6> row;
    for (size_t i = 0; i < n_edges; ++i) {
      if (active_[i].found) abs_residuals_.push_back(std::abs(edge_residual(i, xi, row)));
    }
    if (!abs_residuals_.empty()) {
      auto mid = abs_residuals_.begin() + static_cast<std::ptrdiff_t>(abs_residuals_.size() / 2);
      std::nth_element(abs_residuals_.begin(), mid, abs_residuals_.end());
      sigma = std::max(params_.min_residual_sigma_px, 1.4826 * *mid);
    }
    const double cutoff = params_.tukey_c * sigma;
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    double wsum = 0, wr2 = 0;
    for (size_t i = 0; i < n_edges; ++i) {
      Active& a = active_[i];
      a.weight = 0;
      if (!a.found) continue;
      const double r = edge_residual(i, xi, row);
      a.weight = tukey_weight(r / cutoff);
      if (a.weight <= 0) continue;
      // Linear in ξ about the projection: the residual for the total step is δ − row·ξ_total.
      A += a.weight * row.transpose() * row;
      b += a.weight * row.transpose() * a.delta_px;
      wsum += a.weight;
      wr2 += a.weight * r * r;
    }
    for (size_t c = 0; c < corner_p_B_.size(); ++c) {
      const Eigen::Matrix<double, 2, 6>& J = point_jacobians_[n_edges + c];
      const Eigen::Vector2d observed(corner_px_[c].x, corner_px_[c].y);
      const Eigen::Vector2d projected(projected_[n_edges + c].x, projected_[n_edges + c].y);
      const Eigen::Vector2d d = observed - projected;
      const Eigen::Vector2d r = d - J * xi;
      const double w =
          params_.decoded_corner_weight * tukey_weight(r.norm() / std::max(cutoff, 3.0 * corner_sigma_[c]));
      if (w <= 0) continue;
      A += w * J.transpose() * J;
      b += w * J.transpose() * d;
      wsum += 2 * w;
      wr2 += w * r.squaredNorm();
    }
    if (wsum < 6) return false;
    const Eigen::Matrix<double, 6, 1> next = A.ldlt().solve(b);
    if (!next.allFinite()) return false;
    information = A;
    sigma2 = std::max(wr2 / std::max(wsum - 6.0, 1.0),
                      params_.min_residual_sigma_px * params_.min_residual_sigma_px * 0.25);
    const bool converged = (next - xi).norm() < 1e-7;
    xi = next;
    any = true;
    if (converged) break;
  }
  if (!any) return false;
  T_C_B.linear() = small_rotation(xi.head<3>()) * T_C_B.linear();
  T_C_B.translation() += xi.tail<3>();
  return T_C_B.matrix().allFinite() && T_C_B.translation().z() > 0;
}

const EdgeTrackResult& EdgeTracker::track(const cv::Mat& gray, const cv::Mat& linear_lut,
                                          const Eigen::Isometry3d& start_T_C_B,
                                          const std::vector<MarkerObservation>& decoded,
                                          const std::optional<ExposureMotion>& motion) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("EdgeTracker: gray must be CV_8UC1");
  if (linear_lut.type() != CV_32F || linear_lut.total() != 256) {
    throw std::invalid_argument("EdgeTracker: linear_lut must be a 256-entry CV_32F table");
  }
  result_ = EdgeTrackResult{};
  const float* lut = linear_lut.ptr<float>();

  decoded_ids_.clear();
  corner_p_B_.clear();
  corner_px_.clear();
  corner_sigma_.clear();
  for (const MarkerObservation& m : decoded) {
    const CubeFace* face = model_.face_for_marker(m.id);
    if (face == nullptr) continue;
    // A smeared marker's corners are where the decoder's quad fit put the blurred outline.
    if (motion && smear_px(start_T_C_B, *motion, model_.face_centre_B(*face), intrinsics_) >
                      params_.max_corner_smear_px) {
      continue;
    }
    decoded_ids_.push_back(m.id);
    const auto corners_B = model_.marker_corners_B(*face);
    for (size_t k = 0; k < 4; ++k) {
      corner_p_B_.emplace_back(corners_B[k].x(), corners_B[k].y(), corners_B[k].z());
      corner_px_.push_back(m.corners_px[k]);
      corner_sigma_.push_back(m.corner_sigma_px);
    }
  }
  result_.decoded_corners = static_cast<int>(corner_p_B_.size());

  Eigen::Isometry3d T = start_T_C_B;
  activate(T, motion);
  if (corner_p_B_.empty() && !active_.empty()) {
    const cv::Point2d shift = coarse_shift(gray, lut);
    if (shift != cv::Point2d(0, 0)) {
      result_.coarse_search = true;
      // The cube moved parallel to the image plane by the shift, at its depth.
      const double z = T.translation().z();
      T.translation() += Eigen::Vector3d(shift.x * z / intrinsics_.fx(), shift.y * z / intrinsics_.fy(), 0.0);
    }
  }

  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  double sigma2 = 0;
  bool solved = false;
  for (const double search : params_.search_px) {
    project(T);
    measure(gray, lut, search);
    solved = solve(T, information, sigma2);
    if (!solved) break;
  }
  result_.samples = static_cast<int>(active_.size());
  if (!solved) return result_;

  double r2 = 0;
  for (const Active& a : active_) {
    if (!a.found || a.weight <= 0) continue;
    ++result_.inliers;
    r2 += a.delta_px * a.delta_px;
  }
  result_.rms_px = result_.inliers > 0 ? std::sqrt(r2 / result_.inliers) : 0.0;

  PoseEstimate& pose = result_.pose;
  pose.q_C_B = Eigen::Quaterniond(T.linear()).normalized();
  pose.p_C_B = T.translation();
  pose.reprojection_rms_px = result_.rms_px;
  pose.corners_used = result_.decoded_corners;
  for (const int id : decoded_ids_) pose.marker_ids.push_back(id);
  // And the markers whose edges carried the fit.
  for (const CubeFace& face : model_.faces) {
    int on_face = 0;
    for (const Active& a : active_) {
      const ModelSample& m = samples_[static_cast<size_t>(a.model)];
      on_face += (a.found && a.weight > 0 && model_.faces[static_cast<size_t>(m.face)].marker_id ==
                                                   face.marker_id)
                     ? 1
                     : 0;
    }
    const bool listed = std::find(pose.marker_ids.begin(), pose.marker_ids.end(),
                                  face.marker_id) != pose.marker_ids.end();
    if (on_face >= params_.min_inliers_per_marker && !listed) pose.marker_ids.push_back(face.marker_id);
  }
  const Eigen::Matrix<double, 6, 6> covariance =
      params_.covariance_inflation * sigma2 * information.inverse();
  if (!covariance.allFinite()) return result_;
  pose.covariance = covariance;

  const double support =
      result_.inliers + params_.decoded_corner_weight * result_.decoded_corners;
  const bool enough = support >= params_.min_inliers;
  const bool agree = result_.decoded_corners > 0 ||
                     (result_.samples > 0 &&
                      result_.inliers >= params_.min_inlier_fraction * result_.samples);
  const auto largest_sigma = [](const Eigen::Matrix3d& block) {
    return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                       block, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff()));
  };
  const double position_sigma = largest_sigma(covariance.bottomRightCorner<3, 3>());
  const double rotation_sigma = largest_sigma(covariance.topLeftCorner<3, 3>());
  const double correction_rad =
      Eigen::Quaterniond(T.linear()).angularDistance(Eigen::Quaterniond(start_T_C_B.linear()));
  const double correction_m = (T.translation() - start_T_C_B.translation()).norm();
  pose.ok = enough && agree && result_.rms_px <= params_.max_rms_px &&
            position_sigma <= params_.max_position_sigma_m &&
            rotation_sigma <= params_.max_rotation_sigma_rad &&
            correction_rad <= params_.max_correction_rad && correction_m <= params_.max_correction_m;
  return result_;
}

}  // namespace cubexr::vision

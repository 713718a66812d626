#include "core/tracker/camera_registration.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cubexr::tracker {
namespace {

std::string millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f mm", metres * 1e3);
  return text;
}

// s² is the middle eigenvalue of the points' covariance (1/n) X Xᵀ, X the centred 3×n matrix:
// the same as (σ₂ of X)² / n, without an SVD of a 3×n matrix.
template <typename Pick>
double spread_of(const std::vector<size_t>& used, Pick pick) {
  if (used.size() < 2) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const size_t i : used) mean += pick(i);
  mean /= static_cast<double>(used.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const size_t i : used) {
    const Eigen::Vector3d d = pick(i) - mean;
    covariance += d * d.transpose();
  }
  covariance /= static_cast<double>(used.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance,
                                                             Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, solver.eigenvalues()(1)));  // ascending: (1) is the middle one
}

double pair_spread(const std::vector<RegistrationPair>& pairs, const std::vector<size_t>& used) {
  return std::min(spread_of(used, [&](size_t i) -> const Eigen::Vector3d& { return pairs[i].p_C; }),
                  spread_of(used, [&](size_t i) -> const Eigen::Vector3d& { return pairs[i].p_S; }));
}

Eigen::Isometry3d fit(const std::vector<RegistrationPair>& pairs, const std::vector<size_t>& used) {
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(used.size()));
  Eigen::Matrix3Xd dst(3, static_cast<Eigen::Index>(used.size()));
  for (size_t k = 0; k < used.size(); ++k) {
    src.col(static_cast<Eigen::Index>(k)) = pairs[used[k]].p_C;
    dst.col(static_cast<Eigen::Index>(k)) = pairs[used[k]].p_S;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = Eigen::umeyama(src, dst, /*with_scaling=*/false);
  return T;
}

}  // namespace

double point_spread_m(const std::vector<Eigen::Vector3d>& points) {
  std::vector<size_t> all(points.size());
  std::iota(all.begin(), all.end(), size_t{0});
  return spread_of(all, [&](size_t i) -> const Eigen::Vector3d& { return points[i]; });
}

CameraRegistration register_camera(const std::vector<RegistrationPair>& pairs,
                                   const CameraRegistrationParams& params) {
  const size_t min_pairs = std::max<size_t>(params.min_pairs, 3);
  if (pairs.size() < min_pairs) {
    throw std::invalid_argument("camera registration: too few pairs: " +
                                std::to_string(pairs.size()) + " (need at least " +
                                std::to_string(min_pairs) + ")");
  }
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (!pairs[i].p_C.allFinite() || !pairs[i].p_S.allFinite()) {
      throw std::invalid_argument("camera registration: pair " + std::to_string(i) +
                                  ": a coordinate is not a finite number");
    }
  }
  std::vector<size_t> used(pairs.size());
  std::iota(used.begin(), used.end(), size_t{0});
  CameraRegistration result;
  result.spread_m = pair_spread(pairs, used);
  if (!(result.spread_m >= params.min_spread_m)) {
    throw std::invalid_argument(
        "camera registration: degenerate geometry: the points are collinear or too close "
        "together (" + millimetres(result.spread_m) + " RMS from their best-fit line, need at least " +
        millimetres(params.min_spread_m) + "): hold the cube at places that span a plane");
  }

  const size_t max_rejected = static_cast<size_t>(
      std::floor(static_cast<double>(pairs.size()) * std::max(0.0, params.max_rejected_fraction)));
  result.residuals_m.resize(pairs.size());
  while (true) {
    result.T_S_C = fit(pairs, used);
    for (size_t i = 0; i < pairs.size(); ++i) {
      result.residuals_m[i] = (pairs[i].p_S - result.T_S_C * pairs[i].p_C).norm();
    }
    if (params.outlier_threshold_m <= 0.0 || result.rejected.size() >= max_rejected ||
        used.size() <= min_pairs) {
      break;
    }
    const auto worst = std::max_element(used.begin(), used.end(), [&](size_t a, size_t b) {
      return result.residuals_m[a] < result.residuals_m[b];
    });
    if (result.residuals_m[*worst] <= params.outlier_threshold_m) break;
    std::vector<size_t> rest = used;
    rest.erase(rest.begin() + (worst - used.begin()));
    const double rest_spread = pair_spread(pairs, rest);
    if (rest_spread < params.min_spread_m) break;  // the rest could not be fitted on its own
    result.rejected.push_back(*worst);
    result.spread_m = rest_spread;
    used = std::move(rest);
  }

  result.pairs_used = used.size();
  double sum_sq = 0.0;
  result.max_m = 0.0;
  for (const size_t i : used) {
    sum_sq += result.residuals_m[i] * result.residuals_m[i];
    result.max_m = std::max(result.max_m, result.residuals_m[i]);
  }
  result.rms_m = std::sqrt(sum_sq / static_cast<double>(used.size()));
  return result;
}

RegistrationPair pair_from(const PoseSnapshot& cube, const Eigen::Isometry3d& T_S_G,
                           const Eigen::Vector3d& offset_G) {
  if (!cube.world_aligned) {
    throw std::invalid_argument("camera registration: the tracker's world is not aligned yet");
  }
  if (!cube.position_tracked) {
    throw std::invalid_argument(
        "camera registration: the cube's position is not tracked by the camera");
  }
  RegistrationPair pair;
  pair.p_C = (cube.T_C_W() * cube.T_W_B()).translation();
  pair.p_S = T_S_G * offset_G;
  return pair;
}

}  // namespace cubexr::tracker

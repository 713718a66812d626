// The camera's registration in an XR reference space: T_S_C, which places the tracker's camera
// frame C in the OpenXR space S (STAGE by default), found from matched points.
//
// The user holds the cube against a tracked controller at a few places. At each one the cube's
// centre is known twice: in C from the tracker (p_C = translation of T_C_W T_W_B) and in S from
// the XR runtime (p_S = T_S_G offset_G: the controller's grip pose G and the fixed offset from the
// grip origin to the cube's centre, in the grip frame). The registration is the rigid transform
// that maps the first set onto the second in the least-squares sense:
//
//   (R, t) = argmin over R ∈ SO(3), t ∈ R³ of  Σ_i |p_S,i − (R p_C,i + t)|²,   T_S_C = [R | t].
//
// Closed form (Umeyama 1991, "Least-squares estimation of transformation parameters between two
// point patterns", without the scale): with the centroids μ_C, μ_S and the cross-covariance
// Σ = (1/n) Σ_i (p_S,i − μ_S)(p_C,i − μ_C)ᵀ = U D Vᵀ (SVD),
//   R = U diag(1, 1, det(U) det(V)) Vᵀ   (the sign keeps R a rotation, never a reflection),
//   t = μ_S − R μ_C.
// It is computed by Eigen::umeyama(src = p_C, dst = p_S, with_scaling = false).
//
// R is determined only when the points span a plane: collinear points leave the rotation about
// their line free, and points close together turn millimetre noise into large angles. The
// spread is measured as s = σ₂ / √n, with σ₁ ≥ σ₂ ≥ σ₃ the singular values of the 3×n matrix of
// centred points: the RMS distance of the points from their best-fit line (0 for collinear
// points), in metres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "core/tracker/pose_snapshot.hpp"

namespace cubexr::tracker {

// One place the cube was held: its centre in the camera frame and in the XR space.
struct RegistrationPair {
  Eigen::Vector3d p_C = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_S = Eigen::Vector3d::Zero();
};

struct CameraRegistrationParams {
  // Fewest pairs the fit accepts, and fewest that outlier rejection leaves. Three is the minimum
  // that fixes a rotation (a smaller value counts as 3); more let a bad pair show up in the
  // residuals.
  size_t min_pairs = 3;
  // Smallest spread s (RMS distance from the best-fit line, see above) of either point set, m.
  // At 5 cm, 1 mm of noise per point tilts the fit by about 1 mm / 5 cm ≈ 1°/√n.
  double min_spread_m = 0.05;
  // Pairs whose residual exceeds this after the fit are rejected, worst first, one at a time
  // with a refit after each (a single gross outlier pulls the least-squares fit enough that
  // good pairs can exceed the threshold too; removing only the worst avoids discarding them).
  // 0 or negative: no rejection. 3 cm is far above the tracker's and the runtime's error
  // (millimetres) and below a misplaced hold (the cube not against the controller).
  double outlier_threshold_m = 0.03;
  // At most this fraction of the pairs (rounded down) is rejected, and never below min_pairs or
  // below min_spread_m: when more pairs are bad the data is wrong as a whole (a wrong offset, a
  // wrong space), and a fit of the few that remain would hide it behind small residuals.
  double max_rejected_fraction = 0.25;
};

struct CameraRegistration {
  Eigen::Isometry3d T_S_C = Eigen::Isometry3d::Identity();
  double rms_m = 0.0;  // RMS residual over the pairs used
  double max_m = 0.0;  // largest residual over the pairs used
  // |p_S − T_S_C p_C| of every input pair, in input order (rejected ones included).
  std::vector<double> residuals_m;
  size_t pairs_used = 0;
  std::vector<size_t> rejected;  // indices into the input, in the order they were rejected
  double spread_m = 0.0;         // the smaller of the two sets' spreads, of the pairs used
};

// The least-squares T_S_C of `pairs` (see the top of this file). Throws std::invalid_argument
// naming the reason: fewer than min_pairs pairs, a non-finite coordinate (with the pair's
// index), or degenerate geometry (collinear or too close together: the spread and the limit).
CameraRegistration register_camera(const std::vector<RegistrationPair>& pairs,
                                   const CameraRegistrationParams& params = {});

// The spread s of a point set (see the top of this file), in metres; 0 for fewer than 2 points.
double point_spread_m(const std::vector<Eigen::Vector3d>& points);

// One pair from a tracker snapshot and the controller's grip pose: p_C = translation of
// T_C_W T_W_B (the cube's centre, the origin of B), p_S = T_S_G offset_G. Throws
// std::invalid_argument when the snapshot's position does not come from the camera (world not
// aligned, or position not tracked: a dead-reckoned position would register its drift).
RegistrationPair pair_from(const PoseSnapshot& cube, const Eigen::Isometry3d& T_S_G,
                           const Eigen::Vector3d& offset_G);

}  // namespace cubexr::tracker

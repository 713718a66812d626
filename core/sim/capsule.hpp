// A capsule: the points within radius_m of the segment a-b. The simulated hand's phalanges and
// palm are capsules (hand_model.hpp); the renderer intersects them with its rays.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace cubexr::sim {

struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

// The ray o + s d (d need not be unit) against the capsule's surface: the smallest s > 0 where
// it enters, and the outward unit normal there; false when it misses (or starts inside). The
// infinite cylinder about a-b first (|(p - a) x ba|^2 = r^2 |ba|^2, a quadratic in s), then, where
// that hit lies beyond an end, the end's sphere (a sphere at an end lies inside the cylinder, so
// a ray that misses the cylinder misses the caps too).
inline bool intersect_sphere(const Eigen::Vector3d& centre, double r2, const Eigen::Vector3d& o,
                             const Eigen::Vector3d& d, double& s) {
  const Eigen::Vector3d oc = o - centre;
  const double b = d.dot(oc), c = oc.dot(oc) - r2, dd = d.dot(d);
  const double h = b * b - dd * c;
  if (h < 0) return false;
  s = (-b - std::sqrt(h)) / dd;
  return s > 0;
}

inline bool intersect_capsule(const Capsule& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                              double& s, Eigen::Vector3d& normal) {
  const Eigen::Vector3d ba = c.b - c.a, oa = o - c.a;
  const double r2 = c.radius_m * c.radius_m;
  const double baba = ba.dot(ba), bard = ba.dot(d), baoa = ba.dot(oa);
  const double dd = d.dot(d), rdoa = d.dot(oa), oaoa = oa.dot(oa);
  const double qa = baba * dd - bard * bard;
  if (qa > 1e-18 * baba * dd) {
    const double qb = baba * rdoa - baoa * bard;
    const double qc = baba * oaoa - baoa * baoa - r2 * baba;
    const double h = qb * qb - qa * qc;
    if (h < 0) return false;
    const double t = (-qb - std::sqrt(h)) / qa;
    const double y = baoa + t * bard;  // position along the axis, x |ba|
    if (y > 0 && y < baba) {
      if (t <= 0) return false;
      s = t;
      normal = (oa + t * d - ba * (y / baba)).normalized();
      return true;
    }
  }
  // The end caps (a degenerate capsule, a ray along the axis, or a cylinder hit beyond an end).
  double sa = 0, sb = 0;
  const bool hit_a = intersect_sphere(c.a, r2, o, d, sa);
  const bool hit_b = intersect_sphere(c.b, r2, o, d, sb);
  if (!hit_a && !hit_b) return false;
  const bool use_a = hit_a && (!hit_b || sa < sb);
  s = use_a ? sa : sb;
  normal = (o + s * d - (use_a ? c.a : c.b)).normalized();
  return true;
}

}  // namespace cubexr::sim

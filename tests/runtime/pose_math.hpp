// Rigid transforms for locating spaces. Names follow the project convention: T_A_B maps points of
// B into A, so T_A_C = T_A_B * T_B_C.
#pragma once

#include <openxr/openxr.h>

#include <Eigen/Geometry>
#include <cmath>

namespace cubexr::test_runtime {

struct Pose {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

inline Pose operator*(const Pose& a, const Pose& b) {
  return {a.q * b.q, a.p + a.q * b.p};
}

inline Pose inverse(const Pose& a) {
  const Eigen::Quaterniond qi = a.q.conjugate();
  return {qi, -(qi * a.p)};
}

inline Pose from_xr(const XrPosef& x) {
  Pose out;
  out.q = Eigen::Quaterniond(x.orientation.w, x.orientation.x, x.orientation.y, x.orientation.z)
              .normalized();
  out.p = Eigen::Vector3d(x.position.x, x.position.y, x.position.z);
  return out;
}

inline XrPosef to_xr(const Pose& a) {
  XrPosef x;
  x.orientation = {static_cast<float>(a.q.x()), static_cast<float>(a.q.y()),
                   static_cast<float>(a.q.z()), static_cast<float>(a.q.w())};
  x.position = {static_cast<float>(a.p.x()), static_cast<float>(a.p.y()),
                static_cast<float>(a.p.z())};
  return x;
}

// The specification's valid-pose rule: a unit quaternion (within a float tolerance) and finite
// numbers; anything else is XR_ERROR_POSE_INVALID.
inline bool is_valid_pose(const XrPosef& x) {
  const XrQuaternionf& q = x.orientation;
  const double values[] = {q.x, q.y, q.z, q.w, x.position.x, x.position.y, x.position.z};
  for (const double v : values) {
    if (!std::isfinite(v)) return false;
  }
  const double norm =
      std::sqrt(double{q.x} * q.x + double{q.y} * q.y + double{q.z} * q.z + double{q.w} * q.w);
  return std::abs(norm - 1.0) <= 1e-2;  // the specification leaves the tolerance to the runtime
}

}  // namespace cubexr::test_runtime

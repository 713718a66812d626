#include "core/tracker/pose_snapshot.hpp"

#include <algorithm>
#include <cmath>

#include "core/tracker/motion_extrapolation.hpp"

namespace cubexr::tracker {

const char* to_string(TrackingState state) {
  switch (state) {
    case TrackingState::kSearching:
      return "searching";
    case TrackingState::kTracking:
      return "tracking";
    case TrackingState::kInertialOnly:
      return "inertial_only";
    case TrackingState::kLost:
      return "lost";
  }
  return "unknown";
}

Eigen::Isometry3d PoseSnapshot::T_W_B() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q_W_B_quat().normalized().toRotationMatrix();
  t.translation() = p_W_B_vec();
  return t;
}

Eigen::Isometry3d PoseSnapshot::T_C_W() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(q_C_W[0], q_C_W[1], q_C_W[2], q_C_W[3]).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p_C_W[0], p_C_W[1], p_C_W[2]);
  return t;
}

void PoseSnapshot::set_q_W_B(const Eigen::Quaterniond& q) {
  q_W_B = {q.w(), q.x(), q.y(), q.z()};
}
void PoseSnapshot::set_p_W_B(const Eigen::Vector3d& p) {
  p_W_B = {p.x(), p.y(), p.z()};
}
void PoseSnapshot::set_v_W_B(const Eigen::Vector3d& v) {
  v_W_B = {v.x(), v.y(), v.z()};
}
void PoseSnapshot::set_w_B(const Eigen::Vector3d& w) {
  w_B = {w.x(), w.y(), w.z()};
}
void PoseSnapshot::set_a_W_B(const Eigen::Vector3d& a) {
  a_W_B = {a.x(), a.y(), a.z()};
}
void PoseSnapshot::set_alpha_B(const Eigen::Vector3d& alpha) {
  alpha_B = {alpha.x(), alpha.y(), alpha.z()};
}

void PoseSnapshot::set_T_C_W(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  q_C_W = {q.w(), q.x(), q.y(), q.z()};
  p_C_W = {T.translation().x(), T.translation().y(), T.translation().z()};
}

PoseSnapshot predict(const PoseSnapshot& snapshot, int64_t t_ns, double max_horizon_s) {
  PoseSnapshot out = snapshot;
  out.t_ns = t_ns;
  const double horizon = std::max(0.0, max_horizon_s);
  const double dt = std::clamp(static_cast<double>(t_ns - snapshot.t_ns) * 1e-9, -horizon, horizon);
  const double tau_a = snapshot.acceleration_persistence_s;
  const double tau_alpha = snapshot.angular_acceleration_persistence_s;
  if (snapshot.orientation_valid) {
    // Over a fraction of a second the body rate's direction barely turns: one rotation vector.
    const Eigen::Vector3d rot =
        snapshot.w_B_vec() * dt + snapshot.alpha_B_vec() * fading_displacement(dt, tau_alpha);
    const double angle = rot.norm();
    if (angle > 0.0) {
      const Eigen::Quaterniond dq(Eigen::AngleAxisd(angle, rot / angle));
      out.set_q_W_B((snapshot.q_W_B_quat() * dq).normalized());
    }
    out.set_w_B(snapshot.w_B_vec() + snapshot.alpha_B_vec() * fading_velocity(dt, tau_alpha));
  }
  if (snapshot.position_valid) {
    out.set_p_W_B(snapshot.p_W_B_vec() + snapshot.v_W_B_vec() * dt +
                  snapshot.a_W_B_vec() * fading_displacement(dt, tau_a));
    out.set_v_W_B(snapshot.v_W_B_vec() + snapshot.a_W_B_vec() * fading_velocity(dt, tau_a));
  }
  return out;
}

std::optional<CameraPrediction> predict_in_camera(const PoseSnapshot& snapshot, int64_t t_ns,
                                                  double max_horizon_s) {
  if (!snapshot.world_aligned || !snapshot.position_valid || !snapshot.orientation_valid) {
    return std::nullopt;
  }
  const PoseSnapshot at = predict(snapshot, t_ns, max_horizon_s);
  CameraPrediction out;
  const Eigen::Isometry3d T_C_W = at.T_C_W();
  out.T_C_B = T_C_W * at.T_W_B();
  out.v_C_m_s = T_C_W.linear() * at.v_W_B_vec();
  out.w_C_rad_s = out.T_C_B.linear() * at.w_B_vec();
  return out;
}

std::optional<Eigen::Isometry3d> predict_T_C_B(const PoseSnapshot& snapshot, int64_t t_ns,
                                               double max_horizon_s) {
  const std::optional<CameraPrediction> p = predict_in_camera(snapshot, t_ns, max_horizon_s);
  if (!p) return std::nullopt;
  return p->T_C_B;
}

}  // namespace cubexr::tracker

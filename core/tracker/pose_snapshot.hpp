// What the tracker publishes after every IMU batch: the cube's pose in the tracking world W, its
// velocities, how much to trust them, the grip, and the world's placement in the camera frame.
// Trivially copyable (plain arrays, no Eigen members) so it can travel through a SeqlockSlot and
// be read by the OpenXR layer at any rate without locks or allocation.
//
// Flags, as the OpenXR layer maps them (XrSpaceLocationFlags):
//   orientation_valid / _tracked  while the IMU streams. Before the first camera fix (and without
//                                 a camera) the orientation comes from an IMU-only attitude
//                                 filter: gravity is right, the heading is the cube's own at the
//                                 start (TrackerCore::snapshot: W turned so that the first
//                                 attitude has no turn about z; heading_from_camera false).
//   position_valid                from the first camera fix on, until inertial-only has lasted
//                                 the configured limit (2 s) or the fusion's error bound passes
//                                 its limit (FusedPose::position_valid), whichever is first.
//   position_tracked              only with a recent camera pose (state tracking).
//   lost                          every flag false.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <type_traits>

namespace cubexr::tracker {

enum class TrackingState : uint8_t {
  kSearching,     // no camera fix yet, inertial-only for longer than the limit, or the
                  // fusion withdrew position_valid
  kTracking,      // a camera pose within the tracking timeout
  kInertialOnly,  // occluded: the position is dead-reckoned from the IMU
  kLost,          // the device is gone (link lost) or the tracker is stopped
};
const char* to_string(TrackingState state);

struct PoseSnapshot {
  uint64_t sequence = 0;  // 1, 2, 3, ... per publication; 0: nothing published yet
  int64_t t_ns = 0;       // host time the pose is for (the newest IMU sample)
  TrackingState state = TrackingState::kSearching;
  bool orientation_valid = false;
  bool orientation_tracked = false;
  bool position_valid = false;
  bool position_tracked = false;
  // The orientation's heading is W's (from the camera). False: IMU-only, the heading relative
  // to the cube's at the start (or at the attitude filter's restart after an IMU gap).
  bool heading_from_camera = false;
  // T_C_W is known (the world was aligned from gravity while the camera saw the cube at rest).
  bool world_aligned = false;

  // The cube body B in W. Quaternions are stored w, x, y, z (CONVENTIONS.md, on the wire).
  std::array<double, 4> q_W_B{1.0, 0.0, 0.0, 0.0};
  std::array<double, 3> p_W_B{0.0, 0.0, 0.0};
  std::array<double, 3> v_W_B{0.0, 0.0, 0.0};  // m/s, in W
  std::array<double, 3> w_B{0.0, 0.0, 0.0};    // rad/s, in B
  // The accelerations, for the prediction (motion_extrapolation.hpp): they fade with these
  // persistence times; 0 (or zero accelerations) predicts at constant velocity.
  std::array<double, 3> a_W_B{0.0, 0.0, 0.0};    // m/s², in W
  std::array<double, 3> alpha_B{0.0, 0.0, 0.0};  // rad/s², in B
  double acceleration_persistence_s = 0.0;
  double angular_acceleration_persistence_s = 0.0;
  // 1-sigma, largest axis (0 when the source has no covariance: the IMU-only orientation).
  double position_sigma_m = 0.0;
  double orientation_sigma_rad = 0.0;
  // Exposure time of the last camera pose the estimate used; INT64_MIN if none.
  int64_t last_camera_exposure_ns = INT64_MIN;

  // W in the camera frame C (identity until world_aligned): T_C_W maps W points into C. The
  // OpenXR layer places W in its space with T_S_W = T_S_C * T_C_W.
  std::array<double, 4> q_C_W{1.0, 0.0, 0.0, 0.0};
  std::array<double, 3> p_C_W{0.0, 0.0, 0.0};

  // The grip (core/force/grip_force.hpp).
  double squeeze = 0.0;            // 0..1
  double force_above_click = 0.0;  // 0..1, 0 while not clicked
  bool click = false;
  bool force_stale = true;  // some channel silent (or never reported)
  std::array<double, 3> channel_force_n{0.0, 0.0, 0.0};
  double grip_force_n = 0.0;
  int64_t force_time_ns = 0;  // host time the grip values are for

  Eigen::Quaterniond q_W_B_quat() const { return {q_W_B[0], q_W_B[1], q_W_B[2], q_W_B[3]}; }
  Eigen::Vector3d p_W_B_vec() const { return {p_W_B[0], p_W_B[1], p_W_B[2]}; }
  Eigen::Vector3d v_W_B_vec() const { return {v_W_B[0], v_W_B[1], v_W_B[2]}; }
  Eigen::Vector3d w_B_vec() const { return {w_B[0], w_B[1], w_B[2]}; }
  Eigen::Vector3d a_W_B_vec() const { return {a_W_B[0], a_W_B[1], a_W_B[2]}; }
  Eigen::Vector3d alpha_B_vec() const { return {alpha_B[0], alpha_B[1], alpha_B[2]}; }
  Eigen::Isometry3d T_W_B() const;
  Eigen::Isometry3d T_C_W() const;
  void set_q_W_B(const Eigen::Quaterniond& q);
  void set_p_W_B(const Eigen::Vector3d& p);
  void set_v_W_B(const Eigen::Vector3d& v);
  void set_w_B(const Eigen::Vector3d& w);
  void set_a_W_B(const Eigen::Vector3d& a);
  void set_alpha_B(const Eigen::Vector3d& alpha);
  void set_T_C_W(const Eigen::Isometry3d& T_C_W);
};
static_assert(std::is_trivially_copyable_v<PoseSnapshot>);

// The turn about z in q_W_B: the twist of its swing-twist decomposition q = twist * swing (the
// swing about a horizontal axis), which is (w, 0, 0, z) normalised: the heading part of an
// orientation in a z-up world. A half turn about a horizontal axis has no defined twist: the
// identity then. The IMU-only world's heading is fixed with it (TrackerCore::snapshot).
inline Eigen::Quaterniond heading_about_z(const Eigen::Quaterniond& q_W_B) {
  const double norm = std::hypot(q_W_B.w(), q_W_B.z());
  if (norm < 1e-9) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(q_W_B.w() / norm, 0.0, 0.0, q_W_B.z() / norm);
}

// The snapshot extrapolated to t_ns with its velocities and fading accelerations
// (motion_extrapolation.hpp): q(t) = q ⊗ exp(w_B Δt + α_B D(Δt, τ_α)) (the body rate turns B
// about its own axes), p(t) = p + v Δt + a_W D(Δt, τ_a), D the fading displacement; the
// velocities move on by the accelerations' fading integral. With zero persistence times (or
// accelerations) that is constant velocity. t_ns becomes the requested time, flags and sigmas
// are kept. |Δt| is clamped to max_horizon_s: beyond a tenth of a second a hand's motion is
// not predictable, and a stale snapshot must not fly away. The position is left alone while it
// is not valid.
PoseSnapshot predict(const PoseSnapshot& snapshot, int64_t t_ns, double max_horizon_s = 0.1);

// The cube in the camera frame at a frame's exposure time, and how it moves there: the
// detector's tracking prior and the motion its blur model smears the edges with
// (vision::ExposureMotion: R(t) = exp([w_C t]) R_C_B, p(t) = p_C_B + v_C t).
struct CameraPrediction {
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_C_m_s = Eigen::Vector3d::Zero();    // B's origin, in C
  Eigen::Vector3d w_C_rad_s = Eigen::Vector3d::Zero();  // body rate, in C
};

// predict() to t_ns, then T_C_B = T_C_W T_W_B, v_C = R_C_W v_W, w_C = R_C_B w_B. nullopt while
// the world is not aligned or the pose not valid.
std::optional<CameraPrediction> predict_in_camera(const PoseSnapshot& snapshot, int64_t t_ns,
                                                  double max_horizon_s = 0.1);
// Its pose only.
std::optional<Eigen::Isometry3d> predict_T_C_B(const PoseSnapshot& snapshot, int64_t t_ns,
                                               double max_horizon_s = 0.1);

}  // namespace cubexr::tracker

// The inputs and the output of visuo-inertial fusion, on the host clock (CONVENTIONS.md: int64
// nanoseconds of steady_clock; offline files use seconds, converted once at the edge).
//
// Frames: W the tracking world (gravity −z), I the IMU, M the body the camera measures (the cube
// body B on the cube; the optical body on BROAD). T_I_M is fixed: known from the cube model
// (T_B_I⁻¹), or with its translation (the lever arm) estimated online.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

#include "core/protocol/host_clock.hpp"

namespace cubexr::fusion {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

using protocol::kNsPerSecond;
using protocol::ns_to_seconds;
using protocol::seconds_to_ns;

// One IMU sample: the readings at t_ns, in I.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyr_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_m_s2 = Eigen::Vector3d::Zero();  // specific force
  Eigen::Vector3d mag_uT = Eigen::Vector3d::Zero();
  bool has_mag = false;
};

// One camera pose of M in W, true at the exposure time, known to the host from arrival on.
struct CameraPose {
  int64_t t_exposure_ns = 0;
  int64_t t_arrival_ns = 0;
  Eigen::Quaterniond q_W_M = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_W_M = Eigen::Vector3d::Zero();
  // Covariance ordered [rotation (rad, small rotation on the left, in W: q_true = exp(dθ) q_W_M),
  // position (m, in W)], as vision::PoseEstimate's rotated into W. Without it the fusion uses its
  // configured camera noise.
  bool has_covariance = false;
  Matrix6d covariance = Matrix6d::Identity();
};

// The fused pose of M at t_ns.
struct FusedPose {
  int64_t t_ns = 0;
  bool valid = false;  // false until initialised, and after reset
  Eigen::Quaterniond q_W_M = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_W_M = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W_M = Eigen::Vector3d::Zero();      // linear velocity of M's origin, in W
  Eigen::Vector3d w_M_rad_s = Eigen::Vector3d::Zero();  // angular velocity, in M
  // Covariance summary: 1-sigma position (m, largest axis) and orientation (rad, largest axis).
  double position_sigma_m = 0.0;
  double orientation_sigma_rad = 0.0;
  // The position is worth showing: valid, and (ESKF) its sigma within the mode's limit
  // (EskfFusion::Params::position_valid_sigma_m). False through a long outage, while the
  // estimate has faded to "near where the hand was"; the orientation stays usable.
  bool position_valid = false;
  // Host time of the last camera pose the estimate used (its exposure time); INT64_MIN if none.
  int64_t last_camera_exposure_ns = INT64_MIN;
};

// What happened to the inputs (counters only grow; reset() zeroes them).
struct FusionStats {
  uint64_t imu_samples = 0;
  uint64_t imu_rejected = 0;  // NaN/inf, or a timestamp not after the previous sample
  uint64_t camera_poses = 0;  // given to add_camera
  uint64_t camera_applied = 0;
  uint64_t camera_rejected_invalid = 0;  // NaN/inf, non-unit quaternion, bad covariance
  uint64_t camera_rejected_old = 0;      // exposure before the IMU history (or before the state)
  uint64_t camera_rejected_future = 0;   // exposure after the newest IMU sample
  uint64_t camera_rejected_gate = 0;     // failed the Mahalanobis gate
  uint64_t camera_position_resets = 0;   // orientation agreed, position did not: the inertial
                                         // position was re-anchored to the camera (shocks)
  uint64_t reinitialisations = 0;        // restarted from the camera (initialisation included)
  uint64_t knocks = 0;                   // IMU samples taken for knocks (ESKF, eskf_fusion.hpp)
  uint64_t camera_returns = 0;           // re-initialised from consistent gated poses (ESKF)
  uint64_t bound_resets = 0;             // a bias or the velocity ran away and was reset (ESKF)
  uint64_t clock_jumps = 0;              // IMU gaps above the limit: state restarted
};

}  // namespace cubexr::fusion

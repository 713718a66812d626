// The tracking world W from gravity: T_C_W from camera poses of the cube at rest and the
// accelerometer's mean at the same time (CONVENTIONS.md: W is fixed to the camera, gravity −z).
//
// At rest the accelerometer reads the specific force f_I = −R_I_W g_W, i.e. +g along "up". With
// the cube's pose in the camera, up is known in C:
//   up_C = R_C_B R_B_I f_I / |f_I|
// W is then: +z = up_C; +x = the camera's x axis projected onto the horizontal plane (the
// optical axis' projection when the camera looks straight up or down, within 10°, where x is
// nearly vertical); y = z × x; origin at the camera. So T_C_W = [x y z | 0] with the axes
// expressed in C, and a level camera (y down) has W = (x right, y forward, z up).
//
// One frame's up direction is as good as the camera's rotation (~0.7° per frame at 0.5 m) and
// the accelerometer's offset (80 mg ≈ 4.6° uncalibrated, ~0.1° calibrated); averaging several
// frames of one rest takes the camera noise down by √n. A frame whose up differs from the
// running mean by more than max_spread_rad restarts the average (the cube moved, or the camera
// flipped its pose); a specific force whose norm is not within max_gravity_error_m_s2 of g is
// not at rest (or a broken sensor) and is rejected.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace cubexr::fusion {

struct WorldAlignmentParams {
  double gravity_m_s2 = 9.80665;
  // |f| − g allowed: MPU-9250 offsets ±80 mg and ±3 % scale before calibration give up to
  // ~1.1 m/s²; more than that is motion.
  double max_gravity_error_m_s2 = 1.2;
  // Frames averaged before the alignment is ready (a third of a second at 30 Hz).
  int min_frames = 10;
  // Up directions further than this from the running mean restart the average: 3° is ~4 sigma
  // of a single frame's rotation noise, far below any visible motion.
  double max_spread_rad = 0.052;
};

enum class AlignmentUpdate : uint8_t {
  kAccumulated,       // added; not enough frames yet
  kReady,             // added; ready (from this frame on)
  kRejectedGravity,   // |f| too far from g: the frame is ignored
  kRestarted,         // too far from the mean: the average restarts from this frame
  kRejectedInvalid,   // NaN, zero or non-unit input: ignored
};
const char* to_string(AlignmentUpdate update);

// W from an up direction in C (non-zero; normalised here), as above.
Eigen::Isometry3d world_from_up_C(const Eigen::Vector3d& up_C);

// up_C = R_C_B R_B_I f_I, normalised.
Eigen::Vector3d up_in_camera(const Eigen::Quaterniond& q_C_B, const Eigen::Vector3d& acc_I_m_s2,
                             const Eigen::Isometry3d& T_B_I);

class WorldAlignment {
 public:
  using Params = WorldAlignmentParams;

  // Throws std::invalid_argument for min_frames < 1, a non-positive gravity or tolerance.
  explicit WorldAlignment(const Eigen::Isometry3d& T_B_I, const Params& params = Params{});

  // One camera pose of the cube (q_C_B) and the mean specific force in I over the rest around
  // it. Allocates nothing.
  AlignmentUpdate add(const Eigen::Quaterniond& q_C_B, const Eigen::Vector3d& acc_mean_I_m_s2);

  bool ready() const { return frames_ >= params_.min_frames; }
  int frames() const { return frames_; }
  // The mean up direction in C (zero before the first frame).
  Eigen::Vector3d up_C() const;
  // T_C_W from the mean up direction; identity before the first frame.
  Eigen::Isometry3d T_C_W() const;
  // Largest angle of an accumulated frame from the mean at the time it was added.
  double max_deviation_rad() const { return max_deviation_rad_; }
  void reset();

  const Params& params() const { return params_; }

 private:
  Eigen::Isometry3d T_B_I_;
  Params params_;
  Eigen::Vector3d up_sum_ = Eigen::Vector3d::Zero();
  int frames_ = 0;
  double max_deviation_rad_ = 0.0;
};

}  // namespace cubexr::fusion

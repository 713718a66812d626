// A motion through a list of timed poses (keys), e.g. a motion script read from a CSV file
// (`cubexr sim --motion script:FILE.csv`): what lets a test play a PuzzleTime level through or
// show the tracker a chosen sequence of poses.
//
// The keys define a path: the cube stands at each key's pose at its time and moves between
// consecutive keys at constant speed along the straight line (position) and the shortest rotation
// (attitude; keep consecutive keys closer than 180 deg). That path is resampled every
// knot_spacing_s (control points c_j = path(t_first + j dt)) and smoothed by a uniform cumulative
// cubic B-spline, on R^3 for the position and on SO(3) for the attitude (Kim, Kim & Shin 1995;
// derivatives after Sommer et al., CVPR 2020):
//   p(t) = c_{i-1} + sum_k B~_k(u) (c_{i-1+k} - c_{i-2+k}),
//   q(t) = q_{i-1} * prod_k exp(B~_k(u) d_k),  d_k = log(q_{i-2+k}^-1 q_{i-1+k}),  k = 1..3,
// for t in [t_i, t_i + dt), u = (t - t_i) / dt, with the cumulative basis B~_1 = (5 + 3u - 3u² +
// u³)/6, B~_2 = (1 + 3u + 3u² - 2u³)/6, B~_3 = u³/6. It is C^2, and w_B and alpha_B come from the
// recurrences w_k = exp(-B~_k d_k) w_{k-1} + B~_k' d_k, alpha_k = exp(-B~_k d_k) alpha_{k-1} +
// B~_k'' d_k + B~_k' (w_k x d_k), so the state is exactly consistent (motion.hpp).
//
// Holding a pose: the spline at t blends the control points within 2 dt of t, so it equals a pose
// that the path holds over [t_a, t_b] (the key repeated: two rows with the same pose) exactly over
// [t_a + dt, t_b - dt] when the key times lie on the knot grid t_first + k dt, and over a span of
// at least (t_b - t_a) - 4 dt otherwise: a pose held for at least the spline's support (4 knot
// spacings, 0.2 s by default) is passed through exactly. Elsewhere the corners of the path are
// rounded off over +-2 dt. Outside the keys the cube holds still: at the first pose for
// t <= t_first - dt, at the last from the first knot at or after t_last + dt on (<= t_last +
// 2 dt), and right up to the key where that key is held.
//
// The CSV file (read_motion_script): a header line `t_s,x_m,y_m,z_m,qw,qx,qy,qz`, optionally with
// a last column `grip_n` (the total grip force in N, spread evenly over the cube's 3 sensors:
// GripProfile::scripted), then one row per key: time (s, strictly increasing), p_W_B (m) and
// q_W_B (w, x, y, z; normalised on reading; not zero) in W of motion.hpp (camera-fixed, z up; the
// named motions sit at p = (0, 0.5, 0)). Empty lines and lines starting with '#' are skipped; at
// least 2 rows. Errors are std::invalid_argument("<file>:<line>: <column>: expected ..., got ...").
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <istream>
#include <string>
#include <utility>
#include <vector>

#include "core/sim/grip_profile.hpp"
#include "core/sim/motion.hpp"

namespace cubexr::sim {

struct TimedPose {
  double t_s = 0.0;
  Eigen::Vector3d p_W_B = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W_B = Eigen::Quaterniond::Identity();
};

class ScriptedMotion final : public Motion {
 public:
  struct Params {
    // The spline's knot spacing: corners of the key path are rounded off over +-2 of these, and a
    // pose is passed through exactly when it is held for 4 of them. A turn that starts or stops at
    // a rate w reaches an angular acceleration of w / knot_spacing_s: 50 ms makes a 90 deg turn in
    // 1 s from rest peak at 31 rad/s², what a hand does when it starts a quick turn.
    double knot_spacing_s = 0.05;
  };

  // At least one pose, strictly increasing finite times, finite positions, non-zero quaternions
  // (normalised here); knot_spacing_s > 0 and at most 2e7 knots. Throws std::invalid_argument.
  explicit ScriptedMotion(std::vector<TimedPose> poses) : ScriptedMotion(std::move(poses), {}) {}
  ScriptedMotion(std::vector<TimedPose> poses, const Params& params);

  MotionState at(double t_s) const override;
  const std::vector<TimedPose>& poses() const { return poses_; }
  const Params& params() const { return params_; }

 private:
  // Control point index j clamped to 0..last (the path holds its end poses).
  size_t clamp_index(long long j) const;

  std::vector<TimedPose> poses_;
  Params params_;
  double t0_s_ = 0.0;
  std::vector<Eigen::Vector3d> ctrl_p_;
  std::vector<Eigen::Quaterniond> ctrl_q_;
  std::vector<Eigen::Vector3d> ctrl_d_;  // ctrl_d_[j] = log(ctrl_q_[j-1]^-1 ctrl_q_[j]), [0] = 0
};

// A motion script as read from its CSV file.
struct MotionScript {
  std::vector<TimedPose> poses;
  std::vector<GripKey> grip;  // empty when the file has no grip_n column
  bool has_grip() const { return !grip.empty(); }
};

// Reads the CSV described above; `name` is the file name in the error messages.
MotionScript parse_motion_script(std::istream& in, const std::string& name);
// Opens and reads `path` (std::invalid_argument "<path>: cannot open" when it cannot).
MotionScript read_motion_script(const std::string& path);

}  // namespace cubexr::sim

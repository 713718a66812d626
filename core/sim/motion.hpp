// Ground-truth trajectories of the cube body B in the tracking world W: the Motion interface and
// the factory of the named motions (named_motions.hpp) that the simulator, the tools and the tests
// use.
//
// W is the tracking world of CONVENTIONS.md: fixed to the camera, gravity along -z. The simulator
// takes the W that the start-up alignment produces for a level camera: origin at the camera's
// optical centre, +x = camera right, +y = the optical axis (forward), +z = up. The named motions
// are centred 0.5 m in front of the camera, p_W_B = (0, 0.5, 0), with the cube upright (q_W_B =
// identity: its -y face looks at the camera). Every motion is C^2 and its state is exactly
// consistent: v_W and a_W are the derivatives of p_W_B, and q_dot = 1/2 q (x) (0, w_B), alpha_B =
// d/dt w_B (analytic).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/sim/units.hpp"

namespace cubexr::sim {

// Ground truth of the cube body B in the world W at one instant (SI units).
struct MotionState {
  double t_s = 0.0;
  Eigen::Vector3d p_W_B = Eigen::Vector3d::Zero();  // position of B's origin in W
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();    // d/dt p_W_B
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();    // d/dt v_W (kinematic, gravity not included)
  Eigen::Quaterniond q_W_B = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();      // body rate: q_dot = 1/2 q (x) (0, w_B)
  Eigen::Vector3d alpha_B = Eigen::Vector3d::Zero();  // d/dt w_B
};

class Motion {
 public:
  virtual ~Motion() = default;
  // The state at t_s (any real time; pure function of t_s, safe to call from several threads).
  virtual MotionState at(double t_s) const = 0;
};

// `inner` on a warped time s(t) (EasedStartMotion, PausingMotion): its state at s, with the
// derivatives taken through the chain rule, s' = s_dot, s'' = s_ddot:
//   v = v(s) s',  a = a(s) s'² + v(s) s'',  w = w(s) s',  alpha = alpha(s) s'² + w(s) s'';
// stamped t_s.
MotionState warped(const Motion& inner, double s, double s_dot, double s_ddot, double t_s);

// The named motions ("rest", "slow", "fast", "figure8", see named_motions.hpp) with their default
// Params; the seed draws the random parts (rest has none). "script:PATH" is the motion script in
// the CSV file PATH (ScriptedMotion, scripted_motion.hpp; the seed is unused). Throws
// std::invalid_argument naming the bad name and the valid ones, or the script's error.
std::unique_ptr<Motion> make_motion(std::string_view name, uint64_t seed);
const std::vector<std::string_view>& motion_names();

// The prefix of a motion script's name: "script:" followed by the CSV file's path.
inline constexpr std::string_view kScriptMotionPrefix = "script:";
// True for "script:..." (whatever follows).
bool is_script_motion(std::string_view name);
// For command lines: empty when make_motion(name) would accept `name` (a motion script is read to
// check it), else a message naming the valid names and the script:FILE.csv form, or the script's
// first error.
std::string motion_name_error(std::string_view name);

}  // namespace cubexr::sim

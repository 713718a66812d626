// A motion script that plays a level through: the poses and grips a perfect player would make,
// for the simulated cube (`cubexr sim --motion script:FILE.csv`, core/sim/scripted_motion.hpp)
// and for tests that feed the game those poses.
//
// The script follows the game's own timing (game.hpp) from the neutral grip on: the cube lies still
// at the neutral pose for lead_in_s (the tracker aligns its world with gravity on a rest), is
// gripped once (the neutral pose), and then for each bridge in turn waits until the bridge is due
// to become current (the character's run to its edge, at the level's speed, plus the previous
// tile's placing_s), reacts, turns to the target (q_W = q_neutral_W * q_target, at turn_rate_deg_s,
// split into steps below 180 deg so the shortest rotation is the intended one), holds it, grips,
// and releases. Every pose is held from its arrival to the end of its grip (settle_s + the grip),
// at least the script spline's support, so the simulated cube passes through it exactly. Nothing
// depends on when the game sees the first grip: every later time is relative to it, and the turn
// to a target begins react_s after the bridge is due, so a front end that sees the grips a little
// late (tracker latency) still finds each grip after its bridge became current.
//
// The rows' CSV (write_script_csv) is the motion script format with the grip column:
// t_s,x_m,y_m,z_m,qw,qx,qy,qz,grip_n.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ostream>
#include <string>
#include <vector>

#include "tools/puzzletime/logic/game.hpp"
#include "tools/puzzletime/logic/grip_click.hpp"
#include "tools/puzzletime/logic/level.hpp"

namespace cubexr::puzzletime {

struct ScriptRow {
  double t_s = 0.0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W = Eigen::Quaterniond::Identity();
  double grip_n = 0.0;  // total over the sensors
};

struct ScriptTiming {
  double lead_in_s = 3.0;  // still at the neutral pose before the first grip
  double react_s = 0.4;    // from a bridge becoming current to the start of the turn
  double turn_rate_deg_s = 120.0;
  double min_turn_s = 0.5;  // even a small correction takes this long
  double settle_s = 0.6;    // held on target before the grip
  double rest_n = 3.0;      // a light hold between grips (below GripClickDetector's release_n)
  double press_n = 30.0;    // a deliberate squeeze (above its press_n)
  double press_rise_s = 0.12;
  double press_hold_s = 0.3;
  double press_release_s = 0.12;
  double tail_s = 3.0;          // still after the level is due to be complete
  double max_step_deg = 120.0;  // longer turns are split into equal steps
  Game::Params game;            // the timing of the game being played (placing_s)
};

// The rows, from t = 0 (the first) to the end of the tail, strictly increasing in time.
// p_W: where the cube is held (constant). Throws std::invalid_argument for inconsistent timing
// (negative durations, rest_n >= press_n).
std::vector<ScriptRow> script_for_level(const Level& level, const Eigen::Quaterniond& q_neutral_W,
                                        const Eigen::Vector3d& p_W, const ScriptTiming& timing);

// The motion script CSV of `rows` (with the grip_n column).
void write_script_csv(std::ostream& out, const std::vector<ScriptRow>& rows);
// write_script_csv to `path`; std::runtime_error when it cannot be written.
void save_script_csv(const std::string& path, const std::vector<ScriptRow>& rows);

}  // namespace cubexr::puzzletime

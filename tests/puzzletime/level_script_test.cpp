#include "tools/puzzletime/logic/level_script.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "core/sim/grip_profile.hpp"
#include "core/sim/motion.hpp"
#include "core/sim/scripted_motion.hpp"
#include "core/sim/simulated_cube.hpp"
#include "tests/support/temp_dir.hpp"
#include "tools/puzzletime/logic/game.hpp"
#include "tools/puzzletime/logic/grip_click.hpp"
#include "tools/puzzletime/logic/pose_match.hpp"

namespace cubexr::puzzletime {
namespace {

// Where and how the simulated player holds the cube: the named motions' spot, turned a little.
const Eigen::Vector3d kP_W(0.0, 0.5, 0.0);
const Eigen::Quaterniond kQNeutral_W =
    Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())) *
    Eigen::Quaterniond(Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()));

struct PlayResult {
  Phase phase = Phase::kCalibrating;
  std::vector<Attempt> attempts;
  int wrong_grips = 0;
  int bridges_placed = 0;
};

// The game fed at `rate_hz` with the motion script's poses and its grip through the click
// detector, as a front end reading the simulated cube's ground truth would.
PlayResult play(const Level& level, const sim::MotionScript& script, double rate_hz) {
  const sim::ScriptedMotion motion(script.poses);
  sim::GripProfile::Params gp;
  gp.channels = sim::SimulatedCube::kForceChannels;
  const sim::GripProfile grip = sim::GripProfile::scripted(script.grip, gp);
  Game game(level, 0);
  GripClickDetector clicks;
  PlayResult r;
  const double end_s = script.poses.back().t_s + 1.0;
  for (int i = 0; i * (1.0 / rate_hz) <= end_s; ++i) {
    const double t = i / rate_hz;
    CubeInput in;
    in.t_s = t;
    in.q_ref_B = motion.at(t).q_W_B;
    in.orientation_valid = true;
    for (int c = 0; c < gp.channels; ++c) in.grip_force_n += grip.force_n(c, t);
    in.grip_click = clicks.update(in.grip_force_n);
    for (const GameEvent& e : game.update(in)) r.wrong_grips += e.kind == EventKind::kWrongGrip;
  }
  r.phase = game.phase();
  r.attempts = game.attempts();
  r.bridges_placed = game.bridges_placed();
  return r;
}

sim::MotionScript through_csv(const std::vector<ScriptRow>& rows) {
  std::ostringstream out;
  write_script_csv(out, rows);
  std::istringstream in(out.str());
  return sim::parse_motion_script(in, "level.csv");
}

TEST(LevelScript, RowsIncreaseInTimeAndTurnLessThanHalfARevolutionAtATime) {
  for (const Level& level : load_levels(CUBEXR_LEVELS_FILE)) {
    const ScriptTiming timing;
    const std::vector<ScriptRow> rows = script_for_level(level, kQNeutral_W, kP_W, timing);
    ASSERT_GE(rows.size(), 2u);
    EXPECT_EQ(rows.front().t_s, 0.0);
    for (size_t i = 1; i < rows.size(); ++i) {
      EXPECT_GT(rows[i].t_s, rows[i - 1].t_s) << level.name << " row " << i;
      EXPECT_LE(angle_between_deg(rows[i - 1].q_W, rows[i].q_W), timing.max_step_deg + 1e-6)
          << level.name << " row " << i;
      EXPECT_EQ(rows[i].p_W, kP_W);
    }
    // Still at the neutral pose for the lead-in, not gripped.
    EXPECT_LT(angle_between_deg(rows[1].q_W, kQNeutral_W), 1e-9);
    EXPECT_EQ(rows[1].t_s, timing.lead_in_s);
    EXPECT_LT(rows[1].grip_n, GripClickDetector::Params{}.release_n);
  }
}

TEST(LevelScript, EveryShippedLevelIsPlayedThroughByItsScript) {
  const std::vector<Level> levels = load_levels(CUBEXR_LEVELS_FILE);
  for (size_t l = 0; l < levels.size(); ++l) {
    const Level& level = levels[l];
    const sim::MotionScript script = through_csv(script_for_level(level, kQNeutral_W, kP_W, {}));
    for (double rate_hz : {30.0, 90.0}) {
      const PlayResult r = play(level, script, rate_hz);
      EXPECT_EQ(r.phase, Phase::kLevelComplete) << level.name << " at " << rate_hz << " Hz";
      EXPECT_EQ(r.bridges_placed, static_cast<int>(level.bridges.size())) << level.name;
      EXPECT_EQ(r.wrong_grips, 0) << level.name;
      ASSERT_EQ(r.attempts.size(), level.bridges.size()) << level.name;  // no timeouts
      for (const Attempt& a : r.attempts) {
        EXPECT_EQ(a.outcome, Outcome::kPlaced) << level.name << " bridge " << a.bridge;
        // The script holds each target exactly (the spline passes through held poses).
        EXPECT_LT(a.pose_error_deg, 1e-3) << level.name << " bridge " << a.bridge;
        EXPECT_LT(a.time_to_place_s, a.time_limit_s) << level.name << " bridge " << a.bridge;
        EXPECT_LE(a.time_to_pose_s, a.time_to_place_s) << level.name << " bridge " << a.bridge;
        EXPECT_GE(a.grip_force_n, GripClickDetector::Params{}.press_n) << level.name;
      }
    }
  }
}

TEST(LevelScript, TheSimulatedCubePlaysTheScriptFile) {
  const cubexr::testing::TempDir dir("cubexr_level_script");
  const Level level = load_levels(CUBEXR_LEVELS_FILE).front();
  const std::vector<ScriptRow> rows = script_for_level(level, kQNeutral_W, kP_W, {});
  const std::string path = dir.file("level1.csv");
  save_script_csv(path, rows);
  EXPECT_EQ(sim::motion_name_error("script:" + path), "");
  sim::SimulatedCube::Params p;
  p.motion = "script:" + path;
  const sim::SimulatedCube cube(p);
  EXPECT_EQ(cube.grip().kind(), sim::GripProfile::Kind::kScripted);
  // At the end of the script the cube holds the last target, as written.
  const Eigen::Quaterniond last_W = kQNeutral_W * level.bridges.back().q_target;
  EXPECT_LT(angle_between_deg(cube.truth(rows.back().t_s + 1.0).q_W_B, last_W), 1e-6);
  EXPECT_EQ(cube.truth(rows.back().t_s + 1.0).p_W_B, kP_W);
}

TEST(LevelScript, RejectsInconsistentTiming) {
  const Level level = load_levels(CUBEXR_LEVELS_FILE).front();
  ScriptTiming t;
  t.press_n = 2.0;  // below the light hold
  EXPECT_THROW(script_for_level(level, kQNeutral_W, kP_W, t), std::invalid_argument);
  t = {};
  t.max_step_deg = 180.0;
  EXPECT_THROW(script_for_level(level, kQNeutral_W, kP_W, t), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::puzzletime

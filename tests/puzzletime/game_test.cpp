#include "tools/puzzletime/logic/game.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "tools/puzzletime/logic/pose_match.hpp"
#include "tools/puzzletime/logic/rotation_axes.hpp"

namespace cubexr::puzzletime {
namespace {

// ground ground HOLE ground LAVA HOLE ground: three bridges, two of them side by side.
Level test_level() {
  Level l;
  l.name = "test";
  l.speed_tiles_s = 2.0;
  l.lives = 2;
  l.axes = {Axis::kYaw, Axis::kPitch};
  l.tiles = {TileKind::kGround, TileKind::kGround, TileKind::kHole,  TileKind::kGround,
             TileKind::kLava,   TileKind::kHole,   TileKind::kGround};
  l.bridges = {{2, rotation_from_angles(90, 0, 0), "yaw +90", 20.0, 5.0},
               {4, rotation_from_angles(0, 90, 0), "pitch +90", 20.0, 5.0},
               {5, rotation_from_angles(-90, 0, 0), "yaw -90", 20.0, 5.0}};
  return l;
}

// Feeds a game at a fixed frame rate with the cube at q_neutral_W * q_rel.
class Player {
 public:
  explicit Player(Game& game, double rate_hz = 100.0) : game_(game), dt_(1.0 / rate_hz) {}

  // Frames for `seconds` holding q_rel; collects the events.
  void hold(double seconds, const Eigen::Quaterniond& q_rel, bool valid = true) {
    const int n = static_cast<int>(std::lround(seconds / dt_));
    for (int i = 0; i < n; ++i) frame(q_rel, valid, false);
  }
  // One frame gripped (rising edge), then one released.
  void click(const Eigen::Quaterniond& q_rel, bool valid = true, double force_n = 25.0) {
    if (first_) frame(q_rel, valid, false);  // the game acts on presses it sees begin
    frame(q_rel, valid, true, force_n);
    frame(q_rel, valid, false);
  }
  void frame(const Eigen::Quaterniond& q_rel, bool valid, bool grip, double force_n = 3.0) {
    first_ = false;
    t_ += dt_;
    CubeInput in;
    in.t_s = t_;
    in.q_ref_B = q_neutral_W_ * q_rel;
    in.orientation_valid = valid;
    in.grip_force_n = force_n;
    in.grip_click = grip;
    for (const GameEvent& e : game_.update(in)) events_.push_back(e);
  }
  std::vector<GameEvent> take_events() { return std::exchange(events_, {}); }
  const std::vector<GameEvent>& events() const { return events_; }
  double t() const { return t_; }
  // A tilted, turned neutral: the game must only use the cube relative to it.
  const Eigen::Quaterniond q_neutral_W_ =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 1.0, -0.4).normalized()));

 private:
  Game& game_;
  double dt_;
  double t_ = 10.0;
  bool first_ = true;
  std::vector<GameEvent> events_;
};

const Eigen::Quaterniond kId = Eigen::Quaterniond::Identity();

Eigen::Quaterniond off_by(const Eigen::Quaterniond& target, double deg) {
  return target * Eigen::Quaterniond(Eigen::AngleAxisd(deg * std::numbers::pi / 180.0,
                                                       Eigen::Vector3d(1, 1, 0).normalized()));
}

int count(const std::vector<GameEvent>& events, EventKind kind) {
  int n = 0;
  for (const GameEvent& e : events) n += e.kind == kind ? 1 : 0;
  return n;
}

const GameEvent* find(const std::vector<GameEvent>& events, EventKind kind) {
  for (const GameEvent& e : events) {
    if (e.kind == kind) return &e;
  }
  return nullptr;
}

TEST(Game, WaitsForTheNeutralGripWithAValidOrientation) {
  Game game(test_level(), 0);
  Player p(game);
  p.hold(2.0, kId);
  EXPECT_EQ(game.phase(), Phase::kCalibrating);
  EXPECT_EQ(game.character_x_tiles(), 0.5);
  p.click(kId, /*valid=*/false);
  EXPECT_EQ(game.phase(), Phase::kCalibrating);
  EXPECT_FALSE(game.neutral_captured());
  p.click(kId);
  EXPECT_EQ(game.phase(), Phase::kRunning);
  ASSERT_TRUE(game.neutral_captured());
  EXPECT_NEAR(angle_between_deg(game.q_neutral(), p.q_neutral_W_), 0.0, 1e-9);
  EXPECT_EQ(count(p.events(), EventKind::kNeutralCaptured), 1);
  // The pose is now relative to the neutral: holding the neutral is 90 deg from "yaw +90".
  p.hold(0.1, kId);
  EXPECT_NEAR(game.error_deg(), 90.0, 1e-6);
  EXPECT_NEAR(angle_between_deg(game.q_rel(), kId), 0.0, 1e-9);
}

TEST(Game, APressAlreadyHeldAtTheStartIsNotAClick) {
  Game game(test_level(), 0);
  Player p(game);
  p.frame(kId, true, true);
  p.frame(kId, true, true);
  EXPECT_EQ(game.phase(), Phase::kCalibrating);
  p.frame(kId, true, false);
  p.click(kId);
  EXPECT_EQ(game.phase(), Phase::kRunning);
}

TEST(Game, RunsToTheObstacleEdgeAndWaitsThereWithTheBridgeCurrent) {
  Game game(test_level(), 0);
  Player p(game, 90.0);
  p.hold(0.5, kId);
  p.click(kId);
  const double t_start = find(p.events(), EventKind::kNeutralCaptured)->t_s;
  p.take_events();
  EXPECT_EQ(game.current_bridge(), -1);
  EXPECT_TRUE(std::isnan(game.time_left_s()));
  p.hold(1.0, kId);
  // From x = 0.5 to the edge of tile 2 (x = 1.5) at 2 tiles/s: 0.5 s, dated exactly.
  const GameEvent* current = find(p.events(), EventKind::kBridgeCurrent);
  ASSERT_NE(current, nullptr);
  EXPECT_NEAR(current->t_s, t_start + 0.5, 1e-9);
  EXPECT_EQ(current->bridge, 0);
  EXPECT_EQ(game.phase(), Phase::kAtObstacle);
  EXPECT_EQ(game.current_bridge(), 0);
  EXPECT_EQ(game.character_x_tiles(), 1.5);
  EXPECT_NEAR(game.time_left_s(), 5.0 - (p.t() - current->t_s), 1e-9);
  p.hold(3.0, kId);
  EXPECT_EQ(game.character_x_tiles(), 1.5);  // still waiting
}

TEST(Game, AGripInsideTheTolerancePlacesTheTileOutsideItIsAWrongGrip) {
  Game game(test_level(), 3);
  Player p(game);
  p.click(kId);
  p.hold(1.0, kId);
  const double t_current = find(p.events(), EventKind::kBridgeCurrent)->t_s;
  const Eigen::Quaterniond target = game.level().bridges[0].q_target;
  p.take_events();
  p.hold(0.2, off_by(target, 25.0));
  EXPECT_FALSE(game.inside());
  p.click(off_by(target, 25.0));
  EXPECT_EQ(count(p.events(), EventKind::kWrongGrip), 1);
  EXPECT_EQ(game.phase(), Phase::kAtObstacle);
  EXPECT_FALSE(game.bridge_placed(0));
  const double t_pose = p.t() + 0.01;
  p.hold(0.5, off_by(target, 5.0));
  EXPECT_TRUE(game.inside());
  const GameEvent* reached = find(p.events(), EventKind::kPoseReached);
  ASSERT_NE(reached, nullptr);
  EXPECT_NEAR(reached->t_s, t_pose, 1e-9);
  p.click(off_by(target, 5.0), true, 27.5);
  const GameEvent* placed = find(p.events(), EventKind::kTilePlaced);
  ASSERT_NE(placed, nullptr);
  EXPECT_EQ(game.phase(), Phase::kPlacing);
  EXPECT_TRUE(game.bridge_placed(0));
  ASSERT_EQ(game.attempts().size(), 1u);
  const Attempt& a = game.attempts()[static_cast<size_t>(placed->attempt)];
  EXPECT_EQ(a.level, 3);
  EXPECT_EQ(a.bridge, 0);
  EXPECT_EQ(a.attempt, 0);
  EXPECT_EQ(a.outcome, Outcome::kPlaced);
  EXPECT_EQ(a.wrong_grips, 1);
  EXPECT_NEAR(a.time_to_pose_s, t_pose - t_current, 1e-9);
  EXPECT_NEAR(a.time_to_place_s, placed->t_s - t_current, 1e-9);
  EXPECT_NEAR(a.pose_error_deg, 5.0, 1e-6);
  EXPECT_NEAR(a.min_error_deg, 5.0, 1e-6);
  EXPECT_EQ(a.grip_force_n, 27.5);
  EXPECT_EQ(a.target_text, "yaw +90");
  EXPECT_GT(game.score(), 100);
  // The tile settles (placing_s), then the character runs on to the next edge (x = 3.5).
  p.hold(game.params().placing_s - 0.05, off_by(target, 5.0));
  EXPECT_EQ(game.phase(), Phase::kPlacing);
  p.hold(0.1, kId);
  EXPECT_EQ(game.phase(), Phase::kRunning);
  p.hold(1.0, kId);
  EXPECT_EQ(game.current_bridge(), 1);
  EXPECT_EQ(game.character_x_tiles(), 3.5);
}

TEST(Game, OnlyTheCurrentBridgeReacts) {
  Game game(test_level(), 0);
  Player p(game);
  p.click(kId);
  const Eigen::Quaterniond first = game.level().bridges[0].q_target;
  const Eigen::Quaterniond second = game.level().bridges[1].q_target;
  // Gripping while running, even at the right pose, does nothing.
  p.hold(0.1, first);
  p.take_events();
  p.click(first);
  EXPECT_TRUE(p.events().empty());
  EXPECT_FALSE(game.bridge_placed(0));
  p.hold(1.0, kId);
  // At the first obstacle the second bridge's pose is a wrong grip.
  p.hold(0.2, second);
  p.click(second);
  EXPECT_EQ(count(p.events(), EventKind::kWrongGrip), 1);
  EXPECT_FALSE(game.bridge_placed(1));
  p.hold(0.2, first);
  p.click(first);
  EXPECT_TRUE(game.bridge_placed(0));
  EXPECT_FALSE(game.bridge_placed(1));
  EXPECT_EQ(game.bridges_placed(), 1);
}

TEST(Game, ATimeoutCostsALifeAndTheSameBridgeComesAgain) {
  Game game(test_level(), 0);
  Player p(game);
  p.click(kId);
  p.hold(1.0, kId);
  const double t_current = find(p.events(), EventKind::kBridgeCurrent)->t_s;
  p.take_events();
  p.hold(5.5, kId);  // the limit is 5 s
  const GameEvent* timeout = find(p.events(), EventKind::kTimeout);
  ASSERT_NE(timeout, nullptr);
  EXPECT_NEAR(timeout->t_s, t_current + 5.0, 1e-9);
  EXPECT_EQ(game.lives(), 1);
  EXPECT_EQ(game.phase(), Phase::kHurt);
  EXPECT_GT(game.phase_progress(), 0.0);
  ASSERT_EQ(game.attempts().size(), 1u);
  EXPECT_EQ(game.attempts()[0].outcome, Outcome::kTimeout);
  EXPECT_TRUE(std::isnan(game.attempts()[0].time_to_pose_s));
  EXPECT_TRUE(std::isnan(game.attempts()[0].grip_force_n));
  EXPECT_NEAR(game.attempts()[0].min_error_deg, 90.0, 1e-6);
  p.hold(game.params().hurt_s, kId);
  const GameEvent* again = find(p.events(), EventKind::kBridgeCurrent);
  ASSERT_NE(again, nullptr);
  EXPECT_EQ(again->bridge, 0);
  EXPECT_NEAR(again->t_s, t_current + 5.0 + game.params().hurt_s, 1e-9);
  EXPECT_EQ(game.phase(), Phase::kAtObstacle);
  EXPECT_EQ(game.character_x_tiles(), 1.5);
  p.hold(0.2, game.level().bridges[0].q_target);
  p.click(game.level().bridges[0].q_target);
  ASSERT_EQ(game.attempts().size(), 2u);
  EXPECT_EQ(game.attempts()[1].attempt, 1);
  EXPECT_EQ(game.attempts()[1].outcome, Outcome::kPlaced);
}

TEST(Game, NoLivesLeftIsGameOver) {
  Game game(test_level(), 0);
  Player p(game);
  p.click(kId);
  p.hold(20.0, kId);
  EXPECT_EQ(count(p.events(), EventKind::kTimeout), 2);
  EXPECT_EQ(count(p.events(), EventKind::kGameOver), 1);
  EXPECT_EQ(game.phase(), Phase::kGameOver);
  EXPECT_EQ(game.lives(), 0);
  EXPECT_EQ(game.current_bridge(), -1);
  p.take_events();
  p.hold(0.2, game.level().bridges[0].q_target);
  p.click(game.level().bridges[0].q_target);
  EXPECT_TRUE(p.events().empty());
  EXPECT_EQ(game.attempts().size(), 2u);
}

TEST(Game, AllBridgesPlacedCompletesTheLevel) {
  Game game(test_level(), 0);
  Player p(game, 60.0);
  p.click(kId);
  for (int k = 0; k < 3; ++k) {
    p.hold(k == 0 ? 1.5 : 2.0, kId);  // after the first: the tile settles (0.6 s), then a run
    ASSERT_EQ(game.current_bridge(), k);
    const Eigen::Quaterniond target = game.level().bridges[static_cast<size_t>(k)].q_target;
    p.hold(0.5, target);
    p.click(target);
    ASSERT_TRUE(game.bridge_placed(k));
  }
  p.hold(3.0, kId);
  EXPECT_EQ(game.phase(), Phase::kLevelComplete);
  EXPECT_EQ(game.character_x_tiles(), 6.5);
  EXPECT_EQ(count(p.events(), EventKind::kLevelComplete), 1);
  EXPECT_EQ(count(p.events(), EventKind::kTilePlaced), 3);
  EXPECT_EQ(game.attempts().size(), 3u);
  EXPECT_EQ(game.lives(), 2);
  // Exact poses, placed early: nearly the whole bonus each time.
  EXPECT_GE(game.score(), 3 * 180);
}

TEST(Game, AGripWithoutAValidOrientationIsIgnored) {
  Game game(test_level(), 0);
  Player p(game);
  p.click(kId);
  p.hold(1.0, kId);
  p.take_events();
  p.hold(0.2, kId, false);
  EXPECT_TRUE(std::isnan(game.error_deg()));
  EXPECT_FALSE(game.inside());
  p.click(kId, false);
  EXPECT_TRUE(p.events().empty());
  EXPECT_EQ(game.phase(), Phase::kAtObstacle);
}

TEST(Game, EventTimesDoNotDependOnTheFrameRate) {
  std::vector<double> times[2];
  const double rates[2] = {24.0, 250.0};
  for (int r = 0; r < 2; ++r) {
    Game game(test_level(), 0);
    Player p(game, rates[r]);
    p.click(kId);
    const double t0 = p.events().front().t_s;
    p.hold(12.0, kId);  // arrive, time out, hurt, try again, time out: game over
    for (const GameEvent& e : p.events()) times[r].push_back(e.t_s - t0);
  }
  ASSERT_EQ(times[0].size(), times[1].size());
  for (size_t i = 0; i < times[0].size(); ++i) EXPECT_NEAR(times[0][i], times[1][i], 1e-9) << i;
}

TEST(Game, RejectsLevelsItCannotPlay) {
  Level l = test_level();
  l.bridges.clear();
  EXPECT_THROW(Game(l, 0), std::invalid_argument);
  l = test_level();
  std::swap(l.bridges[0], l.bridges[1]);
  EXPECT_THROW(Game(l, 0), std::invalid_argument);
  Game::Params p;
  p.hurt_s = -1.0;
  EXPECT_THROW(Game(test_level(), 0, p), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::puzzletime

// The PuzzleTime screen (tools/puzzletime/app/level_view): the frame follows the game's phase,
// the target picture follows the next bridge's target, the gauge turns green inside the
// tolerance, and the same game state always draws the same frame.
#include "tools/puzzletime/app/level_view.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/vision/cube_model.hpp"
#include "tools/puzzletime/logic/game.hpp"
#include "tools/puzzletime/logic/level.hpp"

namespace cubexr::puzzletime {
namespace {

const Eigen::Quaterniond kIdentity = Eigen::Quaterniond::Identity();

CubeInput input(double t, const Eigen::Quaterniond& q, bool grip) {
  CubeInput in;
  in.t_s = t;
  in.q_ref_B = q;
  in.orientation_valid = true;
  in.grip_force_n = grip ? 30.0 : 2.0;
  in.grip_click = grip;
  return in;
}

Level first_level() {
  return load_levels(CUBEXR_LEVELS_FILE).front();
}

// Pixels that differ by more than a few levels.
double changed_fraction(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff, grey;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  return static_cast<double>(cv::countNonZero(grey > 8)) / static_cast<double>(grey.total());
}

double fraction_of(const cv::Mat& bgr, const cv::Scalar& c, int tol) {
  cv::Mat mask;
  cv::inRange(bgr, c - cv::Scalar::all(tol), c + cv::Scalar::all(tol), mask);
  return static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(mask.total());
}

struct Fixture {
  LevelView view{vision::CubeModel::default_model()};
  ViewInfo info;
  cv::Mat draw(const Game& g) {
    cv::Mat out;
    view.render(g, info, out);
    return out.clone();
  }
};

// The game at the first bridge (kAtObstacle), the cube at the neutral pose.
void to_first_bridge(Game& g) {
  g.update(input(0.0, kIdentity, false));
  g.update(input(0.1, kIdentity, true));  // the neutral pose: running
  g.update(input(0.2, kIdentity, false));
  g.update(input(4.0, kIdentity, false));  // well past the run to the first gap
  ASSERT_EQ(g.phase(), Phase::kAtObstacle);
}

TEST(LevelView, DrawsAFullFrameWithTheLevelsColours) {
  Fixture f;
  Game g(first_level(), 0);
  const cv::Mat frame = f.draw(g);
  EXPECT_EQ(frame.cols, 1280);
  EXPECT_EQ(frame.rows, 720);
  EXPECT_EQ(frame.type(), CV_8UC3);
  EXPECT_GT(fraction_of(frame, kSkyBgr, 4), 0.15);
  EXPECT_GT(fraction_of(frame, kGrassBgr, 4), 0.005);
  EXPECT_GT(fraction_of(frame, kHoleBgr, 4), 0.01);   // two holes
  EXPECT_GT(fraction_of(frame, kLavaBgr, 4), 0.003);  // one lava pool
  cv::Scalar mean, stddev;
  cv::meanStdDev(frame(f.view.target_rect()), mean, stddev);
  EXPECT_GT(stddev[0], 20.0) << "the start pose's cube is drawn";
}

TEST(LevelView, TheSameGameStateDrawsTheSameFrame) {
  Fixture a, b;
  Game g(first_level(), 0);
  to_first_bridge(g);
  const cv::Mat fa = a.draw(g);
  const cv::Mat fb = b.draw(g);
  EXPECT_EQ(changed_fraction(fa, fb), 0.0);
  EXPECT_EQ(changed_fraction(fa, a.draw(g)), 0.0);  // cached pictures change nothing
}

TEST(LevelView, TheFrameFollowsThePhase) {
  Fixture f;
  Game g(first_level(), 0);
  g.update(input(0.0, kIdentity, false));
  const cv::Mat calibrating = f.draw(g);
  g.update(input(0.1, kIdentity, true));
  g.update(input(0.5, kIdentity, false));
  ASSERT_EQ(g.phase(), Phase::kRunning);
  const cv::Mat running = f.draw(g);
  g.update(input(4.0, kIdentity, false));
  ASSERT_EQ(g.phase(), Phase::kAtObstacle);
  const cv::Mat at_obstacle = f.draw(g);
  const Eigen::Quaterniond target = g.level().bridges[0].q_target;
  g.update(input(4.5, target, false));
  g.update(input(4.6, target, true));
  ASSERT_EQ(g.phase(), Phase::kPlacing);
  const cv::Mat placing = f.draw(g);
  EXPECT_GT(changed_fraction(calibrating, running), 0.002);
  EXPECT_GT(changed_fraction(running, at_obstacle), 0.002);
  EXPECT_GT(changed_fraction(at_obstacle, placing), 0.002);
  // The track itself changes: the character moved, the tile is falling into place.
  const cv::Rect track = f.view.track_rect();
  EXPECT_GT(changed_fraction(running(track), at_obstacle(track)), 0.001);
  EXPECT_GT(changed_fraction(at_obstacle(track), placing(track)), 0.001);
}

TEST(LevelView, TheTargetPictureFollowsTheNextBridge) {
  Fixture f;
  Game g(first_level(), 0);
  to_first_bridge(g);
  const cv::Rect target = f.view.target_rect();
  const cv::Mat first = f.draw(g)(target).clone();
  // Place bridge 1 (yaw +90): the picture becomes bridge 2's target (yaw -90).
  const Eigen::Quaterniond q1 = g.level().bridges[0].q_target;
  g.update(input(4.5, q1, false));
  g.update(input(4.6, q1, true));
  g.update(input(5.5, q1, false));
  ASSERT_EQ(g.next_bridge(), 1);
  const cv::Mat second = f.draw(g)(target).clone();
  EXPECT_GT(changed_fraction(first, second), 0.02);  // the markers differ (same outline)
  // And the current cube's picture shows the pose held: the first target's picture.
  const cv::Mat current = f.draw(g)(f.view.current_rect()).clone();
  EXPECT_LT(changed_fraction(first, current), 0.01);
}

TEST(LevelView, TheGaugeIsGreenInsideTheTolerance) {
  Fixture f;
  Game g(first_level(), 0);
  to_first_bridge(g);
  g.update(input(4.1, kIdentity, false));  // 90 deg away
  ASSERT_FALSE(g.inside());
  const cv::Mat outside = f.draw(g);
  g.update(input(4.2, g.level().bridges[0].q_target, false));
  ASSERT_TRUE(g.inside());
  const cv::Mat inside = f.draw(g);
  EXPECT_GT(fraction_of(inside, kInsideBgr, 3), fraction_of(outside, kInsideBgr, 3) + 0.001);
  EXPECT_GT(fraction_of(outside, kOutsideBgr, 3), fraction_of(inside, kOutsideBgr, 3) + 0.0005);
}

TEST(LevelView, BannersAtTheEndOfTheLevel) {
  Fixture f;
  Game g(first_level(), 0);
  to_first_bridge(g);
  const cv::Mat playing = f.draw(g);
  // No grip: the time runs out at every try until no life is left.
  double t = 4.0;
  while (g.phase() != Phase::kGameOver && t < 1000.0) {
    t += 0.5;
    g.update(input(t, kIdentity, false));
  }
  ASSERT_EQ(g.phase(), Phase::kGameOver);
  const cv::Mat over = f.draw(g);
  EXPECT_GT(changed_fraction(playing(f.view.track_rect()), over(f.view.track_rect())), 0.05);
}

}  // namespace
}  // namespace cubexr::puzzletime

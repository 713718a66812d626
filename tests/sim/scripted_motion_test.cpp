#include "core/sim/scripted_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/sim/motion.hpp"
#include "core/sim/rng.hpp"
#include "core/sim/so3.hpp"
#include "tests/sim/motion_checks.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::sim {
namespace {

using testing::expect_consistent;

constexpr double kKnotSpacing_s = ScriptedMotion::Params{}.knot_spacing_s;

// Irregularly timed keys of a tumbling, wandering cube (consecutive rotations < 90 deg).
std::vector<TimedPose> random_keys(uint64_t seed, int n) {
  Rng rng(seed);
  std::vector<TimedPose> keys;
  double t = 0.5;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p(0.0, 0.5, 0.0);
  for (int k = 0; k < n; ++k) {
    keys.push_back({t, p, q});
    t += rng.uniform(0.2, 0.8);
    p += Eigen::Vector3d(rng.symmetric(0.05), rng.symmetric(0.05), rng.symmetric(0.05));
    q = q * exp_so3(Eigen::Vector3d(rng.symmetric(0.8), rng.symmetric(0.8), rng.symmetric(0.8)));
  }
  return keys;
}

// Each key of random_keys held for `hold_s` (the key repeated), then a move to the next.
std::vector<TimedPose> held_keys(uint64_t seed, int n, double hold_s) {
  std::vector<TimedPose> keys;
  double shift = 0.0;
  for (TimedPose key : random_keys(seed, n)) {
    key.t_s += shift;
    keys.push_back(key);
    key.t_s += hold_s;
    keys.push_back(key);
    shift += hold_s;
  }
  return keys;
}

bool same_pose(const MotionState& s, const TimedPose& key) {
  return s.p_W_B == key.p_W_B && s.q_W_B.coeffs() == key.q_W_B.coeffs();
}

TEST(ScriptedMotion, HeldPosesArePassedThroughExactlyAndAtRest) {
  // Key times off the knot grid: exact over at least (hold - 4 dt).
  const double hold_s = 4.0 * kKnotSpacing_s + 0.1;
  const ScriptedMotion motion(held_keys(3, 10, hold_s));
  const std::vector<TimedPose>& keys = motion.poses();  // normalised
  for (size_t k = 0; k + 1 < keys.size(); k += 2) {
    const double mid = 0.5 * (keys[k].t_s + keys[k + 1].t_s);
    int exact = 0;
    for (double t = keys[k].t_s; t <= keys[k + 1].t_s; t += 0.001) {
      const MotionState s = motion.at(t);
      if (!same_pose(s, keys[k])) continue;
      ++exact;
      EXPECT_EQ(s.v_W, Eigen::Vector3d::Zero());
      EXPECT_EQ(s.w_B, Eigen::Vector3d::Zero());
      EXPECT_EQ(s.alpha_B, Eigen::Vector3d::Zero());
    }
    EXPECT_GE(exact, static_cast<int>((hold_s - 4.0 * kKnotSpacing_s) / 0.001) - 1) << "key " << k;
    EXPECT_TRUE(same_pose(motion.at(mid), keys[k])) << "key " << k;
  }
}

TEST(ScriptedMotion, HoldsOnTheKnotGridAreExactFromOneKnotAfterToOneBefore) {
  // Keys on the grid t_first + k dt: the hold [t_a, t_b] is exact over [t_a + dt, t_b - dt].
  const TimedPose a{0.0, Eigen::Vector3d(0, 0.5, 0), Eigen::Quaterniond::Identity()};
  const Eigen::Quaterniond q_b(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()));
  const TimedPose b1{1.0, Eigen::Vector3d(0.1, 0.5, 0), q_b};
  TimedPose b2 = b1;
  b2.t_s = 1.5;
  TimedPose c = a;
  c.t_s = 2.5;
  const ScriptedMotion motion({a, b1, b2, c});
  for (double t = 1.0 + kKnotSpacing_s; t <= 1.5 - kKnotSpacing_s + 1e-12; t += 0.005) {
    EXPECT_TRUE(same_pose(motion.at(t), b1)) << t;
  }
  EXPECT_FALSE(same_pose(motion.at(1.0 + 0.5 * kKnotSpacing_s), b1));
  EXPECT_FALSE(same_pose(motion.at(1.5 - 0.5 * kKnotSpacing_s), b1));
}

TEST(ScriptedMotion, IsConsistentWithItsDerivativesBetweenKnots) {
  const std::vector<TimedPose> keys = random_keys(5, 15);
  const ScriptedMotion motion(keys);
  Rng rng(11);
  // Within one knot interval the spline is smooth (the stencil spans +-2h = +-2e-4 s).
  for (int n = 0; n < 300; ++n) {
    const double knot =
        std::floor(rng.uniform(-1.0, (keys.back().t_s - keys.front().t_s) / kKnotSpacing_s + 1.0));
    const double t = keys.front().t_s + (knot + rng.uniform(0.05, 0.95)) * kKnotSpacing_s;
    expect_consistent(motion, t, "sample " + std::to_string(n), 1e-4, 2e-6);
  }
}

TEST(ScriptedMotion, IsC2AcrossKnots) {
  const std::vector<TimedPose> keys = random_keys(8, 10);
  const ScriptedMotion motion(keys);
  constexpr double kEps = 1e-9;
  int knots = 0;
  for (double t = keys.front().t_s - kKnotSpacing_s; t <= keys.back().t_s + kKnotSpacing_s;
       t += kKnotSpacing_s) {
    const MotionState before = motion.at(t - kEps);
    const MotionState after = motion.at(t + kEps);
    EXPECT_LT((before.p_W_B - after.p_W_B).norm(), 1e-8) << t;
    EXPECT_LT(before.q_W_B.angularDistance(after.q_W_B), 1e-8) << t;
    EXPECT_LT((before.v_W - after.v_W).norm(), 1e-6) << t;
    EXPECT_LT((before.a_W - after.a_W).norm(), 1e-5) << t;
    EXPECT_LT((before.w_B - after.w_B).norm(), 1e-6) << t;
    EXPECT_LT((before.alpha_B - after.alpha_B).norm(), 1e-4) << t;
    ++knots;
  }
  EXPECT_GT(knots, 50);
}

TEST(ScriptedMotion, HoldsStillOutsideTheKeys) {
  const ScriptedMotion motion(random_keys(9, 6));
  const std::vector<TimedPose>& keys = motion.poses();
  // Still for t <= t_first - dt and t >= t_last + 2 dt (the first knot at or after t_last + dt).
  for (double t : {keys.front().t_s - 3.0, keys.front().t_s - 1.001 * kKnotSpacing_s,
                   keys.back().t_s + 2.0 * kKnotSpacing_s, keys.back().t_s + 5.0}) {
    const MotionState s = motion.at(t);
    EXPECT_EQ(s.v_W, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.w_B, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.a_W, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.alpha_B, Eigen::Vector3d::Zero());
  }
  EXPECT_TRUE(same_pose(motion.at(-100.0), keys.front()));
  EXPECT_TRUE(same_pose(motion.at(100.0), keys.back()));
  // Approaching the rest the state goes to rest continuously.
  const double knot_after_end =
      keys.front().t_s +
      std::ceil((keys.back().t_s - keys.front().t_s) / kKnotSpacing_s + 1.0) * kKnotSpacing_s;
  const MotionState near_end = motion.at(knot_after_end - 1e-7);
  EXPECT_LT(near_end.v_W.norm(), 1e-5);
  EXPECT_LT(near_end.w_B.norm(), 1e-5);
}

TEST(ScriptedMotion, ReproducesAConstantRateTurnBetweenItsEnds) {
  // Keys every 0.1 s of a 1 rad/s turn about a tilted axis: away from the ends the B-spline of
  // the turn's samples is the turn itself.
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  std::vector<TimedPose> keys;
  for (int k = 0; k <= 60; ++k) {
    const double t = 0.1 * k;
    keys.push_back({t, Eigen::Vector3d(0.2 * t, 0.5, 0.0), exp_so3(axis * t)});
  }
  const ScriptedMotion motion(keys);
  for (double t = 1.0; t <= 5.0; t += 0.0371) {
    const MotionState s = motion.at(t);
    EXPECT_LT((s.w_B - axis).norm(), 1e-9) << t;
    EXPECT_LT(s.alpha_B.norm(), 1e-8) << t;
    EXPECT_LT((s.v_W - Eigen::Vector3d(0.2, 0.0, 0.0)).norm(), 1e-9) << t;
    EXPECT_LT(s.q_W_B.angularDistance(exp_so3(axis * t)), 1e-9) << t;
  }
}

TEST(ScriptedMotion, SinglePoseIsARestMotion) {
  const TimedPose key{2.0, Eigen::Vector3d(0.1, 0.2, 0.3),
                      Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitY()))};
  const ScriptedMotion motion({key});
  for (double t : {0.0, 2.0, 9.0}) {
    EXPECT_EQ(motion.at(t).p_W_B, key.p_W_B);
    EXPECT_LT(motion.at(t).q_W_B.angularDistance(key.q_W_B), 1e-15);
    EXPECT_EQ(motion.at(t).w_B, Eigen::Vector3d::Zero());
  }
}

TEST(ScriptedMotion, RejectsBadKeysAndParams) {
  EXPECT_THROW(ScriptedMotion({}), std::invalid_argument);
  const TimedPose a{1.0, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()};
  TimedPose b = a;
  EXPECT_THROW(ScriptedMotion({a, b}), std::invalid_argument);  // equal times
  b.t_s = 0.5;
  EXPECT_THROW(ScriptedMotion({a, b}), std::invalid_argument);  // decreasing
  b.t_s = 2.0;
  b.p_W_B.x() = std::nan("");
  EXPECT_THROW(ScriptedMotion({a, b}), std::invalid_argument);
  b.p_W_B.x() = 0.0;
  b.q_W_B.coeffs().setZero();
  EXPECT_THROW(ScriptedMotion({a, b}), std::invalid_argument);
  b.q_W_B = Eigen::Quaterniond::Identity();
  EXPECT_THROW(ScriptedMotion({a, b}, ScriptedMotion::Params{0.0}), std::invalid_argument);
  b.t_s = 1e9;  // seconds typed as nanoseconds, say
  EXPECT_THROW(ScriptedMotion({a, b}), std::invalid_argument);
}

TEST(ScriptedMotion, NormalisesKeyQuaternionsAndTakesTheShortWay) {
  // -q is the same attitude: the motion must not turn the long way round.
  const TimedPose a{0.0, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()};
  Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  q.coeffs() *= -2.0;
  const TimedPose b{1.0, Eigen::Vector3d::Zero(), q};
  const ScriptedMotion motion({a, b});
  for (double t = -0.5; t <= 1.5; t += 0.01) {
    EXPECT_LE(motion.at(t).q_W_B.angularDistance(a.q_W_B), 0.3 + 1e-9);
    EXPECT_NEAR(motion.at(t).q_W_B.norm(), 1.0, 1e-12);
  }
}

// ---- the CSV file ----

std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    parse_motion_script(in, "m.csv");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kHeader = "t_s,x_m,y_m,z_m,qw,qx,qy,qz";

TEST(MotionScript, ReadsPosesAndTheOptionalGripColumn) {
  std::istringstream in(
      "# a comment\n"
      "t_s, x_m, y_m, z_m, qw, qx, qy, qz, grip_n\r\n"
      "0,0,0.5,0,1,0,0,0,0\n"
      "\n"
      "1.5, 0.1, 0.5, -0.2, 0, 0, 0, 2, 12.5\n");
  const MotionScript script = parse_motion_script(in, "m.csv");
  ASSERT_EQ(script.poses.size(), 2u);
  ASSERT_TRUE(script.has_grip());
  EXPECT_EQ(script.poses[1].t_s, 1.5);
  EXPECT_EQ(script.poses[1].p_W_B, Eigen::Vector3d(0.1, 0.5, -0.2));
  EXPECT_EQ(script.poses[1].q_W_B.coeffs(), Eigen::Quaterniond(0, 0, 0, 1).coeffs());  // normalised
  EXPECT_EQ(script.grip[0].total_n, 0.0);
  EXPECT_EQ(script.grip[1].t_s, 1.5);
  EXPECT_EQ(script.grip[1].total_n, 12.5);

  std::istringstream no_grip(std::string(kHeader) + "\n0,0,0,0,1,0,0,0\n1,0,0,0,1,0,0,0\n");
  EXPECT_FALSE(parse_motion_script(no_grip, "m.csv").has_grip());
}

TEST(MotionScript, ErrorsNameTheFileLineColumnAndWhatWasExpected) {
  const std::string row = "0,0,0.5,0,1,0,0,0\n";
  EXPECT_EQ(error_of("t,x_m,y_m,z_m,qw,qx,qy,qz\n" + row + row),
            "m.csv:1: header column 1: expected 't_s', got 't'");
  EXPECT_NE(error_of("t_s,x_m\n").find("m.csv:1: header: expected t_s,x_m,y_m,z_m,qw,qx,qy,qz"),
            std::string::npos);
  EXPECT_EQ(error_of(std::string(kHeader) + "\n" + row + "1,0,0.5,abc,1,0,0,0\n"),
            "m.csv:3: z_m: expected a finite number, got 'abc'");
  EXPECT_EQ(error_of(std::string(kHeader) + "\n" + row + "1,0,0.5,0,1,0,0,nan\n"),
            "m.csv:3: qz: expected a finite number, got 'nan'");
  EXPECT_EQ(error_of(std::string(kHeader) + "\n" + "# c\n1," + row.substr(2) + "1,0,0,0,1,0,0,0\n"),
            "m.csv:4: t_s: expected a time after the previous row's 1 s (times increase "
            "strictly), got '1'");
  EXPECT_EQ(error_of(std::string(kHeader) + "\n" + row + "1,0,0,0,0,0,0,0\n"),
            "m.csv:3: qw,qx,qy,qz: expected a non-zero quaternion, got '0,0,0,0'");
  EXPECT_EQ(error_of(std::string(kHeader) + "\n" + row),
            "m.csv:2: rows: expected at least 2 rows "
            "of poses, got '1'");
  EXPECT_NE(error_of(std::string(kHeader) + "\n" + row + "1,0,0,0,1,0,0\n")
                .find("m.csv:3: row: expected 8 comma-separated fields"),
            std::string::npos);
  EXPECT_EQ(error_of(std::string(kHeader) + ",grip_n\n0,0,0,0,1,0,0,0,1\n1,0,0,0,1,0,0,0,-2\n"),
            "m.csv:3: grip_n: expected a force >= 0 N, got '-2'");
  EXPECT_NE(error_of("").find("m.csv:1: header"), std::string::npos);
  EXPECT_THROW(read_motion_script("/nonexistent/m.csv"), std::invalid_argument);
}

TEST(MotionScript, MakeMotionPlaysAScriptFileAndTheValidatorChecksIt) {
  const cubexr::testing::TempDir dir("cubexr_script");
  const std::string path = dir.file("level.csv");
  {
    std::ofstream out(path);
    out << kHeader << "\n0,0,0.5,0,1,0,0,0\n1,0.2,0.5,0,0.7071067811865476,0,0,0.7071067811865476\n"
        << "2,0.2,0.5,0,0.7071067811865476,0,0,0.7071067811865476\n";
  }
  const auto motion = make_motion("script:" + path, 7);
  const MotionScript script = read_motion_script(path);
  const ScriptedMotion reference(script.poses);
  for (double t = -1.0; t < 3.0; t += 0.0173) {
    EXPECT_EQ(motion->at(t).p_W_B, reference.at(t).p_W_B);
    EXPECT_EQ(motion->at(t).q_W_B.coeffs(), reference.at(t).q_W_B.coeffs());
  }
  EXPECT_TRUE(same_pose(motion->at(1.5), script.poses[2]));
  expect_consistent(*motion, 0.77, "script");

  EXPECT_EQ(motion_name_error("script:" + path), "");
  for (std::string_view name : motion_names()) EXPECT_EQ(motion_name_error(name), "");
  const std::string unknown = motion_name_error("wobble");
  EXPECT_NE(unknown.find("wobble"), std::string::npos);
  EXPECT_NE(unknown.find("figure8"), std::string::npos);
  EXPECT_NE(unknown.find("script:FILE.csv"), std::string::npos);
  EXPECT_NE(motion_name_error("script:").find("script:FILE.csv"), std::string::npos);
  EXPECT_NE(motion_name_error("script:" + dir.file("missing.csv")).find("cannot open"),
            std::string::npos);
  EXPECT_THROW(make_motion("script:", 1), std::invalid_argument);
  {
    std::ofstream out(dir.file("bad.csv"));
    out << kHeader << "\n0,0,0.5,0,1,0,0,0\n";
  }
  EXPECT_NE(motion_name_error("script:" + dir.file("bad.csv")).find("bad.csv:2: rows"),
            std::string::npos);
}

}  // namespace
}  // namespace cubexr::sim

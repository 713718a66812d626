// PausingMotion: the rest windows, continuity across every segment boundary, consistency of the
// derivatives, the identity for hold_s = 0, parameter validation, and SimulatedCube's composition.
#include "core/sim/pausing_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/sim/simulated_cube.hpp"
#include "tests/sim/motion_checks.hpp"

namespace cubexr::sim {
namespace {

constexpr uint64_t kSeed = 7;

PausingMotion make_pausing(const PausingMotion::Params& p, const std::string& name = "slow") {
  return PausingMotion(make_motion(name, kSeed), p);
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return log_so3(a.conjugate() * b).norm();
}

// The period's boundaries: start of the ramp up, its end, start of the ramp down, start of the hold.
std::vector<double> boundaries(const PausingMotion::Params& p, int periods) {
  std::vector<double> b;
  const double P = p.move_s + p.hold_s;
  for (int k = 0; k < periods; ++k) {
    b.push_back(k * P);
    b.push_back(k * P + p.ramp_s);
    b.push_back(k * P + p.move_s - p.ramp_s);
    b.push_back(k * P + p.move_s);
  }
  return b;
}

TEST(PausingMotion, DefaultsAreDocumented) {
  const PausingMotion::Params p;
  EXPECT_DOUBLE_EQ(p.move_s, 10.0);
  EXPECT_DOUBLE_EQ(p.hold_s, 2.5);
  EXPECT_DOUBLE_EQ(p.ramp_s, 1.0);
}

TEST(PausingMotion, StillDuringEveryHold) {
  for (const char* name : {"slow", "fast", "figure8"}) {
    const PausingMotion m = make_pausing({}, name);
    const double P = m.period_s();
    for (int k = 0; k < 4; ++k) {
      const double begin = k * P + 10.0, end = (k + 1) * P;
      const MotionState first = m.at(begin);
      for (double t = begin; t <= end; t += 0.05) {
        const MotionState s = m.at(t);
        const std::string what = std::string(name) + " t=" + std::to_string(t);
        ASSERT_TRUE(m.in_hold(t)) << what;
        EXPECT_LT(s.v_W.norm(), 1e-9) << what;
        EXPECT_LT(s.a_W.norm(), 1e-9) << what;
        EXPECT_LT(s.w_B.norm(), 1e-9) << what;
        EXPECT_LT(s.alpha_B.norm(), 1e-9) << what;
        EXPECT_LT((s.p_W_B - first.p_W_B).norm(), 1e-12) << what;
        EXPECT_LT(angle_between(s.q_W_B, first.q_W_B), 1e-12) << what;
        EXPECT_DOUBLE_EQ(s.t_s, t);
      }
    }
  }
}

TEST(PausingMotion, RestWindowsAtTheExpectedTimes) {
  const PausingMotion::Params p{6.0, 1.5, 0.5};
  const PausingMotion m = make_pausing(p);
  const double P = 7.5;
  EXPECT_DOUBLE_EQ(m.period_s(), P);
  // Moving (well inside each move segment, off the ramps) with the inner motion's full speed.
  const auto inner = make_motion("slow", kSeed);
  const double D = p.move_s - p.ramp_s;  // inner time per move segment
  for (int k = 0; k < 5; ++k) {
    for (double tau = p.ramp_s; tau <= p.move_s - p.ramp_s; tau += 0.25) {
      const double t = k * P + tau;
      EXPECT_FALSE(m.in_hold(t)) << t;
      const MotionState s = m.at(t);
      const MotionState r = inner->at(k * D + 0.5 * p.ramp_s + (tau - p.ramp_s));
      EXPECT_LT((s.p_W_B - r.p_W_B).norm(), 1e-12) << t;
      EXPECT_LT((s.v_W - r.v_W).norm(), 1e-12) << t;
      EXPECT_LT((s.a_W - r.a_W).norm(), 1e-12) << t;
      EXPECT_LT((s.w_B - r.w_B).norm(), 1e-12) << t;
      EXPECT_LT((s.alpha_B - r.alpha_B).norm(), 1e-12) << t;
      EXPECT_GT(s.v_W.norm() + s.w_B.norm(), 1e-6) << t;  // really moving
    }
    // The hold starts at k P + move_s and ends at (k + 1) P; the ramps around it move a little.
    EXPECT_FALSE(m.in_hold(k * P + p.move_s - 0.01));
    EXPECT_TRUE(m.in_hold(k * P + p.move_s));
    EXPECT_TRUE(m.in_hold(k * P + P - 0.01));
    EXPECT_FALSE(m.in_hold(k * P + P + 0.01));
    EXPECT_GT(m.at(k * P + p.move_s - 0.01).w_B.norm(), 0.0);
    EXPECT_GT(m.at(k * P + P + 0.01).w_B.norm(), 0.0);
    // Each hold is where the inner motion was after (k + 1) D: the cube resumes from there.
    const MotionState h = m.at(k * P + p.move_s + 0.5 * p.hold_s);
    EXPECT_LT((h.p_W_B - inner->at((k + 1) * D).p_W_B).norm(), 1e-12) << k;
  }
  // Starts at rest at t = 0 (the ramp up begins there).
  EXPECT_LT(m.at(0.0).v_W.norm(), 1e-12);
  EXPECT_LT(m.at(0.0).w_B.norm(), 1e-12);
}

TEST(PausingMotion, ContinuousAcrossSegmentBoundaries) {
  const PausingMotion::Params p;
  for (const char* name : {"slow", "fast", "figure8"}) {
    const PausingMotion m = make_pausing(p, name);
    for (const double b : boundaries(p, 3)) {
      // A jump would be O(1); what remains at ±eps is the O(eps) change of a continuous state
      // (the fast motion turns at up to a few rad/s, its alpha changes at ~1e3 rad/s³).
      const double eps = 1e-9;
      const MotionState l = m.at(b - eps), r = m.at(b + eps);
      const std::string what = std::string(name) + " boundary t=" + std::to_string(b);
      // Position and attitude (C0), v and w (C1), a and alpha (C2: s'' is continuous too, only
      // the jerk jumps).
      EXPECT_LT((l.p_W_B - r.p_W_B).norm(), 1e-7) << what;
      EXPECT_LT(angle_between(l.q_W_B, r.q_W_B), 1e-7) << what;
      EXPECT_LT((l.v_W - r.v_W).norm(), 1e-6) << what;
      EXPECT_LT((l.w_B - r.w_B).norm(), 1e-6) << what;
      EXPECT_LT((l.a_W - r.a_W).norm(), 1e-4) << what;
      EXPECT_LT((l.alpha_B - r.alpha_B).norm(), 1e-4) << what;
    }
    // t = 0 also joins the (extended) previous period's hold: the motion is defined for t < 0.
    EXPECT_LT(m.at(-1e-3).v_W.norm(), 1e-12) << name;
  }
}

TEST(PausingMotion, DerivativesConsistentEverywhere) {
  const PausingMotion::Params p;
  const PausingMotion m = make_pausing(p, "fast");
  // Inside every segment (the stencil within one segment): the tight check of the named motions.
  const double P = m.period_s();
  for (int k = 0; k < 2; ++k) {
    for (const double tau : {0.3, 0.5, 0.97, 1.2, 5.0, 8.8, 9.03, 9.5, 9.9, 11.0, 12.3}) {
      testing::expect_consistent(m, k * P + tau, "fast paused");
    }
  }
  // Straddling a boundary: only the jerk jumps there, so the difference of v matches a to
  // O(h |jump|); a shorter step and a looser tolerance.
  for (const double b : boundaries(p, 2)) {
    testing::expect_consistent(m, b, "fast paused at a boundary", 1e-5, 1e-3);
    testing::expect_consistent(m, b + 2e-5, "fast paused near a boundary", 1e-5, 1e-3);
    testing::expect_consistent(m, b - 2e-5, "fast paused near a boundary", 1e-5, 1e-3);
  }
}

TEST(PausingMotion, ZeroHoldIsTheInnerMotion) {
  const PausingMotion m = make_pausing({10.0, 0.0, 1.0}, "figure8");
  const auto inner = make_motion("figure8", kSeed);
  for (double t = -3.0; t < 40.0; t += 0.37) {
    const MotionState s = m.at(t), r = inner->at(t);
    EXPECT_EQ(s.p_W_B, r.p_W_B) << t;
    EXPECT_EQ(s.v_W, r.v_W) << t;
    EXPECT_EQ(s.a_W, r.a_W) << t;
    EXPECT_EQ(s.q_W_B.coeffs(), r.q_W_B.coeffs()) << t;
    EXPECT_EQ(s.w_B, r.w_B) << t;
    EXPECT_EQ(s.alpha_B, r.alpha_B) << t;
    EXPECT_FALSE(m.in_hold(t));
  }
}

TEST(PausingMotion, BadParametersThrowNamingThem) {
  const auto expect_throw_naming = [](const PausingMotion::Params& p, const std::string& key) {
    try {
      PausingMotion m(make_motion("slow", kSeed), p);
      ADD_FAILURE() << "no throw for bad " << key;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expect_throw_naming({0.0, 2.5, 1.0}, "move_s");
  expect_throw_naming({-1.0, 2.5, 1.0}, "move_s");
  expect_throw_naming({nan, 2.5, 1.0}, "move_s");
  expect_throw_naming({10.0, -0.1, 1.0}, "hold_s");
  expect_throw_naming({10.0, nan, 1.0}, "hold_s");
  expect_throw_naming({10.0, 2.5, 0.0}, "ramp_s");
  expect_throw_naming({10.0, 2.5, -1.0}, "ramp_s");
  expect_throw_naming({1.5, 2.5, 1.0}, "ramp_s");  // two ramps do not fit in the move
  EXPECT_THROW(PausingMotion(nullptr, PausingMotion::Params{}), std::invalid_argument);
  EXPECT_NO_THROW(PausingMotion(make_motion("slow", kSeed), PausingMotion::Params{2.0, 1.0, 1.0}));
}

// SimulatedCube (what `cubexr sim` runs): still for start_hold_s, then the pause pattern starts
// when the eased start has brought the cube up to speed: inner time s = t - hold - 1/2 after it.
TEST(PausingMotion, SimulatedCubeRestsAtStartThenEveryPeriod) {
  SimulatedCube::Params cp;
  cp.motion = "slow";
  cp.seed = kSeed;
  cp.start_hold_s = 3.0;
  cp.pause_every_s = 10.0;
  cp.pause_for_s = 2.5;
  const SimulatedCube cube(cp);
  const auto still = [&](double t) {
    const MotionState s = cube.truth(t);
    return s.v_W.norm() < 1e-9 && s.w_B.norm() < 1e-9 && s.a_W.norm() < 1e-9 &&
           s.alpha_B.norm() < 1e-9;
  };
  for (double t = 0.0; t <= 3.0; t += 0.1) EXPECT_TRUE(still(t)) << t;
  const double offset = 3.0 + 0.5;  // the eased start's hold plus half its 1 s ramp
  for (int k = 0; k < 3; ++k) {
    const double begin = offset + k * 12.5 + 10.0;
    for (double t = begin + 0.01; t < begin + 2.5; t += 0.1) EXPECT_TRUE(still(t)) << t;
    EXPECT_FALSE(still(begin - 3.0)) << k;
    EXPECT_FALSE(still(begin + 3.5)) << k;
  }
  // Off the ramps' ends (4, 4.5, 12.5, 13.5, then every 12.5 s), where only the jerk jumps.
  for (double t = 0.05; t < 30.0; t += 0.9) testing::expect_consistent(cube.motion(), t, "cube");

  // The defaults leave the motion as it was: no pauses (what `cubexr record --simulate` uses).
  SimulatedCube::Params plain;
  plain.seed = kSeed;
  const SimulatedCube unpaused(plain);
  const auto inner = make_motion("slow", kSeed);
  for (double t = 0.0; t < 30.0; t += 0.7) EXPECT_EQ(unpaused.truth(t).p_W_B, inner->at(t).p_W_B);
}

}  // namespace
}  // namespace cubexr::sim

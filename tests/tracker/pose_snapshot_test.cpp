// PoseSnapshot: Eigen accessors round-trip, and predict() extrapolates with constant velocities
// within its horizon.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/tracker/pose_snapshot.hpp"

namespace cubexr::tracker {
namespace {

PoseSnapshot moving_snapshot() {
  PoseSnapshot s;
  s.t_ns = 1'000'000'000;
  s.orientation_valid = s.orientation_tracked = true;
  s.position_valid = s.position_tracked = true;
  s.set_q_W_B(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized())));
  s.set_p_W_B(Eigen::Vector3d(0.1, 0.5, 0.2));
  s.set_v_W_B(Eigen::Vector3d(0.3, -0.2, 0.1));
  s.set_w_B(Eigen::Vector3d(0.0, 0.0, 2.0));  // about B's z
  return s;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd((a.conjugate() * b).normalized()).angle();
}

TEST(PoseSnapshot, AccessorsRoundTrip) {
  PoseSnapshot s;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d(0, 1, 2).normalized()).matrix();
  T.translation() = Eigen::Vector3d(0.5, -1, 2);
  s.set_T_C_W(T);
  EXPECT_TRUE(s.T_C_W().isApprox(T, 1e-12));
  s.set_q_W_B(Eigen::Quaterniond(T.rotation()));
  s.set_p_W_B(T.translation());
  EXPECT_TRUE(s.T_W_B().isApprox(T, 1e-12));
  EXPECT_STREQ(to_string(TrackingState::kInertialOnly), "inertial_only");
}

TEST(PoseSnapshot, PredictTurnsAboutTheBodyRateAndMovesWithTheVelocity) {
  const PoseSnapshot s = moving_snapshot();
  const PoseSnapshot p = predict(s, s.t_ns + 50'000'000);  // +50 ms
  EXPECT_EQ(p.t_ns, s.t_ns + 50'000'000);
  // Body rate on the right: q(t) = q0 * Rz(2 rad/s * 0.05 s).
  const Eigen::Quaterniond expected =
      s.q_W_B_quat() * Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(angle_between(p.q_W_B_quat(), expected), 1e-9);
  EXPECT_TRUE(p.p_W_B_vec().isApprox(s.p_W_B_vec() + 0.05 * s.v_W_B_vec(), 1e-12));
  // Backwards too.
  const PoseSnapshot b = predict(s, s.t_ns - 20'000'000);
  EXPECT_TRUE(b.p_W_B_vec().isApprox(s.p_W_B_vec() - 0.02 * s.v_W_B_vec(), 1e-12));
}

TEST(PoseSnapshot, PredictIsClampedToItsHorizon) {
  const PoseSnapshot s = moving_snapshot();
  const PoseSnapshot far = predict(s, s.t_ns + 5'000'000'000, 0.1);
  EXPECT_TRUE(far.p_W_B_vec().isApprox(s.p_W_B_vec() + 0.1 * s.v_W_B_vec(), 1e-12));
  const PoseSnapshot none = predict(s, s.t_ns + 5'000'000'000, 0.0);
  EXPECT_TRUE(none.p_W_B_vec().isApprox(s.p_W_B_vec(), 1e-15));
  EXPECT_LT(angle_between(none.q_W_B_quat(), s.q_W_B_quat()), 1e-12);
}

TEST(PoseSnapshot, InvalidPositionIsNotExtrapolated) {
  PoseSnapshot s = moving_snapshot();
  s.position_valid = s.position_tracked = false;
  const PoseSnapshot p = predict(s, s.t_ns + 50'000'000);
  EXPECT_TRUE(p.p_W_B_vec().isApprox(s.p_W_B_vec(), 1e-15));
  EXPECT_FALSE(p.position_valid);
  EXPECT_GT(angle_between(p.q_W_B_quat(), s.q_W_B_quat()), 0.09);  // orientation still turns
}

}  // namespace
}  // namespace cubexr::tracker

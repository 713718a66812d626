// The prediction at the display time (core/tracker/motion_extrapolation, pose_snapshot predict):
// the fading-acceleration integrals, the body origin's acceleration from the IMU, and the
// tracker's prediction 40 ms ahead during fast hand motion against constant velocity.
#include "core/tracker/motion_extrapolation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/imu/strapdown.hpp"
#include "core/tracker/pose_snapshot.hpp"
#include "tests/tracker/prediction_scenario.hpp"

namespace cubexr::tracker {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(FadingAcceleration, IntegralsTendToConstantAccelerationAndToAHeldVelocity) {
  // Δ << τ: ½ Δ² - Δ³ / (6 τ) + ... and Δ.
  EXPECT_NEAR(fading_displacement(1e-3, 0.05), 0.5e-6 - 1e-9 / 0.3, 1e-10);
  EXPECT_NEAR(fading_velocity(1e-3, 0.05), 1e-3, 1e-5);
  // Δ >> τ: the acceleration is spent: velocity gains τ, position τ (Δ - τ).
  EXPECT_NEAR(fading_velocity(1.0, 0.01), 0.01, 1e-9);
  EXPECT_NEAR(fading_displacement(1.0, 0.01), 0.01 * 0.99, 1e-9);
  // Even and odd; τ = 0 is constant velocity.
  EXPECT_DOUBLE_EQ(fading_displacement(-0.04, 0.05), fading_displacement(0.04, 0.05));
  EXPECT_DOUBLE_EQ(fading_velocity(-0.04, 0.05), -fading_velocity(0.04, 0.05));
  EXPECT_EQ(fading_displacement(0.04, 0.0), 0.0);
  EXPECT_EQ(fading_velocity(0.04, 0.0), 0.0);
}

TEST(AccelerationEstimator, RestInAnyOrientationIsNoAcceleration) {
  const Eigen::Matrix3d R_B_I =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  AccelerationEstimator estimator({}, R_B_I, Eigen::Vector3d(0.01, -0.02, 0.015));
  const Eigen::Quaterniond q_W_B(
      Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.3, -1, 0.5).normalized()));
  // At rest the accelerometer reads -g in I: f_I = R_I_W (0 - g_W).
  const Eigen::Matrix3d R_I_W = (q_W_B.toRotationMatrix() * R_B_I).transpose();
  const Eigen::Vector3d f_I = R_I_W * (-imu::gravity_W_m_s2());
  EXPECT_FALSE(estimator.ready());
  for (int k = 0; k < 200; ++k) estimator.add(k * 1'000'000, Eigen::Vector3d::Zero(), f_I);
  ASSERT_TRUE(estimator.ready());
  EXPECT_LT(estimator.linear_acceleration_W(q_W_B).norm(), 1e-9);
  EXPECT_LT(estimator.angular_acceleration_B().norm(), 1e-9);
}

TEST(AccelerationEstimator, ASpinAboutTheOriginLeavesItUnaccelerated) {
  // The IMU 3 cm off the axis of a steady 10 rad/s spin reads the centripetal -ω² r; the cube's
  // origin on the axis does not move.
  const Eigen::Vector3d r_B(0.03, 0.0, 0.0);
  AccelerationEstimator estimator({}, Eigen::Matrix3d::Identity(), r_B);
  const Eigen::Vector3d w_B(0.0, 0.0, 10.0);
  Eigen::Quaterniond q_W_B = Eigen::Quaterniond::Identity();
  for (int k = 0; k < 300; ++k) {
    q_W_B = (q_W_B * Eigen::Quaterniond(Eigen::AngleAxisd(10.0 * 1e-3, Eigen::Vector3d::UnitZ())))
                .normalized();
    const Eigen::Vector3d a_imu_B = w_B.cross(w_B.cross(r_B));
    const Eigen::Vector3d f_B = a_imu_B - q_W_B.conjugate() * imu::gravity_W_m_s2();
    estimator.add(k * 1'000'000, w_B, f_B);
  }
  EXPECT_LT(estimator.linear_acceleration_W(q_W_B).norm(), 0.05);  // m/s², vs 3 m/s² at the IMU
}

TEST(AccelerationEstimator, ALinearAccelerationIsFoundAndAKnockIsClamped) {
  AccelerationEstimator estimator({}, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d a_W(4.0, -2.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    estimator.add(k * 1'000'000, Eigen::Vector3d::Zero(), a_W - imu::gravity_W_m_s2());
  }
  // Shrunk by |a|² / (|a|² + floor²): 0.4 % at 4.6 m/s².
  const double floor = MotionExtrapolationParams{}.acceleration_floor_m_s2;
  const Eigen::Vector3d expected = a_W * (a_W.squaredNorm() / (a_W.squaredNorm() + floor * floor));
  EXPECT_LT((estimator.linear_acceleration_W(Eigen::Quaterniond::Identity()) - expected).norm(),
            1e-6);
  EXPECT_LT((expected - a_W).norm(), 0.01 * a_W.norm());
  for (int k = 200; k < 400; ++k) {
    estimator.add(k * 1'000'000, Eigen::Vector3d::Zero(), Eigen::Vector3d(400.0, 0.0, 0.0));
  }
  EXPECT_NEAR(estimator.linear_acceleration_W(Eigen::Quaterniond::Identity()).norm(),
              MotionExtrapolationParams{}.max_linear_acceleration_m_s2, 1e-9);
}

TEST(AccelerationEstimator, ASmallAccelerationIsTakenForTheSensorsResidualError) {
  // 0.02 g: what a calibrated accelerometer's bias leaves; it must not drift the prediction.
  AccelerationEstimator estimator({}, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d bias(0.196, 0.0, 0.0);
  for (int k = 0; k < 200; ++k) {
    estimator.add(k * 1'000'000, Eigen::Vector3d::Zero(), bias - imu::gravity_W_m_s2());
  }
  EXPECT_LT(estimator.linear_acceleration_W(Eigen::Quaterniond::Identity()).norm(),
            0.5 * bias.norm());
}

TEST(AccelerationEstimator, RejectsParametersThatAreNotPositive) {
  MotionExtrapolationParams p;
  p.acceleration_lowpass_s = 0.0;
  EXPECT_THROW(AccelerationEstimator(p, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()),
               std::invalid_argument);
}

TEST(Prediction, FortyMillisecondsAheadDuringFastMotionBeatsConstantVelocity) {
  test::PredictionScenario scenario;
  scenario.motion = "fast";  // 1-3 Hz shaking, 2.5 g and 500°/s peaks
  scenario.seconds = 8.0;
  scenario.horizons_s = {0.04};
  const auto scores = test::run_prediction_scenario(scenario);
  ASSERT_EQ(scores.size(), 1u);
  const test::PredictionScore& s = scores[0];
  ASSERT_GT(s.queries, 500u);
  std::printf(
      "[prediction] 40 ms ahead, fast: %.2f mm %.2f° RMS; constant velocity %.2f mm %.2f°\n",
      s.position_rms_m * 1e3, s.rotation_rms_rad / kDeg, s.cv_position_rms_m * 1e3,
      s.cv_rotation_rms_rad / kDeg);
  // The bounds (≤ 6 mm, ≤ 2° RMS), and clearly below the baseline of the same run.
  EXPECT_LT(s.position_rms_m, 0.006);
  EXPECT_LT(s.rotation_rms_rad, 2.0 * kDeg);
  EXPECT_LT(s.position_rms_m, 0.8 * s.cv_position_rms_m);
  EXPECT_LT(s.rotation_rms_rad, 0.8 * s.cv_rotation_rms_rad);
}

TEST(Prediction, DisabledIsConstantVelocity) {
  test::PredictionScenario scenario;
  scenario.motion = "slow";
  scenario.seconds = 3.0;
  scenario.horizons_s = {0.04};
  scenario.params.extrapolation.enabled = false;
  const auto scores = test::run_prediction_scenario(scenario);
  ASSERT_GT(scores[0].queries, 100u);
  EXPECT_DOUBLE_EQ(scores[0].position_rms_m, scores[0].cv_position_rms_m);
  EXPECT_DOUBLE_EQ(scores[0].rotation_rms_rad, scores[0].cv_rotation_rms_rad);
}

// The detector's blur model moves the cube's points with (v_C, w_C) over the exposure: they must
// move them as the predicted pose itself moves, at any orientation of the cube and the camera.
TEST(Prediction, InTheCameraTheVelocitiesMoveTheCubesPointsAsThePoseDoes) {
  PoseSnapshot s;
  s.world_aligned = s.position_valid = s.orientation_valid = true;
  s.t_ns = 1'000'000'000;
  s.set_q_W_B(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized())));
  s.set_p_W_B({0.1, -0.2, 1.1});
  s.set_v_W_B({0.8, -0.3, 0.2});
  s.set_w_B({2.0, -1.0, 3.0});
  Eigen::Isometry3d T_C_W = Eigen::Isometry3d::Identity();
  T_C_W.linear() =
      Eigen::AngleAxisd(-1.9, Eigen::Vector3d(0.2, 1, -0.3).normalized()).toRotationMatrix();
  T_C_W.translation() = Eigen::Vector3d(0.05, 0.9, 0.4);
  s.set_T_C_W(T_C_W);

  const int64_t t_ns = s.t_ns + 5'000'000;
  const int64_t step_ns = 100'000;  // 0.1 ms
  const std::optional<CameraPrediction> now = predict_in_camera(s, t_ns);
  const std::optional<Eigen::Isometry3d> later = predict_T_C_B(s, t_ns + step_ns);
  ASSERT_TRUE(now && later);
  for (const Eigen::Vector3d& p_B :
       {Eigen::Vector3d(0.03, 0.02, -0.03), Eigen::Vector3d(-0.03, 0.03, 0.03),
        Eigen::Vector3d(0, 0, 0)}) {
    const Eigen::Vector3d moved = (*later * p_B - now->T_C_B * p_B) / (step_ns * 1e-9);
    const Eigen::Vector3d model = now->v_C_m_s + now->w_C_rad_s.cross(now->T_C_B.linear() * p_B);
    EXPECT_LT((moved - model).norm(), 1e-3) << p_B.transpose();
  }
  s.world_aligned = false;
  EXPECT_FALSE(predict_in_camera(s, t_ns));
}

}  // namespace
}  // namespace cubexr::tracker

// The ESKF fusion mode on the analytic scenario (fusion_scenario.hpp): accuracy with latency,
// biases, unknown lever arm and time offset; occlusions; gating; every rejected input leaving
// the state as it was.
#include "core/fusion/eskf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/fusion/eskf_fusion.hpp"
#include "core/fusion/pose_fusion.hpp"
#include "tests/fusion/fusion_scenario.hpp"
#include "tests/support/angles.hpp"

namespace cubexr::fusion {
namespace {

using test::known_setup;
using test::rotation_error_rad;
using test::run_scenario;
using test::Scenario;
using test::Step;

using cubexr::test::kDeg;

struct Errors {
  double position_rms_m = 0, position_max_m = 0, rotation_rms_rad = 0, rotation_max_rad = 0;
  size_t n = 0;
};

// Errors of pose() against the truth of M from `from_s` on (and before `to_s`).
Errors run_and_score(PoseFusion& f, const Scenario& sc, double from_s, double to_s = 1e9) {
  Errors e;
  double sp = 0, sr = 0;
  run_scenario(f, sc, [&](const Step& s) {
    if (s.t_s < from_s || s.t_s >= to_s) return;
    const FusedPose p = f.pose();
    ASSERT_TRUE(p.valid) << "t " << s.t_s;
    const double dp = (p.p_W_M - s.p_W_M).norm();
    const double dr = rotation_error_rad(p.q_W_M, s.q_W_M);
    sp += dp * dp;
    sr += dr * dr;
    e.position_max_m = std::max(e.position_max_m, dp);
    e.rotation_max_rad = std::max(e.rotation_max_rad, dr);
    ++e.n;
  });
  e.position_rms_m = std::sqrt(sp / static_cast<double>(std::max<size_t>(e.n, 1)));
  e.rotation_rms_rad = std::sqrt(sr / static_cast<double>(std::max<size_t>(e.n, 1)));
  return e;
}

Scenario realistic() {
  Scenario sc;
  sc.duration_s = 20.0;
  sc.acc_bias_m_s2 = {0.15, -0.1, 0.2};
  sc.gyr_bias_rad_s = {0.02, -0.015, 0.01};
  sc.acc_noise_m_s2 = 0.08;  // ~MPU-9250 at 1 kHz (300 µg/√Hz over 500 Hz, plus margin)
  sc.gyr_noise_rad_s = 0.005;
  sc.camera_position_noise_m = 0.002;
  sc.camera_rotation_noise_rad = 0.5 * kDeg;
  sc.camera_latency_s = 0.040;
  return sc;
}

TEST(EskfMath, ExpLogRoundTrip) {
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(1e-12, 0, 0),
                                   Eigen::Vector3d(0, 3.0, 0)}) {
    EXPECT_LT((quaternion_log(quaternion_exp(v)) - v).norm(), 1e-9) << v.transpose();
  }
  // Log takes the short way round for q and −q alike.
  const Eigen::Quaterniond q = quaternion_exp({0.0, 0.0, 0.5});
  const Eigen::Quaterniond minus_q(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_LT((quaternion_log(minus_q) - Eigen::Vector3d(0, 0, 0.5)).norm(), 1e-12);
}

TEST(EskfMath, SparseCovariancePropagationMatchesDenseProduct) {
  // The blockwise Φ P Φᵀ against an explicit dense Φ built from the same error dynamics.
  EskfState x;
  x.q_W_I = quaternion_exp({0.3, -0.2, 0.5});
  x.v_W_I = {0.2, 0.1, -0.3};
  x.gyro_bias_rad_s = {0.01, 0.02, -0.01};
  x.acc_bias_m_s2 = {0.1, -0.05, 0.02};
  x.acc_scale = {0.01, -0.02, 0.005};
  x.gyro_scale = {-0.01, 0.01, 0.02};
  x.acc_cross_axis << 0.01, -0.005, 0.002, 0.015, -0.01, 0.003;
  x.gyro_cross_axis << -0.004, 0.01, 0.006, -0.012, 0.002, 0.008;
  ImuInterval in;
  in.gyr_rad_s = {0.5, -1.0, 2.0};
  in.acc_m_s2 = {1.0, 2.0, 9.0};
  const double dt = 0.004;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, kEskfDim, kEskfDim> L;
  for (int r = 0; r < kEskfDim; ++r) {
    for (int c = 0; c < kEskfDim; ++c) L(r, c) = n(rng);
  }
  const EskfCovariance P0 = L * L.transpose() * 1e-3;
  EskfNoise zero_noise;
  zero_noise.gyro_noise_rad_s_sqrt_hz = zero_noise.acc_noise_m_s2_sqrt_hz = 0.0;
  zero_noise.gyro_bias_walk_rad_s2_sqrt_hz = zero_noise.acc_bias_walk_m_s3_sqrt_hz = 0.0;
  zero_noise.time_offset_walk_sqrt_s = 0.0;
  EskfCovariance P = P0;
  propagate_covariance(P, x, in, dt, zero_noise, true, true);

  using I = EskfIndex;
  const Eigen::Vector3d w_u = in.gyr_rad_s - x.gyro_bias_rad_s;
  const Eigen::Vector3d a_u = in.acc_m_s2 - x.acc_bias_m_s2;
  const Eigen::Vector3d w = corrected_rate(x, in.gyr_rad_s);
  const Eigen::Vector3d a = corrected_acceleration(x, in.acc_m_s2);
  const Eigen::Matrix3d R = (x.q_W_I * quaternion_exp(0.5 * dt * w)).toRotationMatrix();
  EskfCovariance Phi = EskfCovariance::Identity();
  const Eigen::Matrix3d vth = -R * skew(a) * dt, vba = -R * dt, vsa = R * a_u.asDiagonal() * dt;
  Phi.block<3, 3>(I::kP, I::kV) = Eigen::Matrix3d::Identity() * dt;
  Phi.block<3, 3>(I::kP, I::kTheta) = 0.5 * dt * vth;
  Phi.block<3, 3>(I::kP, I::kBa) = 0.5 * dt * vba;
  Phi.block<3, 3>(I::kP, I::kAccScale) = 0.5 * dt * vsa;
  Phi.block<3, 3>(I::kV, I::kTheta) = vth;
  Phi.block<3, 3>(I::kV, I::kBa) = vba;
  Phi.block<3, 3>(I::kV, I::kAccScale) = vsa;
  Phi.block<3, 3>(I::kTheta, I::kTheta) = quaternion_exp(-dt * w).toRotationMatrix();
  Phi.block<3, 3>(I::kTheta, I::kBg) = -Eigen::Matrix3d::Identity() * dt;
  Phi.block<3, 3>(I::kTheta, I::kGyroScale) = Eigen::Matrix3d(w_u.asDiagonal()) * dt;
  const Eigen::Matrix<double, 3, 6> vma = R * cross_axis_jacobian(a_u) * dt;
  Phi.block<3, 6>(I::kP, I::kAccCrossAxis) = 0.5 * dt * vma;
  Phi.block<3, 6>(I::kV, I::kAccCrossAxis) = vma;
  Phi.block<3, 6>(I::kTheta, I::kGyroCrossAxis) = cross_axis_jacobian(w_u) * dt;
  const EskfCovariance expected = Phi * P0 * Phi.transpose();
  EXPECT_LT((P - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(EskfFusion, InvalidUntilTheFirstCameraPose) {
  EskfFusion f(known_setup());
  ImuSample s;
  for (int k = 0; k < 10; ++k) {
    s.t_ns = k * 1'000'000;
    s.acc_m_s2 = {0, 0, 9.80665};
    f.add_imu(s);
    EXPECT_FALSE(f.pose().valid);
  }
}

TEST(EskfFusion, NoiselessTrackingIsExact) {
  EskfFusion f(known_setup());
  Scenario sc;
  sc.duration_s = 6.0;
  const Errors e = run_and_score(f, sc, 2.0);
  EXPECT_LT(e.position_max_m, 0.5e-3);
  EXPECT_LT(e.rotation_max_rad, 0.05 * kDeg);
}

TEST(EskfFusion, RealisticSensorsWithLatencyAndUnknownLeverArm) {
  FusionSetup setup = known_setup();
  setup.lever_arm_known = false;
  setup.T_I_M.translation().setZero();  // 4 cm away in truth
  EskfFusion f(setup);
  const Scenario sc = realistic();
  const Errors e = run_and_score(f, sc, 10.0);
  // Camera alone: 2 mm per axis (3.5 mm) and 0.5° per frame, 40 ms late at ~0.3 m/s (12 mm if
  // held); the fusion must beat both.
  EXPECT_LT(e.position_rms_m, 2.5e-3);
  EXPECT_LT(e.rotation_rms_rad, 0.25 * kDeg);
  const EskfState& x = f.horizon_state();
  EXPECT_LT((x.p_I_M - sc.T_I_M.translation()).norm(), 8e-3) << x.p_I_M.transpose();  // of 40 mm
  EXPECT_LT((x.gyro_bias_rad_s - sc.gyr_bias_rad_s).norm(), 0.003);
  EXPECT_LT((x.acc_bias_m_s2 - sc.acc_bias_m_s2).norm(), 0.05) << x.acc_bias_m_s2.transpose();
  const FusionStats st = f.stats();
  EXPECT_EQ(st.camera_rejected_gate, 0u);
  EXPECT_EQ(st.reinitialisations, 1u);
}

TEST(EskfFusion, LatencyIsCompensated) {
  // The same stream applied 60 ms late must be about as good as applied on time: the update is
  // made at the exposure and carried forward through the IMU history.
  Scenario sc = realistic();
  sc.camera_latency_s = 0.0;
  EskfFusion on_time(known_setup());
  const Errors e0 = run_and_score(on_time, sc, 8.0);
  sc.camera_latency_s = 0.060;
  EskfFusion late(known_setup());
  const Errors e1 = run_and_score(late, sc, 8.0);
  EXPECT_LT(e1.position_rms_m, 1.5 * e0.position_rms_m + 0.3e-3);
  // Holding the 60 ms old camera pose would be off by |v| · 60 ms ≈ 10 mm.
  EXPECT_LT(e1.position_rms_m, 3e-3);
}

TEST(EskfFusion, EstimatesTheImuTimeOffset) {
  Scenario sc = realistic();
  sc.imu_delay_s = 0.006;
  EskfFusion f(known_setup());
  const Errors e = run_and_score(f, sc, 10.0);
  EXPECT_NEAR(f.horizon_state().time_offset_s, 0.006, 0.0015);
  EXPECT_LT(e.rotation_rms_rad, 0.3 * kDeg);
}

TEST(EskfFusion, EstimatesTheImuTimeOffsetFromPosesGivenAtTheirExposure) {
  // No latency: each pose is given at the IMU sample of its exposure, before the IMU has
  // reached t_e + t_d. The update then sits at the newest sample and must still see t_d
  // (the state extrapolated over the rest of it), or t_d cannot grow and pose() is |ω| t_d off.
  Scenario sc = realistic();
  sc.camera_latency_s = 0.0;
  sc.imu_delay_s = 0.006;
  EskfFusion f(known_setup());
  const Errors e = run_and_score(f, sc, 10.0);
  EXPECT_NEAR(f.horizon_state().time_offset_s, 0.006, 0.0015);
  EXPECT_LT(e.rotation_rms_rad, 0.3 * kDeg);
}

TEST(EskfFusion, RefinesAMisalignedBodyRotation) {
  FusionSetup setup = known_setup();
  const Eigen::Quaterniond truth(test::test_T_I_M().rotation());
  setup.T_I_M.linear() =
      (truth * quaternion_exp({1.5 * kDeg, -1.0 * kDeg, 0.0})).toRotationMatrix();
  EskfFusion f(setup);
  run_and_score(f, realistic(), 10.0);
  EXPECT_LT(rotation_error_rad(f.horizon_state().q_I_M, truth), 0.4 * kDeg);
}

TEST(EskfFusion, BridgesAnOcclusion) {
  Scenario sc = realistic();
  sc.occlusion_start_s = 12.0;
  sc.occlusion_end_s = 13.0;
  EskfFusion f(known_setup());
  double error_at_end = -1.0;
  run_scenario(f, sc, [&](const Step& s) {
    if (std::abs(s.t_s - 12.99) < 0.5e-3) error_at_end = (f.pose().p_W_M - s.p_W_M).norm();
    if (s.t_s > 12.0 && s.t_s < 13.0) {
      EXPECT_TRUE(f.pose().valid);
    }
  });
  ASSERT_GE(error_at_end, 0.0);
  // Dead reckoning with the biases uncalibrated would be off by ½ · 0.25 m/s² · 1 s² = 12 cm.
  EXPECT_LT(error_at_end, 0.02);
  // The uncertainty grows through it.
  EXPECT_GT(f.stats().camera_applied, 500u);
}

TEST(EskfFusion, StaysStillThroughAnOcclusionAtRest) {
  Scenario sc = realistic();
  sc.still = true;
  sc.duration_s = 12.0;
  sc.occlusion_start_s = 6.0;
  sc.occlusion_end_s = 12.0;
  EskfFusion f(known_setup());
  double worst = 0.0;
  run_scenario(f, sc, [&](const Step& s) {
    if (s.t_s > 6.0) worst = std::max(worst, (f.pose().p_W_M - s.p_W_M).norm());
  });
  // The zero-velocity updates hold it: without them the bias residual alone would drift cm.
  EXPECT_LT(worst, 0.005);
}

// Adds a knock (a ±`peak` spike over three samples, as a tap on the table reads) to the
// accelerometer at `at_s`.
class KnockInjector final : public test::ImuTamperer {
 public:
  KnockInjector(EskfFusion& inner, double at_s, double peak_m_s2)
      : ImuTamperer(inner), at_ns_(seconds_to_ns(at_s)), peak_(peak_m_s2) {}

 protected:
  ImuSample tamper(const ImuSample& s) const override {
    ImuSample k = s;
    const int64_t d = s.t_ns - at_ns_;
    if (d >= 0 && d < 3'000'000) k.acc_m_s2.z() += d < 2'000'000 ? peak_ : -peak_;
    return k;
  }

 private:
  int64_t at_ns_;
  double peak_;
};

TEST(EskfFusion, AKnockDuringAnOcclusionAtRestDoesNotSpoilThePosition) {
  Scenario sc = realistic();
  sc.still = true;
  sc.duration_s = 10.0;
  sc.occlusion_start_s = 6.0;
  sc.occlusion_end_s = 10.0;
  EskfFusion eskf(known_setup());
  // +100 m/s² for 2 ms, −100 for 1 ms: integrated as sampled, 0.1 m/s of false velocity (30 cm
  // in the 3 s left) unless the filter stops trusting it.
  KnockInjector f(eskf, 6.5, 100.0);
  double worst = 0.0;
  run_scenario(f, sc, [&](const Step& s) {
    if (s.t_s > 8.0) worst = std::max(worst, (f.pose().p_W_M - s.p_W_M).norm());
  });
  EXPECT_GT(f.stats().knocks, 0u);
  EXPECT_LT(worst, 0.02);
}

TEST(EskfFusion, GatesAFlippedPoseAndReinitialisesAfterPersistentDisagreement) {
  EskfFusion f(known_setup());
  Scenario sc = realistic();
  sc.duration_s = 8.0;
  run_scenario(f, sc, [](const Step&) {});
  const FusedPose before = f.pose();
  const EskfState horizon = f.horizon_state();
  // A planar-ambiguity flip: the right position, the orientation 50° off.
  CameraPose flipped;
  flipped.t_exposure_ns = f.pose().t_ns - 30'000'000;
  flipped.t_arrival_ns = f.pose().t_ns;
  flipped.q_W_M = quaternion_exp({0.0, 50.0 * kDeg, 0.0}) * before.q_W_M;
  flipped.p_W_M = before.p_W_M;
  EXPECT_FALSE(f.add_camera(flipped));
  EXPECT_EQ(f.stats().camera_rejected_gate, 1u);
  EXPECT_LT(rotation_error_rad(f.pose().q_W_M, before.q_W_M), 1e-9);
  EXPECT_EQ(f.horizon_state().gyro_bias_rad_s, horizon.gyro_bias_rad_s);

  // The same wrong pose, again and again (the estimate is what is wrong): re-initialised.
  const uint64_t reinit_before = f.stats().reinitialisations;
  ImuSample s;
  s.t_ns = f.pose().t_ns;
  s.acc_m_s2 = {0, 0, 9.80665};
  for (int k = 0; k < f.params().reinit_after_rejections + 1; ++k) {
    s.t_ns += 33'000'000;
    f.add_imu(s);
    flipped.t_exposure_ns = s.t_ns - 1'000'000;
    flipped.t_arrival_ns = s.t_ns;
    f.add_camera(flipped);
  }
  EXPECT_EQ(f.stats().reinitialisations, reinit_before + 1);
  EXPECT_LT(rotation_error_rad(f.pose().q_W_M, flipped.q_W_M), 2.0 * kDeg);
}

TEST(EskfFusion, ReanchorsThePositionWhenOnlyThePositionDisagrees) {
  EskfFusion f(known_setup());
  Scenario sc = realistic();
  sc.duration_s = 8.0;
  run_scenario(f, sc, [](const Step&) {});
  // As after a knock the accelerometer clipped: the camera is 8 cm from the inertial estimate,
  // in the same orientation.
  const FusedPose before = f.pose();
  CameraPose moved;
  moved.t_exposure_ns = before.t_ns - 10'000'000;
  moved.t_arrival_ns = before.t_ns;
  moved.q_W_M = before.q_W_M;
  moved.p_W_M = before.p_W_M + Eigen::Vector3d(0.08, 0.0, 0.0);
  EXPECT_TRUE(f.add_camera(moved));
  EXPECT_EQ(f.stats().camera_position_resets, 1u);
  EXPECT_LT((f.pose().p_W_M - moved.p_W_M).norm(), 0.02);
}

// Two filters fed the same good stream; one also gets a bad input. Their states must agree.
void expect_same_state(const EskfFusion& a, const EskfFusion& b) {
  const EskfState& x = a.horizon_state();
  const EskfState& y = b.horizon_state();
  EXPECT_EQ(x.t_ns, y.t_ns);
  EXPECT_EQ(x.p_W_I, y.p_W_I);
  EXPECT_EQ(x.v_W_I, y.v_W_I);
  EXPECT_EQ(x.q_W_I.coeffs(), y.q_W_I.coeffs());
  EXPECT_EQ(x.acc_bias_m_s2, y.acc_bias_m_s2);
  EXPECT_EQ(a.horizon_covariance(), b.horizon_covariance());
  EXPECT_EQ(a.pose().p_W_M, b.pose().p_W_M);
}

class EskfRejects : public ::testing::Test {
 protected:
  void SetUp() override {
    Scenario sc = realistic();
    sc.duration_s = 3.0;
    run_scenario(good_, sc, [&](const Step&) {});
    run_scenario(twin_, sc, [&](const Step&) {});
    last_t_ns_ = good_.pose().t_ns;
  }
  EskfFusion good_{known_setup()};
  EskfFusion twin_{known_setup()};
  int64_t last_t_ns_ = 0;
};

TEST_F(EskfRejects, NanImuSample) {
  ImuSample s;
  s.t_ns = last_t_ns_ + 1'000'000;
  s.acc_m_s2 = {NAN, 0, 9.8};
  EXPECT_FALSE(twin_.add_imu(s));
  EXPECT_EQ(twin_.stats().imu_rejected, 1u);
  expect_same_state(good_, twin_);
}

TEST_F(EskfRejects, DuplicateAndBackwardTimestamps) {
  ImuSample s;
  s.acc_m_s2 = {0, 0, 9.8};
  s.t_ns = last_t_ns_;
  EXPECT_FALSE(twin_.add_imu(s));
  s.t_ns = last_t_ns_ - 5'000'000;
  EXPECT_FALSE(twin_.add_imu(s));
  EXPECT_EQ(twin_.stats().imu_rejected, 2u);
  expect_same_state(good_, twin_);
}

TEST_F(EskfRejects, BadCameraPoses) {
  CameraPose c;
  c.t_exposure_ns = last_t_ns_ - 20'000'000;
  c.t_arrival_ns = last_t_ns_;
  c.q_W_M = good_.pose().q_W_M;
  c.p_W_M = {NAN, 0, 0};
  EXPECT_FALSE(twin_.add_camera(c));
  c.p_W_M = good_.pose().p_W_M;
  c.q_W_M.coeffs() *= 1.5;  // not a unit quaternion
  EXPECT_FALSE(twin_.add_camera(c));
  c.q_W_M = good_.pose().q_W_M;
  c.has_covariance = true;
  c.covariance = -Matrix6d::Identity();  // not positive definite
  EXPECT_FALSE(twin_.add_camera(c));
  EXPECT_EQ(twin_.stats().camera_rejected_invalid, 3u);
  expect_same_state(good_, twin_);
}

TEST_F(EskfRejects, CameraPoseFromTheFutureOrOlderThanTheHistory) {
  CameraPose c;
  c.q_W_M = good_.pose().q_W_M;
  c.p_W_M = good_.pose().p_W_M;
  c.t_exposure_ns = last_t_ns_ + 50'000'000;
  c.t_arrival_ns = last_t_ns_;
  EXPECT_FALSE(twin_.add_camera(c));
  EXPECT_EQ(twin_.stats().camera_rejected_future, 1u);
  c.t_exposure_ns = last_t_ns_ - 2 * kNsPerSecond;  // before the horizon
  EXPECT_FALSE(twin_.add_camera(c));
  EXPECT_EQ(twin_.stats().camera_rejected_old, 1u);
  expect_same_state(good_, twin_);
}

TEST(EskfFusion, ClockJumpRestartsAndWaitsForTheCamera) {
  EskfFusion f(known_setup());
  Scenario sc = realistic();
  sc.duration_s = 3.0;
  run_scenario(f, sc, [](const Step&) {});
  ASSERT_TRUE(f.pose().valid);
  ImuSample s;
  s.t_ns = f.pose().t_ns + 5 * kNsPerSecond;  // the host slept
  s.acc_m_s2 = {0, 0, 9.80665};
  EXPECT_TRUE(f.add_imu(s));
  EXPECT_EQ(f.stats().clock_jumps, 1u);
  EXPECT_FALSE(f.pose().valid);
  s.t_ns += 1'000'000;
  f.add_imu(s);
  CameraPose c;
  c.t_exposure_ns = s.t_ns - 500'000;
  c.t_arrival_ns = s.t_ns;
  c.p_W_M = {0.1, 0.5, 0.2};
  EXPECT_TRUE(f.add_camera(c));
  EXPECT_TRUE(f.pose().valid);
  EXPECT_LT((f.pose().p_W_M - c.p_W_M).norm(), 1e-3);
}

TEST(EskfFusion, PredictExtrapolates) {
  EskfFusion f(known_setup());
  Scenario sc;
  sc.duration_s = 4.0;
  run_scenario(f, sc, [](const Step&) {});
  const FusedPose now = f.pose();
  const int64_t ahead_ns = now.t_ns + 10'000'000;
  const FusedPose ahead = f.predict(ahead_ns);
  const test::Truth tr = test::trajectory(ns_to_seconds(ahead_ns), false);
  const Eigen::Isometry3d T_I_M = test::test_T_I_M();
  const Eigen::Vector3d p_truth = tr.p_W_I + tr.q_W_I * T_I_M.translation();
  const Eigen::Quaterniond q_truth = tr.q_W_I * Eigen::Quaterniond(T_I_M.rotation());
  EXPECT_EQ(ahead.t_ns, ahead_ns);
  // Constant velocity over 10 ms: off by ½ a t² (≤ 0.1 mm) only.
  EXPECT_LT((ahead.p_W_M - p_truth).norm(), 0.3e-3);
  EXPECT_LT(rotation_error_rad(ahead.q_W_M, q_truth), 0.05 * kDeg);
}

TEST(PoseFusionFactory, BuildsBothModesAndNamesAnUnknownOne) {
  EXPECT_EQ(make_pose_fusion("eskf")->name(), "eskf");
  EXPECT_EQ(make_pose_fusion("seed")->name(), "seed");
  try {
    make_pose_fusion("kalman");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kalman"), std::string::npos);
  }
}

}  // namespace
}  // namespace cubexr::fusion

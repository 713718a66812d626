#include "core/fusion/seed_fusion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "tests/fusion/fusion_scenario.hpp"
#include "tests/support/angles.hpp"

namespace cubexr::fusion {
namespace {

using test::rotation_error_rad;
using test::run_scenario;
using test::Scenario;
using test::Step;

using cubexr::test::kDeg;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

FusionSetup setup_for(const Scenario& sc) {
  FusionSetup setup;
  setup.T_I_M = sc.T_I_M;
  return setup;
}

struct Errors {
  double max_position_m = 0.0;
  double max_rotation_rad = 0.0;
  double max_velocity_m_s = 0.0;
  double max_angular_velocity_rad_s = 0.0;
  int samples = 0;
};

void accumulate(Errors& e, const FusedPose& fused, const Step& step,
                const Eigen::Isometry3d& T_I_M) {
  e.max_position_m = std::max(e.max_position_m, (fused.p_W_M - step.p_W_M).norm());
  e.max_rotation_rad = std::max(e.max_rotation_rad, rotation_error_rad(fused.q_W_M, step.q_W_M));
  e.max_velocity_m_s = std::max(e.max_velocity_m_s, (fused.v_W_M - step.v_W_M).norm());
  const Eigen::Vector3d w_M = Eigen::Quaterniond(T_I_M.rotation()).conjugate() * step.truth.w_I;
  e.max_angular_velocity_rad_s =
      std::max(e.max_angular_velocity_rad_s, (fused.w_M_rad_s - w_M).norm());
  ++e.samples;
}

void expect_same_pose(const FusedPose& a, const FusedPose& b) {
  EXPECT_EQ(a.t_ns, b.t_ns);
  EXPECT_EQ(a.valid, b.valid);
  EXPECT_EQ(a.q_W_M.coeffs(), b.q_W_M.coeffs());
  EXPECT_EQ(a.p_W_M, b.p_W_M);
  EXPECT_EQ(a.v_W_M, b.v_W_M);
  EXPECT_EQ(a.w_M_rad_s, b.w_M_rad_s);
  EXPECT_EQ(a.position_sigma_m, b.position_sigma_m);
  EXPECT_EQ(a.orientation_sigma_rad, b.orientation_sigma_rad);
  EXPECT_EQ(a.last_camera_exposure_ns, b.last_camera_exposure_ns);
}

ImuSample rest_sample(int64_t t_ns) {
  ImuSample s;
  s.t_ns = t_ns;
  s.acc_m_s2 = Eigen::Vector3d(0.0, 0.0, imu::kStandardGravity_m_s2);
  return s;
}

CameraPose camera_at(int64_t t_ns, const Eigen::Vector3d& p = Eigen::Vector3d(0.1, 0.2, 0.3)) {
  CameraPose c;
  c.t_exposure_ns = t_ns;
  c.t_arrival_ns = t_ns;
  c.p_W_M = p;
  return c;
}

// --- Basics -----------------------------------------------------------------------------------

TEST(SeedFusion, NameAndParameterValidation) {
  SeedFusion fusion(FusionSetup{});
  EXPECT_EQ(fusion.name(), "seed");
  auto with = [](auto change) {
    SeedFusion::Params p;
    change(p);
    return p;
  };
  EXPECT_THROW(SeedFusion({}, with([](auto& p) { p.max_imu_gap_s = 0.0; })), std::invalid_argument);
  EXPECT_THROW(SeedFusion({}, with([](auto& p) { p.max_imu_gap_s = kNan; })),
               std::invalid_argument);
  EXPECT_THROW(SeedFusion({}, with([](auto& p) { p.rest_threshold_m = -1.0; })),
               std::invalid_argument);
  EXPECT_THROW(SeedFusion({}, with([](auto& p) { p.bias_buffer_frames = 0; })),
               std::invalid_argument);
  EXPECT_THROW(SeedFusion({}, with([](auto& p) { p.max_frame_interval_s = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(SeedFusion({}, with([](auto& p) { p.unpaired_velocity_sigma_m_s = -0.1; })),
               std::invalid_argument);
  EXPECT_THROW(SeedFusion({}, with([](auto& p) { p.mahony.max_dt_s = 0.1; })),
               std::invalid_argument);
  FusionSetup bad;
  bad.T_I_M.translation().x() = kInf;
  EXPECT_THROW(SeedFusion{bad}, std::invalid_argument);
}

TEST(SeedFusion, InvalidUntilTheFirstCameraPose) {
  SeedFusion fusion(FusionSetup{});
  EXPECT_FALSE(fusion.pose().valid);
  EXPECT_EQ(fusion.pose().last_camera_exposure_ns, INT64_MIN);
  for (int k = 0; k <= 100; ++k) EXPECT_TRUE(fusion.add_imu(rest_sample(k * 1'000'000)));
  EXPECT_FALSE(fusion.pose().valid);
  EXPECT_FALSE(fusion.predict(200'000'000).valid);
  ASSERT_TRUE(fusion.add_camera(camera_at(100'000'000)));
  const FusedPose p = fusion.pose();
  EXPECT_TRUE(p.valid);
  EXPECT_EQ(p.t_ns, 100'000'000);
  EXPECT_EQ(p.last_camera_exposure_ns, 100'000'000);
  EXPECT_TRUE(p.p_W_M.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  EXPECT_LT(rotation_error_rad(p.q_W_M, Eigen::Quaterniond::Identity()), 1e-9);
  EXPECT_TRUE(p.v_W_M.isZero());
  EXPECT_EQ(fusion.stats().reinitialisations, 1u);
  EXPECT_EQ(fusion.stats().camera_applied, 1u);
  EXPECT_EQ(fusion.stats().imu_samples, 101u);
}

// --- Accuracy ---------------------------------------------------------------------------------

// Noise-free sensors, a 30 Hz camera without noise: between frames the pose follows the IMU.
// The position error is dominated by the camera-difference velocity, the mean over the last
// frame interval (a·δt/2 ≈ 1 m/s² · 17 ms ≈ 0.017 m/s, × 33 ms ≈ 0.6 mm).
TEST(SeedFusion, TracksTheTrajectoryBetweenFrames) {
  Scenario sc;
  sc.duration_s = 6.0;
  SeedFusion fusion(setup_for(sc));
  Errors e;
  run_scenario(fusion, sc, [&](const Step& step) {
    const FusedPose p = fusion.pose();
    if (step.t_s < 0.5) return;  // let two frames pass (velocity from the second on)
    ASSERT_TRUE(p.valid);
    accumulate(e, p, step, sc.T_I_M);
  });
  std::cout << "between frames: position " << e.max_position_m * 1e3 << " mm, rotation "
            << e.max_rotation_rad / kDeg << " deg, velocity " << e.max_velocity_m_s << " m/s, rate "
            << e.max_angular_velocity_rad_s << " rad/s\n";
  EXPECT_GT(e.samples, 5000);
  EXPECT_LT(e.max_position_m, 0.002);
  EXPECT_LT(e.max_rotation_rad, 0.5 * kDeg);
  EXPECT_LT(e.max_velocity_m_s, 0.05);
  // The gyroscope is exact; only the Mahony integral term (ki) shifts the rate.
  EXPECT_LT(e.max_angular_velocity_rad_s, 0.01);
  EXPECT_EQ(fusion.stats().camera_applied, fusion.stats().camera_poses);
  EXPECT_EQ(fusion.stats().imu_rejected, 0u);
}

// Realistic MPU-9250-like noise at 1 kHz and a noisy camera (1 mm, 0.3°): the seed's velocity
// from camera differences carries the camera noise (√2·1 mm / 33 ms ≈ 0.04 m/s).
TEST(SeedFusion, TracksWithNoisySensors) {
  Scenario sc;
  sc.duration_s = 6.0;
  sc.acc_noise_m_s2 = 0.06;
  sc.gyr_noise_rad_s = 0.004;
  sc.camera_position_noise_m = 0.001;
  sc.camera_rotation_noise_rad = 0.3 * kDeg;
  SeedFusion fusion(setup_for(sc));
  Errors e;
  double sum_sq_position = 0.0;
  run_scenario(fusion, sc, [&](const Step& step) {
    if (step.t_s < 0.5) return;
    const FusedPose p = fusion.pose();
    ASSERT_TRUE(p.valid);
    accumulate(e, p, step, sc.T_I_M);
    sum_sq_position += (p.p_W_M - step.p_W_M).squaredNorm();
  });
  const double rms_position_m = std::sqrt(sum_sq_position / e.samples);
  std::cout << "noisy: position rms " << rms_position_m * 1e3 << " mm, max "
            << e.max_position_m * 1e3 << " mm, rotation max " << e.max_rotation_rad / kDeg
            << " deg\n";
  EXPECT_LT(rms_position_m, 0.004);
  EXPECT_LT(e.max_position_m, 0.012);
  EXPECT_LT(e.max_rotation_rad, 2.0 * kDeg);
}

// An occlusion of 0.3 s during motion: inertial updates carry the pose; the error stays bounded
// and the first visual update afterwards brings it back.
TEST(SeedFusion, BoundedErrorThroughA300msOcclusion) {
  Scenario sc;
  sc.duration_s = 4.0;
  sc.occlusion_start_s = 2.0;
  sc.occlusion_end_s = 2.3;
  SeedFusion fusion(setup_for(sc));
  Errors during;
  Errors after;
  int frames_after = 0;
  double sigma_at_end = 0.0;
  run_scenario(fusion, sc, [&](const Step& step) {
    const FusedPose p = fusion.pose();
    if (step.t_s >= sc.occlusion_start_s && step.t_s < sc.occlusion_end_s) {
      accumulate(during, p, step, sc.T_I_M);
      sigma_at_end = p.position_sigma_m;
    }
    if (step.t_s >= sc.occlusion_end_s && step.camera_applied) ++frames_after;
    // From the second frame after the gap the camera-difference velocity is valid again.
    if (frames_after >= 2) accumulate(after, p, step, sc.T_I_M);
  });
  std::cout << "occlusion 0.3 s: position " << during.max_position_m * 1e3 << " mm, rotation "
            << during.max_rotation_rad / kDeg << " deg (sigma model " << sigma_at_end * 1e3
            << " mm); after: " << after.max_position_m * 1e3 << " mm\n";
  EXPECT_GT(during.samples, 290);
  EXPECT_LT(during.max_position_m, 0.010);
  EXPECT_LT(during.max_rotation_rad, 1.5 * kDeg);
  EXPECT_LT(after.max_position_m, 0.002);
  // The sigma model grew over the gap and covers the error.
  EXPECT_GT(sigma_at_end, during.max_position_m);
}

// The same occlusion with the noisy sensors of TracksWithNoisySensors, over several noise seeds:
// the velocity taken from two noisy camera positions (≈ 0.04 m/s) now dominates the drift.
TEST(SeedFusion, BoundedErrorThroughA300msOcclusionWithNoise) {
  double worst_m = 0.0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    Scenario sc;
    sc.duration_s = 2.4;
    sc.occlusion_start_s = 2.0;
    sc.occlusion_end_s = 2.3;
    sc.acc_noise_m_s2 = 0.06;
    sc.gyr_noise_rad_s = 0.004;
    sc.camera_position_noise_m = 0.001;
    sc.camera_rotation_noise_rad = 0.3 * kDeg;
    sc.seed = seed;
    SeedFusion fusion(setup_for(sc));
    Errors during;
    run_scenario(fusion, sc, [&](const Step& step) {
      if (step.t_s >= sc.occlusion_start_s && step.t_s < sc.occlusion_end_s) {
        accumulate(during, fusion.pose(), step, sc.T_I_M);
      }
    });
    std::cout << "noisy occlusion seed " << seed << ": " << during.max_position_m * 1e3 << " mm\n";
    worst_m = std::max(worst_m, during.max_position_m);
  }
  std::cout << "noisy occlusion 0.3 s: worst of 8 " << worst_m * 1e3 << " mm\n";
  EXPECT_LT(worst_m, 0.060);
}

// No latency model (as in the seed): a pose arriving 40 ms after its exposure replaces the state
// at arrival, so the position lags by about v·latency (peak v ≈ 0.4 m/s → ≈ 16 mm) — the
// limitation the ESKF removes. The error is bounded by that lag, and much larger than without it.
TEST(SeedFusion, CameraLatencyIsNotModelled) {
  auto max_error_m = [](double latency_s) {
    Scenario sc;
    sc.duration_s = 5.0;
    sc.camera_latency_s = latency_s;
    SeedFusion fusion(setup_for(sc));
    Errors e;
    run_scenario(fusion, sc, [&](const Step& step) {
      if (step.t_s >= 0.5) accumulate(e, fusion.pose(), step, sc.T_I_M);
    });
    return e.max_position_m;
  };
  const double no_latency_m = max_error_m(0.0);
  const double latency_m = max_error_m(0.040);
  std::cout << "40 ms latency: max position error " << latency_m * 1e3 << " mm (without "
            << no_latency_m * 1e3 << " mm)\n";
  EXPECT_GT(latency_m, 5.0 * no_latency_m);
  EXPECT_LT(latency_m, 0.030);
}

// --- Accelerometer bias (Fig. 2.14) ------------------------------------------------------------

TEST(SeedFusion, RecoversAnInjectedAccelerometerBiasAtRest) {
  Scenario sc;
  sc.still = true;
  sc.duration_s = 2.5;  // 30 still frames fill the buffer after ~1 s
  sc.acc_bias_m_s2 = Eigen::Vector3d(0.08, -0.12, 0.15);
  sc.acc_noise_m_s2 = 0.06;
  sc.camera_position_noise_m = 0.0001;  // well below the 1 mm rest threshold
  SeedFusion fusion(setup_for(sc));
  run_scenario(fusion, sc, [](const Step&) {});
  const Eigen::Vector3d error = fusion.accel_bias_m_s2() - sc.acc_bias_m_s2;
  std::cout << "bias error " << error.transpose() << " m/s2\n";
  EXPECT_LT(error.norm(), 0.01);
}

TEST(SeedFusion, NoBiasUpdateWhileMoving) {
  Scenario sc;
  sc.duration_s = 3.0;
  sc.acc_bias_m_s2 = Eigen::Vector3d(0.08, -0.12, 0.15);
  SeedFusion fusion(setup_for(sc));
  run_scenario(fusion, sc, [](const Step&) {});
  EXPECT_TRUE(fusion.accel_bias_m_s2().isZero());
  EXPECT_EQ(fusion.bias_buffer_size(), 0u);
}

// The learned bias matters once the camera is gone: at rest with a biased accelerometer, a
// 0.3 s occlusion drifts ½·|b|·t² ≈ 9 mm without the bias estimate and far less with it.
TEST(SeedFusion, LearnedBiasReducesDriftDuringOcclusion) {
  auto drift_after_occlusion = [](double rest_before_s) {
    Scenario sc;
    sc.still = true;
    sc.acc_bias_m_s2 = Eigen::Vector3d(0.08, -0.12, 0.15);
    sc.occlusion_start_s = rest_before_s;
    sc.occlusion_end_s = rest_before_s + 0.3;
    sc.duration_s = sc.occlusion_end_s - 0.001;
    SeedFusion fusion(setup_for(sc));
    double drift = 0.0;
    run_scenario(fusion, sc, [&](const Step& step) {
      if (step.t_s >= sc.occlusion_start_s) {
        drift = std::max(drift, (fusion.pose().p_W_M - step.p_W_M).norm());
      }
    });
    return drift;
  };
  const double drift_unlearned = drift_after_occlusion(0.5);  // buffer not full yet
  const double drift_learned = drift_after_occlusion(1.6);
  std::cout << "rest occlusion drift: without bias " << drift_unlearned * 1e3 << " mm, with "
            << drift_learned * 1e3 << " mm\n";
  EXPECT_GT(drift_unlearned, 0.006);
  EXPECT_LT(drift_learned, 0.001);
}

// --- Robustness -------------------------------------------------------------------------------

// Two fusions get the same good inputs; one also gets every kind of bad input in between. The
// bad ones are counted and change nothing: the poses stay bit-identical.
TEST(SeedFusion, RejectsBadInputsWithoutTouchingTheState) {
  Scenario sc;
  sc.duration_s = 1.0;
  SeedFusion clean(setup_for(sc));
  SeedFusion dirty(setup_for(sc));
  // Record the good stream once, then replay it to both.
  std::vector<ImuSample> imu;
  std::vector<std::pair<size_t, CameraPose>> cams;  // after imu[index]
  {
    struct Recorder final : PoseFusion {
      std::vector<ImuSample>* imu;
      std::vector<std::pair<size_t, CameraPose>>* cams;
      std::string_view name() const override { return "rec"; }
      bool add_imu(const ImuSample& s) override {
        imu->push_back(s);
        return true;
      }
      bool add_camera(const CameraPose& c) override {
        cams->emplace_back(imu->size() - 1, c);
        return true;
      }
      FusedPose pose() const override { return {}; }
      FusedPose predict(int64_t) const override { return {}; }
      FusionStats stats() const override { return {}; }
      void reset() override {}
    } recorder;
    recorder.imu = &imu;
    recorder.cams = &cams;
    run_scenario(recorder, sc, [](const Step&) {});
  }
  size_t next_cam = 0;
  int injected_imu = 0;
  FusionStats expected_extra;
  for (size_t k = 0; k < imu.size(); ++k) {
    clean.add_imu(imu[k]);
    dirty.add_imu(imu[k]);
    while (next_cam < cams.size() && cams[next_cam].first == k) {
      clean.add_camera(cams[next_cam].second);
      dirty.add_camera(cams[next_cam].second);
      ++next_cam;
    }
    if (k % 50 != 25 || !clean.pose().valid) continue;
    const FusedPose before = dirty.pose();
    const FusionStats stats_before = dirty.stats();
    // IMU: NaN, inf (gyro, acc, mag), a repeated and an older timestamp.
    ImuSample bad = imu[k];
    bad.t_ns += 500'000;
    bad.gyr_rad_s.x() = kNan;
    EXPECT_FALSE(dirty.add_imu(bad));
    bad = imu[k];
    bad.t_ns += 500'000;
    bad.acc_m_s2.z() = kInf;
    EXPECT_FALSE(dirty.add_imu(bad));
    bad = imu[k];
    bad.t_ns += 500'000;
    bad.has_mag = true;
    bad.mag_uT.y() = kNan;
    EXPECT_FALSE(dirty.add_imu(bad));
    EXPECT_FALSE(dirty.add_imu(imu[k]));      // same time
    EXPECT_FALSE(dirty.add_imu(imu[k - 1]));  // older
    injected_imu += 5;
    // Camera: NaN position, inf quaternion, non-unit quaternion, bad covariances.
    CameraPose c = camera_at(imu[k].t_ns);
    c.p_W_M.y() = kNan;
    EXPECT_FALSE(dirty.add_camera(c));
    c = camera_at(imu[k].t_ns);
    c.q_W_M.coeffs().w() = kInf;
    EXPECT_FALSE(dirty.add_camera(c));
    c = camera_at(imu[k].t_ns);
    c.q_W_M.coeffs() *= 1.1;
    EXPECT_FALSE(dirty.add_camera(c));
    c = camera_at(imu[k].t_ns);
    c.has_covariance = true;
    c.covariance(2, 2) = -1.0;
    EXPECT_FALSE(dirty.add_camera(c));
    c.covariance = Matrix6d::Identity();
    c.covariance(0, 1) = 0.5;  // not symmetric
    EXPECT_FALSE(dirty.add_camera(c));
    c.covariance = Matrix6d::Identity();
    c.covariance(4, 4) = kNan;
    EXPECT_FALSE(dirty.add_camera(c));
    // Camera: exposed after the newest IMU sample; exposed at/before the previous applied frame.
    EXPECT_FALSE(dirty.add_camera(camera_at(imu[k].t_ns + 1)));
    EXPECT_FALSE(dirty.add_camera(camera_at(before.last_camera_exposure_ns)));
    EXPECT_FALSE(dirty.add_camera(camera_at(before.last_camera_exposure_ns - 1'000'000)));
    const FusionStats s = dirty.stats();
    EXPECT_EQ(s.imu_rejected - stats_before.imu_rejected, 5u);
    EXPECT_EQ(s.imu_samples - stats_before.imu_samples, 5u);
    EXPECT_EQ(s.camera_rejected_invalid - stats_before.camera_rejected_invalid, 6u);
    EXPECT_EQ(s.camera_rejected_future - stats_before.camera_rejected_future, 1u);
    EXPECT_EQ(s.camera_rejected_old - stats_before.camera_rejected_old, 2u);
    EXPECT_EQ(s.camera_applied, stats_before.camera_applied);
    EXPECT_EQ(s.camera_rejected_gate, 0u);
    expect_same_pose(dirty.pose(), before);
  }
  ASSERT_GT(injected_imu, 50);
  expect_same_pose(dirty.pose(), clean.pose());
  EXPECT_EQ(dirty.stats().camera_applied, clean.stats().camera_applied);
  EXPECT_EQ(dirty.stats().imu_samples - clean.stats().imu_samples,
            static_cast<uint64_t>(injected_imu));
}

TEST(SeedFusion, CameraBeforeAnyImuIsFuture) {
  SeedFusion fusion(FusionSetup{});
  EXPECT_FALSE(fusion.add_camera(camera_at(0)));
  EXPECT_EQ(fusion.stats().camera_rejected_future, 1u);
  EXPECT_FALSE(fusion.pose().valid);
}

TEST(SeedFusion, ClockJumpRestartsAndWaitsForTheCamera) {
  SeedFusion fusion(FusionSetup{});
  int64_t t = 0;
  for (int k = 0; k < 100; ++k, t += 1'000'000) fusion.add_imu(rest_sample(t));
  ASSERT_TRUE(fusion.add_camera(camera_at(t - 1'000'000)));
  ASSERT_TRUE(fusion.pose().valid);
  const int64_t before_jump_ns = t - 1'000'000;

  // A gap of exactly max_imu_gap_s is not a jump.
  t = before_jump_ns + 500'000'000;
  EXPECT_TRUE(fusion.add_imu(rest_sample(t)));
  EXPECT_EQ(fusion.stats().clock_jumps, 0u);
  EXPECT_TRUE(fusion.pose().valid);

  // Above it: restart.
  t += 500'000'001;
  EXPECT_TRUE(fusion.add_imu(rest_sample(t)));
  EXPECT_EQ(fusion.stats().clock_jumps, 1u);
  FusedPose p = fusion.pose();
  EXPECT_FALSE(p.valid);
  EXPECT_EQ(p.t_ns, t);
  EXPECT_EQ(p.last_camera_exposure_ns, INT64_MIN);
  const int64_t run_start_ns = t;
  for (int k = 0; k < 20; ++k) {
    t += 1'000'000;
    fusion.add_imu(rest_sample(t));
  }
  // A frame exposed before the new run is old; one inside it initialises again.
  EXPECT_FALSE(fusion.add_camera(camera_at(run_start_ns - 1'000'000)));
  EXPECT_EQ(fusion.stats().camera_rejected_old, 1u);
  EXPECT_FALSE(fusion.pose().valid);
  ASSERT_TRUE(fusion.add_camera(camera_at(t, Eigen::Vector3d(1.0, 2.0, 3.0))));
  p = fusion.pose();
  EXPECT_TRUE(p.valid);
  EXPECT_TRUE(p.p_W_M.isApprox(Eigen::Vector3d(1.0, 2.0, 3.0)));
  EXPECT_EQ(fusion.stats().reinitialisations, 2u);
}

TEST(SeedFusion, ClockJumpBackwardsIsRejectedNotRestarted) {
  SeedFusion fusion(FusionSetup{});
  fusion.add_imu(rest_sample(1'000'000'000));
  EXPECT_FALSE(fusion.add_imu(rest_sample(10'000'000)));
  EXPECT_EQ(fusion.stats().imu_rejected, 1u);
  EXPECT_EQ(fusion.stats().clock_jumps, 0u);
}

// --- Output -----------------------------------------------------------------------------------

TEST(SeedFusion, PredictExtrapolatesWithConstantRates) {
  Scenario sc;
  sc.duration_s = 1.0;
  SeedFusion fusion(setup_for(sc));
  run_scenario(fusion, sc, [](const Step&) {});
  const FusedPose now = fusion.pose();
  ASSERT_TRUE(now.valid);
  const FusedPose same = fusion.predict(now.t_ns);
  EXPECT_EQ(same.p_W_M, now.p_W_M);
  EXPECT_LT(rotation_error_rad(same.q_W_M, now.q_W_M), 1e-12);
  EXPECT_EQ(same.position_sigma_m, now.position_sigma_m);
  const double dt = 0.02;
  const FusedPose later = fusion.predict(now.t_ns + 20'000'000);
  EXPECT_TRUE(later.valid);
  EXPECT_EQ(later.t_ns, now.t_ns + 20'000'000);
  EXPECT_TRUE(later.p_W_M.isApprox(now.p_W_M + now.v_W_M * dt, 1e-12));
  const Eigen::Quaterniond expected =
      now.q_W_M *
      Eigen::Quaterniond(Eigen::AngleAxisd(now.w_M_rad_s.norm() * dt, now.w_M_rad_s.normalized()));
  EXPECT_LT(rotation_error_rad(later.q_W_M, expected), 1e-12);
  EXPECT_GT(later.position_sigma_m, now.position_sigma_m);
  EXPECT_GT(later.orientation_sigma_rad, now.orientation_sigma_rad);
  // Against the truth 20 ms ahead: the extrapolation is good to a few millimetres.
  const test::Truth truth = test::trajectory(1.02, false);
  const Eigen::Vector3d p_true = truth.p_W_I + truth.q_W_I * sc.T_I_M.translation();
  EXPECT_LT((later.p_W_M - p_true).norm(), 0.003);
}

TEST(SeedFusion, SigmaSummaryFollowsTheGrowthModel) {
  SeedFusion::Params params;
  SeedFusion fusion(FusionSetup{}, params);
  int64_t t = 0;
  for (int k = 0; k <= 10; ++k, t += 1'000'000) fusion.add_imu(rest_sample(t));
  ASSERT_TRUE(fusion.add_camera(camera_at(10'000'000)));
  FusedPose p = fusion.pose();
  EXPECT_DOUBLE_EQ(p.position_sigma_m, params.camera_position_sigma_m);
  EXPECT_DOUBLE_EQ(p.orientation_sigma_rad, params.camera_orientation_sigma_rad);
  for (int k = 0; k < 200; ++k, t += 1'000'000) fusion.add_imu(rest_sample(t));
  p = fusion.pose();
  const double tau = ns_to_seconds(p.t_ns - 10'000'000);
  // The first frame has no pair: the unpaired velocity sigma.
  EXPECT_NEAR(p.position_sigma_m,
              params.camera_position_sigma_m + params.unpaired_velocity_sigma_m_s * tau +
                  0.5 * params.acceleration_error_m_s2 * tau * tau,
              1e-12);
  EXPECT_NEAR(p.orientation_sigma_rad,
              params.camera_orientation_sigma_rad + params.gyro_drift_rad_s * tau, 1e-12);
  // A camera covariance replaces the configured camera sigmas (largest axis).
  CameraPose c = camera_at(p.t_ns);
  c.has_covariance = true;
  c.covariance = Matrix6d::Identity() * 1e-6;
  c.covariance(1, 1) = 4e-4;  // 0.02 rad
  c.covariance(5, 5) = 9e-6;  // 3 mm
  ASSERT_TRUE(fusion.add_camera(c));
  p = fusion.pose();
  EXPECT_NEAR(p.orientation_sigma_rad, 0.02, 1e-9);
  EXPECT_NEAR(p.position_sigma_m, 0.003, 1e-9);
  // A consecutive frame 25 ms later: σ_v = √2·σ_p,cam/δt from the pair.
  const int64_t pair_ns = p.t_ns + 25'000'000;
  for (; t <= pair_ns; t += 1'000'000) fusion.add_imu(rest_sample(t));
  ASSERT_TRUE(fusion.add_camera(camera_at(pair_ns)));
  for (int k = 0; k < 100; ++k, t += 1'000'000) fusion.add_imu(rest_sample(t));
  p = fusion.pose();
  const double tau2 = ns_to_seconds(p.t_ns - pair_ns);
  const double sigma_v = std::sqrt(2.0) * params.camera_position_sigma_m / 0.025;
  EXPECT_NEAR(p.position_sigma_m,
              params.camera_position_sigma_m + sigma_v * tau2 +
                  0.5 * params.acceleration_error_m_s2 * tau2 * tau2,
              1e-12);
}

TEST(SeedFusion, ResetForgetsEverything) {
  Scenario sc;
  sc.duration_s = 0.5;
  SeedFusion fusion(setup_for(sc));
  run_scenario(fusion, sc, [](const Step&) {});
  ASSERT_TRUE(fusion.pose().valid);
  fusion.reset();
  EXPECT_FALSE(fusion.pose().valid);
  const FusionStats s = fusion.stats();
  EXPECT_EQ(s.imu_samples, 0u);
  EXPECT_EQ(s.camera_poses, 0u);
  EXPECT_EQ(s.reinitialisations, 0u);
  // Starts again from scratch: a time before the old stream is fine now.
  EXPECT_TRUE(fusion.add_imu(rest_sample(0)));
}

}  // namespace
}  // namespace cubexr::fusion

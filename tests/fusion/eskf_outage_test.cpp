// The ESKF through long outages and returns (issue 14, eskf_fusion.hpp "Outages and returns"):
// a returning camera re-anchors within 0.5 s, also after the state ran away; the position never
// runs beyond a bound in a 30 s outage; position_valid follows the error bound; a BROAD trial
// with a motion-correlated camera stays on track.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/fusion/camera_stream_sim.hpp"
#include "core/fusion/eskf_fusion.hpp"
#include "core/fusion/fusion_metrics.hpp"
#include "core/fusion/offline_fusion.hpp"
#include "core/imu/imu_csv.hpp"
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

// The realistic sensors of eskf_test.cpp, the camera gone over [from_s, to_s).
Scenario outage(double duration_s, double from_s, double to_s) {
  Scenario sc;
  sc.duration_s = duration_s;
  sc.acc_bias_m_s2 = {0.15, -0.1, 0.2};
  sc.gyr_bias_rad_s = {0.02, -0.015, 0.01};
  sc.acc_noise_m_s2 = 0.08;
  sc.gyr_noise_rad_s = 0.005;
  sc.camera_position_noise_m = 0.002;
  sc.camera_rotation_noise_rad = 0.5 * kDeg;
  sc.camera_latency_s = 0.040;
  sc.occlusion_start_s = from_s;
  sc.occlusion_end_s = to_s;
  return sc;
}

// Adds constant offsets to the IMU over [from_s, to_s): a bias that changes while the camera
// cannot see it (a temperature step, a knock that shifted it).
class OffsetInjector final : public test::ImuTamperer {
 public:
  OffsetInjector(EskfFusion& inner, double from_s, double to_s, const Eigen::Vector3d& acc,
                 const Eigen::Vector3d& gyr)
      : ImuTamperer(inner),
        from_ns_(seconds_to_ns(from_s)),
        to_ns_(seconds_to_ns(to_s)),
        acc_(acc),
        gyr_(gyr) {}

 protected:
  ImuSample tamper(const ImuSample& s) const override {
    ImuSample k = s;
    if (s.t_ns >= from_ns_ && s.t_ns < to_ns_) {
      k.acc_m_s2 += acc_;
      k.gyr_rad_s += gyr_;
    }
    return k;
  }

 private:
  int64_t from_ns_, to_ns_;
  Eigen::Vector3d acc_, gyr_;
};

struct OutageRun {
  double max_error_in_outage_m = 0.0;
  double error_after_return_m = -1.0;  // 0.5 s after the first frame of the return
  double rotation_after_return_rad = -1.0;
  bool valid_before = false, invalid_during = false, valid_after = false;
};

OutageRun run_outage(PoseFusion& f, const EskfFusion& eskf, const Scenario& sc) {
  OutageRun out;
  const double settle_s = sc.occlusion_end_s + 0.5;
  run_scenario(f, sc, [&](const Step& s) {
    const FusedPose p = f.pose();
    if (s.t_s < 1.0 && !p.valid) return;  // before the first camera pose
    ASSERT_TRUE(p.valid) << "t " << s.t_s;
    const double error_m = (p.p_W_M - s.p_W_M).norm();
    if (std::abs(s.t_s - (sc.occlusion_start_s - 0.1)) < 0.5e-3)
      out.valid_before = p.position_valid;
    if (s.t_s >= sc.occlusion_start_s && s.t_s < sc.occlusion_end_s) {
      out.max_error_in_outage_m = std::max(out.max_error_in_outage_m, error_m);
      if (!p.position_valid) out.invalid_during = true;
      // The flag follows the bound the filter holds.
      EXPECT_EQ(p.position_valid, p.position_sigma_m <= eskf.params().position_valid_sigma_m)
          << "t " << s.t_s;
    }
    if (out.error_after_return_m < 0.0 && s.t_s >= settle_s) {
      out.error_after_return_m = error_m;
      out.rotation_after_return_rad = rotation_error_rad(p.q_W_M, s.q_W_M);
      out.valid_after = p.position_valid;
    }
  });
  return out;
}

// 30 s without a camera while the hand moves: the estimate fades to near where the hand works,
// never integrated away (dead reckoning with a 0.03 m/s² bias error alone: 13 m), and comes back.
TEST(EskfOutage, PositionStaysBoundedThroughA30sOutageAndReanchorsWithinHalfASecond) {
  const Scenario sc = outage(45.0, 10.0, 40.0);
  EskfFusion eskf(known_setup());
  OffsetInjector f(eskf, 10.0, 40.0, Eigen::Vector3d(0.03, -0.02, 0.0), Eigen::Vector3d::Zero());
  const OutageRun run = run_outage(f, eskf, sc);
  // The trajectory spans ±0.1 m about its centre; the fade's reach is 0.3 m.
  EXPECT_LT(run.max_error_in_outage_m, 0.5);
  EXPECT_LT(run.error_after_return_m, 0.02);
  EXPECT_LT(run.rotation_after_return_rad, 2.0 * kDeg);
  EXPECT_TRUE(run.valid_before);
  EXPECT_TRUE(run.invalid_during);
  EXPECT_TRUE(run.valid_after);

  // Before issue 14 the same outage integrated the position away.
  EskfFusion legacy(known_setup(), EskfFusion::legacy_params());
  OffsetInjector g(legacy, 10.0, 40.0, Eigen::Vector3d(0.03, -0.02, 0.0), Eigen::Vector3d::Zero());
  const OutageRun before = run_outage(g, legacy, sc);
  EXPECT_GT(before.max_error_in_outage_m, 2.0);
}

// The state ran away in the dark (a gyro offset turns the estimate 17° in 10 s, an accelerometer
// offset carries it off): the returning camera disagrees with it in orientation and position,
// so the gate rejects its poses — which agree among themselves. The gate must not lock it out.
TEST(EskfOutage, TheGateDoesNotLockOutAReturningCameraAfterTheStateRanAway) {
  const Scenario sc = outage(25.0, 10.0, 20.0);
  EskfFusion eskf(known_setup());
  OffsetInjector f(eskf, 10.0, 20.0, Eigen::Vector3d(0.5, 0.3, -0.4),
                   Eigen::Vector3d(0.03, 0.0, 0.0));
  const OutageRun run = run_outage(f, eskf, sc);
  EXPECT_LT(run.error_after_return_m, 0.02);
  EXPECT_LT(run.rotation_after_return_rad, 2.0 * kDeg);
  EXPECT_TRUE(run.valid_after);
  EXPECT_GE(eskf.stats().camera_returns + eskf.stats().reinitialisations, 2u);
  // The offsets are gone after the outage: the biases learnt from the camera again are within
  // their bounds, and the filter tracks on.
  EXPECT_LT(eskf.horizon_state().acc_bias_m_s2.norm(), eskf.params().max_acc_bias_m_s2);
}

// A velocity that ran away (beyond any hand) is reset, not integrated on: 3 m/s² of offset for
// 6 s would reach 18 m/s. (The fade alone would hold it near 3 m/s × its 1 s: off here, so the
// bound is what is tested.)
TEST(EskfOutage, AVelocityBeyondItsBoundIsReset) {
  const Scenario sc = outage(12.0, 6.0, 12.0);
  EskfFusion::Params params;
  params.outage_fade = false;
  EskfFusion eskf(known_setup(), params);
  OffsetInjector f(eskf, 6.0, 12.0, Eigen::Vector3d(3.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  double max_speed = 0.0;
  run_scenario(f, sc, [&](const Step&) {
    max_speed = std::max(max_speed, eskf.horizon_state().v_W_I.norm());
  });
  EXPECT_GE(eskf.stats().bound_resets, 1u);
  // Checked every fade period (50 ms): 3 m/s² × 50 ms past the bound at most; margin 2×.
  EXPECT_LT(max_speed, eskf.params().max_velocity_m_s + 0.3);
  EXPECT_LT(eskf.horizon_state().gyro_bias_rad_s.norm(), eskf.params().max_gyro_bias_rad_s);
}

// A real recording with the camera that loses fast frames (10 ms exposure, 12 px): BROAD's fast
// translation, whose camera is gone for up to 12 s. Before issue 14 the ESKF diverged to
// kilometres here (docs/accuracy.md).
TEST(EskfOutage, BroadFastTranslationWithAMotionCorrelatedCameraStaysOnTrack) {
  const std::filesystem::path file =
      std::filesystem::path(CUBEXR_BROAD_DIR) / "16_undisturbed_fast_translation_B.csv";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " absent (no ../shared)";
  const auto rows = imu::read_imu_csv(file.string());
  const auto reference = reference_rows(rows);
  CameraStreamParams cam;
  cam.exposure_s = 0.010;
  cam.max_smear_px = 12.0;
  cam.seed = 1;
  const auto camera = simulate_camera_stream(reference, cam);
  FusionSetup setup;
  setup.lever_arm_known = false;
  EskfFusion eskf(setup);
  const OfflineFusionResult run = run_offline_fusion(eskf, rows, camera);
  const OutageErrors e = outage_errors(run.poses, run.valid, reference, camera);
  RecordProperty("orientation_rmse_deg", std::to_string(e.orientation_rmse_deg));
  RecordProperty("position_rmse_near_camera_mm", std::to_string(e.position_rmse_near_camera_mm));
  RecordProperty("max_position_error_mm", std::to_string(e.max_position_error_mm));
  EXPECT_LT(e.orientation_rmse_deg, 1.0);
  EXPECT_LT(e.position_rmse_near_camera_mm, 150.0);
  EXPECT_LT(e.max_position_error_mm, 5000.0);
  ASSERT_FALSE(e.after_return_mm.empty());
  EXPECT_LT(e.median_after_return_mm, 30.0);
}

}  // namespace
}  // namespace cubexr::fusion

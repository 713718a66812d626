// The tracker with injected samples and camera measurements, driven in lock step (the test
// waits until the tracker has consumed what it pushed, so the outcome does not depend on the
// machine's speed): the state flags through start-up, an occlusion longer than the inertial
// limit, the camera's return and a device loss; the IMU-only mode; and the real camera path
// (synthetic frames, CubeDetector in tracking mode).
#include "core/tracker/tracker.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include "core/sim/motion.hpp"
#include "core/sim/synthetic_camera.hpp"
#include "tests/tracker/tracker_test_support.hpp"

namespace cubexr::tracker {
namespace {

using namespace test;
using fusion::test::Truth;
using namespace std::chrono_literals;

struct Check {
  double t;
  PoseSnapshot snapshot;
};

TEST(Tracker, StatesThroughStartOcclusionLimitReacquisitionAndDeviceLoss) {
  Rig rig = make_rig(true);
  rig.tracker->start();
  LockStep drive(*rig.tracker, *rig.imu, rig.camera);
  std::vector<Check> checks;
  auto record = [&](double t) { checks.push_back({t, rig.tracker->latest()}); };

  // Still until 1.5 s (the world is aligned at rest), then moving; visible until 3 s.
  drive.run(3.0 - 1e-6, true, record);
  // Occluded for 2.5 s: longer than the 2 s inertial limit.
  drive.run(5.5 - 1e-6, false, record);
  // Visible again.
  drive.run(7.0, true, record);

  const TrackerStats st = rig.tracker->stats();
  EXPECT_TRUE(st.world_aligned);
  EXPECT_GE(st.alignment_frames, 10u);
  EXPECT_GT(st.camera_applied, 100u);
  EXPECT_EQ(st.occlusions, 1u);
  EXPECT_GE(st.reacquisitions, 1u);
  EXPECT_EQ(st.camera_queue_overruns, 0u);

  const Eigen::Isometry3d T_C_W_true = camera_T_W_C().inverse();
  int tracking = 0, inertial = 0, searching_after = 0, tracking_again = 0;
  double worst_p = 0, worst_r = 0;
  for (const Check& c : checks) {
    const PoseSnapshot& s = c.snapshot;
    SCOPED_TRACE(testing::Message() << "t = " << c.t << " s, state " << to_string(s.state));
    EXPECT_EQ(s.t_ns, LockStep::time_ns(c.t));
    if (c.t < 0.01) continue;  // the first sample only initialises the attitude filter
    // The IMU streams throughout: the orientation is always valid and tracked.
    EXPECT_TRUE(s.orientation_valid);
    EXPECT_TRUE(s.orientation_tracked);
    EXPECT_NE(s.state, TrackingState::kLost);
    if (c.t < 0.3) {
      EXPECT_EQ(s.state, TrackingState::kSearching);  // not at rest long enough to align
      EXPECT_FALSE(s.position_valid);
      EXPECT_FALSE(s.world_aligned);
    }
    const bool tracked_window = (c.t >= 1.3 && c.t < 3.0) || (c.t >= 6.0);
    if (tracked_window) {
      EXPECT_EQ(s.state, TrackingState::kTracking);
      EXPECT_TRUE(s.position_valid && s.position_tracked);
      EXPECT_TRUE(s.heading_from_camera);
      EXPECT_TRUE(s.world_aligned);
      // Against the truth, in C (W's heading is the tracker's own choice).
      const Eigen::Isometry3d est = s.T_C_W() * s.T_W_B();
      const Eigen::Isometry3d truth = T_C_W_true * truth_T_W_B(eased(c.t));
      worst_p = std::max(worst_p, (est.translation() - truth.translation()).norm());
      worst_r = std::max(worst_r, rotation_error(est.rotation(), truth.rotation()));
      (c.t < 3.0 ? tracking : tracking_again)++;
    }
    if (c.t >= 3.25 && c.t < 4.9) {
      EXPECT_EQ(s.state, TrackingState::kInertialOnly);
      EXPECT_TRUE(s.position_valid);
      EXPECT_FALSE(s.position_tracked);
      ++inertial;
    }
    if (c.t >= 5.05 && c.t < 5.5) {
      EXPECT_EQ(s.state, TrackingState::kSearching);
      EXPECT_FALSE(s.position_valid);
      EXPECT_FALSE(s.position_tracked);
      EXPECT_TRUE(s.heading_from_camera);  // the fusion still holds W's heading
      ++searching_after;
    }
  }
  EXPECT_GT(tracking, 40);
  EXPECT_GT(inertial, 40);
  EXPECT_GT(searching_after, 10);
  EXPECT_GT(tracking_again, 20);
  // 0.2° / 1 mm camera noise (per axis), MEMS-level IMU noise: measured 1.9 mm and 0.25° at
  // worst (poses handed over at their exposure: before the ESKF extrapolated its residual over
  // the time offset, t_d drifted to +14 ms and the error grew with the rate to 1.15°). The
  // bounds keep a margin; a wrong frame conversion is off by tens.
  EXPECT_LT(worst_p, 0.006);
  EXPECT_LT(worst_r, 0.75 * kDeg);
  std::printf("tracked: worst position error %.2f mm, rotation %.3f°\n", worst_p * 1e3,
              worst_r / kDeg);

  // The camera thread got the tracker's predictions as its prior, close to the truth.
  EXPECT_GT(rig.camera->predictions(), 100u);
  const auto prediction = rig.camera->last_prediction();
  ASSERT_TRUE(prediction.has_value());
  const Eigen::Isometry3d truth_last = T_C_W_true * truth_T_W_B(eased(7.0));
  EXPECT_LT((prediction->translation() - truth_last.translation()).norm(), 0.02);

  // predict() extrapolates the latest snapshot with its velocity and fading acceleration.
  const PoseSnapshot now = rig.tracker->latest();
  const PoseSnapshot ahead = rig.tracker->predict(now.t_ns + 20'000'000);
  EXPECT_GT(now.acceleration_persistence_s, 0.0);
  EXPECT_TRUE(ahead.p_W_B_vec().isApprox(
      now.p_W_B_vec() + 0.02 * now.v_W_B_vec() +
          fading_displacement(0.02, now.acceleration_persistence_s) * now.a_W_B_vec(),
      1e-9));

  // The device goes away: the next snapshot says lost, every flag false.
  rig.imu->set_state(protocol::LinkState::kLost);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  PoseSnapshot lost = rig.tracker->latest();
  while ((lost.state != TrackingState::kLost ||
          rig.tracker->stats().state != TrackingState::kLost) &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
    lost = rig.tracker->latest();
  }
  EXPECT_EQ(lost.state, TrackingState::kLost);
  EXPECT_FALSE(lost.orientation_valid || lost.orientation_tracked || lost.position_valid ||
               lost.position_tracked);
  EXPECT_GT(lost.sequence, now.sequence);
  EXPECT_EQ(rig.tracker->stats().times_lost, 1u);
  rig.tracker->stop();
  EXPECT_EQ(rig.tracker->latest().state, TrackingState::kLost);
}

TEST(Tracker, WithoutCameraOrientationIsTrackedAndPositionNeverValid) {
  Rig rig = make_rig(false);
  // Before start: nothing published.
  EXPECT_EQ(rig.tracker->latest().sequence, 0u);
  EXPECT_FALSE(rig.tracker->latest().orientation_valid);
  rig.tracker->start();
  LockStep drive(*rig.tracker, *rig.imu, nullptr);
  std::vector<Check> checks;
  drive.run(6.0, false, [&](double t) { checks.push_back({t, rig.tracker->latest()}); });
  ASSERT_GT(checks.size(), 100u);
  double worst_tilt = 0;
  for (const Check& c : checks) {
    const PoseSnapshot& s = c.snapshot;
    if (c.t < 0.01) continue;  // the first sample only initialises the filter
    EXPECT_TRUE(s.orientation_valid);
    EXPECT_TRUE(s.orientation_tracked);
    EXPECT_FALSE(s.position_valid);
    EXPECT_FALSE(s.position_tracked);
    EXPECT_FALSE(s.world_aligned);
    EXPECT_FALSE(s.heading_from_camera);
    EXPECT_EQ(s.state, TrackingState::kSearching);
    // Gravity is right whatever the heading: the body's up direction agrees with the truth.
    const Eigen::Matrix3d R_W_B = truth_T_W_B(eased(c.t)).rotation();
    const Eigen::Vector3d up_true = R_W_B.transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_est = s.q_W_B_quat().conjugate() * Eigen::Vector3d::UnitZ();
    worst_tilt = std::max(worst_tilt, std::acos(std::clamp(up_true.dot(up_est), -1.0, 1.0)));
  }
  EXPECT_LT(worst_tilt, 3.0 * kDeg);
  std::printf("IMU-only: worst tilt error %.2f°\n", worst_tilt / kDeg);
  // The body rate is the gyro's, in B.
  const PoseSnapshot last = rig.tracker->latest();
  const Eigen::Vector3d w_true = fusion::test::test_T_I_M().rotation().transpose() * eased(6.0).w_I;
  EXPECT_LT((last.w_B_vec() - w_true).norm(), 0.05);
  const TrackerStats st = rig.tracker->stats();
  EXPECT_EQ(st.imu_samples, 6001u);
  EXPECT_EQ(st.camera_frames, 0u);
  rig.tracker->stop();
}

// An uncalibrated gyro offset of ~4.6°/s: the mean rate during the first rest is taken off what
// the attitude filter sees, so the IMU-only tilt stays right once the cube moves.
double worst_tilt_with_gyro_bias(bool rest_gyro_bias) {
  TrackerParams params;
  params.rest_gyro_bias = rest_gyro_bias;
  Rig rig = make_rig(false, params);
  rig.tracker->start();
  LockStep drive(*rig.tracker, *rig.imu, nullptr);
  drive.set_gyro_bias(Eigen::Vector3d(0.06, -0.04, 0.03));
  double worst = 0;
  drive.run(6.0, false, [&](double t) {
    if (t < 4.0) return;  // after the filter has settled
    const PoseSnapshot s = rig.tracker->latest();
    const Eigen::Matrix3d R_W_B = truth_T_W_B(eased(t)).rotation();
    const Eigen::Vector3d up_true = R_W_B.transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_est = s.q_W_B_quat().conjugate() * Eigen::Vector3d::UnitZ();
    worst = std::max(worst, std::acos(std::clamp(up_true.dot(up_est), -1.0, 1.0)));
  });
  rig.tracker->stop();
  return worst;
}

TEST(Tracker, GyroBiasFromTheRestKeepsTheImuOnlyTilt) {
  const double with = worst_tilt_with_gyro_bias(true);
  const double without = worst_tilt_with_gyro_bias(false);
  std::printf("IMU-only with a 4.6°/s gyro offset: worst tilt %.2f° (%.2f° without the rest bias)\n",
              with / kDeg, without / kDeg);
  EXPECT_LT(with, 1.5 * kDeg);
  EXPECT_GT(without, 2.0 * with);
}

TEST(Tracker, ExplicitCalibrationIsAppliedToTheSamples) {
  // A gyro offset of 3°/s that the calibration removes: at rest the reported body rate is ~0.
  imu::ImuCalibration calibration;
  calibration.has_gyro = true;
  calibration.gyro_bias_rad_s = Eigen::Vector3d(0.05, -0.03, 0.02);
  auto imu = std::make_unique<InjectedSampleSource>();
  InjectedSampleSource* source = imu.get();
  TrackerSetup setup;
  setup.model = scenario_model();
  setup.calibration = calibration;
  Tracker tracker(std::move(imu), std::move(setup));
  tracker.start();
  LockStep drive(tracker, *source, nullptr);
  drive.set_gyro_bias(calibration.gyro_bias_rad_s);
  drive.run(0.5, false);
  EXPECT_TRUE(tracker.stats().calibration_applied);
  // The attitude filter has not had time to learn the bias itself (its rest averaging takes
  // seconds): what is left is the calibration's doing.
  EXPECT_LT(tracker.latest().w_B_vec().norm(), 0.015);
  tracker.stop();
}

TEST(Tracker, RejectsBadSetups) {
  TrackerSetup frames_without_intrinsics;
  frames_without_intrinsics.frames = std::make_unique<sim::SyntheticCamera>(
      sim::CubeRenderer(vision::CubeModel::default_model(), vision::CameraIntrinsics::ideal(64, 48, 60)),
      sim::make_motion("rest", 1));
  EXPECT_THROW(Tracker(std::make_unique<InjectedSampleSource>(), std::move(frames_without_intrinsics)),
               std::invalid_argument);
  TrackerParams bad_mode;
  bad_mode.fusion_mode = "kalman";
  EXPECT_THROW(Tracker(std::make_unique<InjectedSampleSource>(), TrackerSetup{}, bad_mode),
               std::invalid_argument);
  TrackerParams bad_limit;
  bad_limit.inertial_limit_s = 0.1;  // below the tracking timeout
  EXPECT_THROW(Tracker(std::make_unique<InjectedSampleSource>(), TrackerSetup{}, bad_limit),
               std::invalid_argument);
  Tracker once(std::make_unique<InjectedSampleSource>(), TrackerSetup{});
  once.start();
  EXPECT_THROW(once.start(), std::logic_error);
  once.stop();
  once.stop();  // idempotent
}

// Issue 19, bug 1: a camera away for many seconds while the cube moves (an IP camera that
// restarts). The inertial estimate has long left the truth and its position is invalid; the
// first frames after the outage must put the cube back: the ESKF re-anchors (its covariance has
// grown with the outage, or after reinit_after_rejections gated poses it re-initialises from
// the camera), within a few frames and at the camera's accuracy.
TEST(Tracker, PositionReturnsWithinAFewFramesAfterALongCameraOutage) {
  Rig rig = make_rig(true);
  rig.tracker->start();
  LockStep drive(*rig.tracker, *rig.imu, rig.camera);
  drive.run(3.0 - 1e-6, true);
  ASSERT_EQ(rig.tracker->latest().state, TrackingState::kTracking);
  // No cube measured for 12 s of motion (frames without a pose: the fusion sees nothing).
  drive.run(15.0 - 1e-6, false);
  ASSERT_EQ(rig.tracker->latest().state, TrackingState::kSearching);
  EXPECT_FALSE(rig.tracker->latest().position_valid);
  const uint64_t applied_before = rig.tracker->stats().camera_applied;

  std::optional<double> tracked_at;
  double worst_p_after_s = 0.0;
  const Eigen::Isometry3d T_C_W_true = camera_T_W_C().inverse();
  drive.run(17.0, true, [&](double t) {
    const PoseSnapshot s = rig.tracker->latest();
    if (!tracked_at && s.position_tracked) tracked_at = t;
    if (tracked_at && t >= *tracked_at + 0.5) {
      const Eigen::Isometry3d est = s.T_C_W() * s.T_W_B();
      const Eigen::Isometry3d truth = T_C_W_true * truth_T_W_B(eased(t));
      worst_p_after_s = std::max(worst_p_after_s, (est.translation() - truth.translation()).norm());
    }
  });
  ASSERT_TRUE(tracked_at.has_value()) << "position never tracked again after the outage";
  const TrackerStats st = rig.tracker->stats();
  std::printf("after a 12 s outage: tracked %.0f ms after the frames returned; %llu gated, %llu "
              "re-initialisations; worst position error from 0.5 s on %.2f mm\n",
              (*tracked_at - 15.0) * 1e3,
              static_cast<unsigned long long>(st.fusion.camera_rejected_gate),
              static_cast<unsigned long long>(st.fusion.reinitialisations), worst_p_after_s * 1e3);
  // reinit_after_rejections (8) gated frames and the next at 30 Hz: 0.3 s at worst.
  EXPECT_LT(*tracked_at - 15.0, 0.35);
  EXPECT_GT(st.camera_applied, applied_before + 40);
  EXPECT_LT(worst_p_after_s, 0.006);
  EXPECT_EQ(rig.tracker->latest().state, TrackingState::kTracking);
}

// The whole camera path: rendered frames of the cube at rest, seen by a camera pitched 20° down,
// measured by the CubeDetector in the camera thread; the IMU reports gravity. The world is
// aligned with the camera's tilt, the cube is tracked, and the detector runs in tracking mode
// on the tracker's prediction.
TEST(Tracker, SyntheticCameraAlignsTheWorldAndTracksInTrackingMode) {
  const double pitch = 20 * kDeg;
  const Eigen::Vector3d z(0, std::cos(pitch), -std::sin(pitch));
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
  T_W_C.linear().col(0) = Eigen::Vector3d::UnitX();
  T_W_C.linear().col(1) = z.cross(Eigen::Vector3d::UnitX());
  T_W_C.linear().col(2) = z;
  const Eigen::Vector3d centre(0.0, 0.5, 0.0);
  T_W_C.translation() = centre - 0.4 * z;

  const vision::CameraIntrinsics intrinsics = vision::CameraIntrinsics::ideal(320, 240, 300);
  const vision::CubeModel model = vision::CubeModel::default_model();
  sim::SyntheticCameraParams cp;
  cp.fps = 30;
  cp.start_host_ns = kBaseNs;
  cp.frame_count = 45;
  cp.T_C_W = T_W_C.inverse();
  cp.render.supersample = 2;
  auto camera = std::make_unique<sim::SyntheticCamera>(sim::CubeRenderer(model, intrinsics),
                                                       sim::make_motion("rest", 1), cp);
  const sim::SyntheticCamera* cam = camera.get();

  auto imu = std::make_unique<InjectedSampleSource>();
  InjectedSampleSource* source = imu.get();
  TrackerSetup setup;
  setup.model = model;
  setup.frames = std::move(camera);
  setup.intrinsics = intrinsics;
  Tracker tracker(std::move(imu), std::move(setup));
  tracker.start();

  // The IMU follows the camera: samples up to the next frame's exposure once the previous frames
  // are measured, so poses never wait for the IMU, nor the IMU run ahead of the camera's history.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d f_I = sim::make_motion("rest", 1)->at(0).q_W_B.conjugate() *
                              Eigen::Vector3d(0, 0, 9.80665);
  int64_t k = 0;
  const int64_t end_ns = kBaseNs + static_cast<int64_t>(45 * 1e9 / 30);
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (std::chrono::steady_clock::now() < deadline) {
    const TrackerStats st = tracker.stats();
    const int64_t target = kBaseNs + static_cast<int64_t>(static_cast<double>(st.camera_frames + 1) * 1e9 / 30);
    while (kBaseNs + k * 1'000'000 <= std::min(target, end_ns)) {
      protocol::ImuSample s;
      s.host_time_ns = kBaseNs + k * 1'000'000;
      for (int i = 0; i < 3; ++i) {
        s.acc_m_s2[i] = f_I[i] + 0.02 * n(rng);
        s.gyr_rad_s[i] = 0.002 * n(rng);
      }
      if (!source->push_imu(s)) break;
      ++k;
    }
    if (st.camera_ended && st.camera_observations == st.camera_frames &&
        st.imu_samples == static_cast<uint64_t>(k) && kBaseNs + k * 1'000'000 > end_ns) {
      break;
    }
    std::this_thread::sleep_for(1ms);
  }
  const TrackerStats st = tracker.stats();
  const PoseSnapshot s = tracker.latest();
  EXPECT_EQ(st.camera_frames, 45u);
  EXPECT_GE(st.camera_detections, 43u);
  EXPECT_TRUE(st.world_aligned);
  ASSERT_TRUE(s.world_aligned);
  EXPECT_EQ(s.state, TrackingState::kTracking);
  EXPECT_TRUE(s.position_tracked);
  // The tracking mode found the cube in the predicted regions.
  EXPECT_GT(st.camera_tracking_mode, 5u);
  // W's up is the true up (camera tilt recovered) and its x the camera's horizontal x: T_C_W
  // agrees with the truth in rotation (its origin is at the camera).
  const Eigen::Matrix3d R_C_W_true = T_W_C.rotation().transpose();
  EXPECT_LT(rotation_error(s.T_C_W().rotation(), R_C_W_true), 1.0 * kDeg);
  // The cube in C.
  const Eigen::Isometry3d est = s.T_C_W() * s.T_W_B();
  const Eigen::Isometry3d truth = cam->T_C_B(44);
  EXPECT_LT((est.translation() - truth.translation()).norm(), 0.005);
  EXPECT_LT(rotation_error(est.rotation(), truth.rotation()), 1.5 * kDeg);
  std::printf("synthetic camera: %llu detections, %llu in tracking mode, position error %.2f mm\n",
              static_cast<unsigned long long>(st.camera_detections),
              static_cast<unsigned long long>(st.camera_tracking_mode),
              (est.translation() - truth.translation()).norm() * 1e3);
  tracker.stop();
}

}  // namespace
}  // namespace cubexr::tracker

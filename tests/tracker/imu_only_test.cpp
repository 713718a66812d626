// TrackerCore without a camera (issue 19, bug 2): the IMU-only orientation is valid and tracked
// while the IMU streams, its tilt follows gravity, and its heading is the cube's own at the start
// (W turned so that the first attitude has no turn about z), again after an IMU gap restarts the
// attitude filter. Samples are pushed into the core directly, in time order: no threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "core/tracker/tracker_core.hpp"
#include "tests/tracker/tracker_test_support.hpp"

namespace cubexr::tracker::test {
namespace {

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

// The body's up direction (gravity) in B: estimated against true.
double tilt_error(const Eigen::Quaterniond& q_W_B, const Eigen::Quaterniond& q_Wt_B) {
  const Eigen::Vector3d up_est = q_W_B.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = q_Wt_B.conjugate() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(up_est.dot(up_true), -1.0, 1.0));
}

// The eased trajectory (still for 1.5 s, then moving) through a TrackerCore at 1 kHz, with MEMS
// noise and a constant gyro offset; `t_offset_s` shifts host time (an IMU gap when a second run
// continues the same core later).
class ImuOnlyDrive {
 public:
  ImuOnlyDrive(TrackerCore& core, Eigen::Vector3d gyr_bias) : core_(core), gyr_bias_(gyr_bias) {}

  // Calls on_sample(t, snapshot, true q_W_B) after each sample from t_begin_s to t_end_s
  // (motion time), stamped t + t_offset_s.
  void run(double t_begin_s, double t_end_s, double t_offset_s,
           const std::function<void(double, const PoseSnapshot&, const Eigen::Quaterniond&)>&
               on_sample) {
    for (int64_t k = std::llround(t_begin_s * 1e3); k <= std::llround(t_end_s * 1e3); ++k) {
      const double t = static_cast<double>(k) * 1e-3;
      const fusion::test::Truth tr = eased(t);
      protocol::ImuSample s;
      s.host_time_ns = kBaseNs + std::llround((t + t_offset_s) * 1e9);
      const Eigen::Vector3d gyr = tr.w_I + gyr_bias_ + noise3(0.003);
      const Eigen::Vector3d acc =
          tr.q_W_I.conjugate() * (tr.a_W - imu::gravity_W_m_s2()) + noise3(0.03);
      for (int i = 0; i < 3; ++i) {
        s.gyr_rad_s[i] = gyr[i];
        s.acc_m_s2[i] = acc[i];
      }
      core_.add_imu(s);
      const PoseSnapshot snap = core_.snapshot(protocol::LinkState::kStreaming);
      on_sample(t, snap, Eigen::Quaterniond(truth_T_W_B(tr).rotation()));
    }
  }

 private:
  Eigen::Vector3d noise3(double sigma) {
    return Eigen::Vector3d(sigma * normal_(rng_), sigma * normal_(rng_), sigma * normal_(rng_));
  }
  TrackerCore& core_;
  Eigen::Vector3d gyr_bias_;
  std::mt19937_64 rng_{5};
  std::normal_distribution<double> normal_{0.0, 1.0};
};

struct Errors {
  int valid = 0, samples = 0;
  double worst_tilt = 0.0, worst_orientation = 0.0, final_orientation = 0.0;
  double first_heading = -1.0;  // the turn about z of the first valid attitude
};

// The orientation a start-relative heading predicts: the truth turned about z so that the truth
// at the start (t_start) has no turn about z.
Errors imu_only_errors(ImuOnlyDrive& drive, double t_begin_s, double t_end_s, double t_offset_s) {
  Errors e;
  bool started = false;
  Eigen::Quaterniond q_W_Wt = Eigen::Quaterniond::Identity();
  drive.run(t_begin_s, t_end_s, t_offset_s,
            [&](double, const PoseSnapshot& s, const Eigen::Quaterniond& q_Wt_B) {
              ++e.samples;
              if (!s.orientation_valid) return;
              ++e.valid;
              EXPECT_TRUE(s.orientation_tracked);
              EXPECT_FALSE(s.position_valid);
              EXPECT_FALSE(s.heading_from_camera);
              const Eigen::Quaterniond q_W_B = s.q_W_B_quat();
              if (!started) {
                started = true;
                e.first_heading = Eigen::AngleAxisd(heading_about_z(q_W_B)).angle();
                q_W_Wt = heading_about_z(q_Wt_B).conjugate();
              }
              e.worst_tilt = std::max(e.worst_tilt, tilt_error(q_W_B, q_Wt_B));
              e.final_orientation = angle_between(q_W_B, q_W_Wt * q_Wt_B);
              e.worst_orientation = std::max(e.worst_orientation, e.final_orientation);
            });
  return e;
}

TEST(TrackerCoreWithoutCamera, OrientationFollowsTheTruthWithTheHeadingOfTheStart) {
  TrackerCore core(TrackerParams{}, scenario_model());
  ImuOnlyDrive drive(core, Eigen::Vector3d::Zero());
  const Errors e = imu_only_errors(drive, 0.0, 8.0, 0.0);
  std::printf(
      "IMU-only, 8 s (1.5 s still, then 1.7 rad/s peak): worst tilt %.2f°, worst orientation vs "
      "the start-relative truth %.2f° (%.2f° at the end)\n",
      e.worst_tilt / kDeg, e.worst_orientation / kDeg, e.final_orientation / kDeg);
  // Valid from the second sample on (the first only starts the clock).
  EXPECT_GE(e.valid, e.samples - 2);
  // The first attitude is the cube's tilt alone: no turn about z.
  EXPECT_LT(e.first_heading, 1e-6);
  EXPECT_LT(e.worst_tilt, 3.0 * kDeg);
  // Heading and tilt together: the gyro integrates the heading (noise 0.003 rad/s per sample:
  // ~0.1° after 8 s); the tilt's error in motion is the rest. Measured 0.70° (0.15° at the end).
  EXPECT_LT(e.worst_orientation, 2.0 * kDeg);
}

TEST(TrackerCoreWithoutCamera, GyroOffsetLearntAtRestKeepsTheHeading) {
  // 4.6°/s of uncalibrated offset: the mean rate of the first rest is taken off (after the
  // detector's 0.5 s and its 0.3 s delay), so the heading drifts only until then.
  TrackerCore core(TrackerParams{}, scenario_model());
  ImuOnlyDrive drive(core, Eigen::Vector3d(0.06, -0.04, 0.03));
  const Errors e = imu_only_errors(drive, 0.0, 8.0, 0.0);
  std::printf("IMU-only with a 4.6°/s gyro offset: worst tilt %.2f°, worst orientation %.2f°\n",
              e.worst_tilt / kDeg, e.worst_orientation / kDeg);
  EXPECT_LT(e.worst_tilt, 3.0 * kDeg);
  // 0.8 s of the offset before the rest removes it: ≤ 3.7° about the axis, the tilt part of it
  // corrected by the accelerometer. Measured 2.25°.
  EXPECT_LT(e.worst_orientation, 5.0 * kDeg);
}

TEST(TrackerCoreWithoutCamera, AnImuGapTakesTheHeadingAgain) {
  TrackerCore core(TrackerParams{}, scenario_model());
  ImuOnlyDrive drive(core, Eigen::Vector3d::Zero());
  const Errors before = imu_only_errors(drive, 0.0, 4.0, 0.0);
  ASSERT_GT(before.valid, 0);
  // 1 s without samples (above max_imu_gap_s): the filter restarts where the cube is then,
  // turned by the motion meanwhile; the heading is that moment's again.
  const Errors after = imu_only_errors(drive, 5.0, 9.0, 0.0);
  EXPECT_EQ(core.stats().imu_gaps, 1u);
  std::printf("IMU-only after a gap: first heading %.4f°, worst tilt %.2f°, orientation %.2f°\n",
              after.first_heading / kDeg, after.worst_tilt / kDeg, after.worst_orientation / kDeg);
  EXPECT_LT(after.first_heading, 1e-6);
  // Restarted in motion: the first tilt is one accelerometer reading (the motion's acceleration
  // in it), settled by the filter's 3 s low pass. Measured 4.6°.
  EXPECT_LT(after.worst_orientation, 8.0 * kDeg);
}

}  // namespace
}  // namespace cubexr::tracker::test

// The tracker on the real path without a camera: the simulated cube (firmware core on the
// simulated board, core/sim physics) over UDP on loopback, the tracker's own DeviceClient.
// Orientation valid and tracked (gravity right), position never valid, the grip reported, and
// lost once the cube stops.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "core/protocol/device_id.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/tracker/tracker.hpp"
#include "firmware/host/simulated_device.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::tracker {
namespace {

using namespace std::chrono_literals;

// Waits up to `timeout`, scaled (test::time_scale()): a margin, not what the code decides.
template <typename Predicate>
bool wait_until(const Predicate& predicate, std::chrono::milliseconds timeout) {
  return test::eventually(predicate, timeout);
}

TEST(TrackerLoopback, SimulatedCubeWithoutCameraGivesOrientationOnlyAndIsLostWhenItStops) {
  fwhost::SimulatedDeviceParams sim;
  // 02:xx:... locally administered, unique to this process (parallel tests see every cube).
  sim.device_id = 0x020000000000ull | (static_cast<uint64_t>(getpid() & 0xFFFFFF) << 8) | 0x51;
  sim.port = 0;
  sim.cube.motion = "rest";
  sim.cube.grip = "squeeze";
  auto device = std::make_unique<fwhost::SimulatedDevice>(sim);
  device->start();

  protocol::DeviceClientParams client;
  client.device = protocol::format_device_id(sim.device_id);
  client.targets.interface_broadcasts = false;  // loopback only: the CI machine's LAN is not ours
  client.targets.limited_broadcast = false;
  TrackerParams params;
  params.load_device_calibration = false;  // hermetic: no file of this machine's user
  Tracker tracker(client, TrackerSetup{}, params);
  tracker.start();

  ASSERT_TRUE(wait_until(
      [&] {
        const PoseSnapshot s = tracker.latest();
        return s.orientation_valid && s.orientation_tracked && tracker.stats().imu_samples > 3000;
      },
      10000ms))
      << "link " << protocol::to_string(tracker.stats().link);
  const PoseSnapshot s = tracker.latest();
  const TrackerStats st = tracker.stats();
  EXPECT_EQ(st.link, protocol::LinkState::kStreaming);
  EXPECT_TRUE(st.device_known);
  EXPECT_EQ(s.state, TrackingState::kSearching);
  EXPECT_FALSE(s.position_valid);
  EXPECT_FALSE(s.position_tracked);
  EXPECT_FALSE(s.world_aligned);
  EXPECT_FALSE(s.heading_from_camera);
  // On the host clock (not the cube's, 123 s off): the newest sample is recent (the margin, for
  // the tracker's poll and scheduling, scaled).
  const double age_ms = static_cast<double>(protocol::host_now_ns() - s.t_ns) * 1e-6;
  EXPECT_GT(age_ms, -5.0);
  EXPECT_LT(age_ms, test::scaled(200.0));
  // Gravity: the cube rests upright (sim W: gravity -z); the IMU-only orientation's up axis in B
  // agrees with the truth within the uncalibrated accelerometer's offsets (±80 mg: 4.6°).
  const Eigen::Quaterniond q_true = device->cube().truth(0.0).q_W_B;
  const Eigen::Vector3d up_true = q_true.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_est = s.q_W_B_quat().conjugate() * Eigen::Vector3d::UnitZ();
  const double tilt_deg = std::acos(std::clamp(up_true.dot(up_est), -1.0, 1.0)) * 180.0 / M_PI;
  EXPECT_LT(tilt_deg, 7.0);
  // Sharper: the up the attitude filter can know is the measured specific force, with the sim's
  // accelerometer errors y = (I + S + M) f + b (imu_error_model.hpp), taken into B.
  const auto& errors = device->cube().imu_simulator().errors().constants();
  const Eigen::Matrix3d R_B_I = device->cube().imu_simulator().T_B_I().rotation();
  const Eigen::Vector3d f_I = R_B_I.transpose() * (q_true.conjugate() * Eigen::Vector3d(0, 0, 9.80665));
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() +
                            Eigen::Matrix3d(errors.acc_scale.asDiagonal()) + errors.acc_misalignment;
  const Eigen::Vector3d up_measured = (R_B_I * (A * f_I + errors.acc_bias_m_s2)).normalized();
  const double measured_deg =
      std::acos(std::clamp(up_measured.dot(up_est), -1.0, 1.0)) * 180.0 / M_PI;
  EXPECT_LT(measured_deg, 1.5);
  // At rest the body rate is the residual gyro bias (datasheet ZRO ±5°/s per axis).
  EXPECT_LT(s.w_B_vec().norm(), 0.16);
  // The grip streams: three channels, not stale.
  ASSERT_TRUE(wait_until([&] { return !tracker.latest().force_stale; }, 2000ms));
  EXPECT_GE(tracker.latest().squeeze, 0.0);
  EXPECT_LE(tracker.latest().squeeze, 1.0);
  std::printf("IMU-only over loopback: tilt error %.2f° (%.2f° from the biased reading), %llu samples\n", tilt_deg, measured_deg,
              static_cast<unsigned long long>(st.imu_samples));

  // The cube stops: lost (the tracker's client declares a streaming device lost 200 ms after its
  // last datagram, TrackerParams::device_lost_after_s), every flag false.
  const int64_t stopped_ns = protocol::host_now_ns();
  device->stop();
  ASSERT_TRUE(wait_until([&] { return tracker.latest().state == TrackingState::kLost; }, 3000ms));
  const double lost_after_ms = static_cast<double>(protocol::host_now_ns() - stopped_ns) * 1e-6;
  const PoseSnapshot lost = tracker.latest();
  EXPECT_FALSE(lost.orientation_valid);
  EXPECT_FALSE(lost.orientation_tracked);
  EXPECT_FALSE(lost.position_valid);
  EXPECT_FALSE(lost.position_tracked);
  std::printf("lost %.0f ms after the cube stopped\n", lost_after_ms);
  tracker.stop();
}

}  // namespace
}  // namespace cubexr::tracker

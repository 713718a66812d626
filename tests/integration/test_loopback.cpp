// The simulated cube (firmware core on the simulated board) and the host's DeviceClient over
// real UDP on loopback: the path a real cube takes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

#include "core/protocol/discovery.hpp"
#include "core/protocol/host_clock.hpp"
#include "tests/integration/loopback_fixture.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::integration {
namespace {

using protocol::ConnectResult;
using protocol::DeviceClient;
using protocol::LinkState;
using protocol::StreamMode;
using test::scaled;

bool found(const std::vector<protocol::DiscoveredDevice>& v, uint64_t id) {
  return std::any_of(v.begin(), v.end(), [&](const auto& d) { return d.device_id == id; });
}

TEST(Loopback, TwoSimulatedCubesAreDiscoveredWithin1sAndBound) {
  auto a = start_sim(sim_params(1));
  auto b = start_sim(sim_params(2));
  ASSERT_NE(a->port(), b->port());

  protocol::DiscoveryParams dp;
  dp.targets = client_params(0).targets;
  dp.timeout = 1000ms;
  const auto t0 = std::chrono::steady_clock::now();
  const auto devices = protocol::discover(dp);
  // Discovery waits its timeout (no stop_after) and then returns: never before, and after it
  // only by the time to return (a margin, scaled for a loaded or instrumented machine).
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(took, dp.timeout);
  EXPECT_LE(took, dp.timeout + scaled(100ms));
  EXPECT_TRUE(found(devices, a->params().device_id));
  EXPECT_TRUE(found(devices, b->params().device_id));
  for (const auto& d : devices) {
    if (d.device_id != a->params().device_id) continue;
    EXPECT_EQ(d.category, wire::Category::kInstrumentedObject);
    EXPECT_EQ(d.state, wire::SessionState::kUnbound);
    EXPECT_EQ(d.endpoint.port, a->port());
    EXPECT_EQ(d.hello.imu_rate_hz, 1000);
    EXPECT_EQ(d.hello.mag_rate_hz, 100);
    EXPECT_EQ(d.hello.force_rate_hz, 100);
  }

  DeviceClient ca(client_params(a->params().device_id));
  DeviceClient cb(client_params(b->params().device_id));
  ASSERT_EQ(ca.connect(scaled(2000ms)), ConnectResult::kConnected);
  ASSERT_EQ(cb.connect(scaled(2000ms)), ConnectResult::kConnected);
  EXPECT_TRUE(wait_for_state(*a, wire::SessionState::kBound));
  EXPECT_TRUE(wait_for_state(*b, wire::SessionState::kBound));

  // A bound cube still answers discovery, and says it is bound.
  const auto again = protocol::discover(dp);
  for (const auto& d : again) {
    if (d.device_id == a->params().device_id) {
      EXPECT_EQ(d.state, wire::SessionState::kBound);
    }
  }
}

TEST(Loopback, StreamsAt1kHzFor10sWithZeroLoss) {
  auto sim = start_sim(sim_params(3, "fast"));
  DeviceClient client(client_params(sim->params().device_id));
  ASSERT_EQ(client.connect(scaled(2000ms)), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(client.wait_for([](const auto& s) { return s.state == LinkState::kStreaming; },
                              scaled(2000ms)));

  // Consume as the tracker would, and check the samples as they come.
  uint64_t imu = 0, force = 0, mag = 0;
  int64_t last_t = 0, first_t = 0;
  bool monotonic = true;
  double max_gap_ms = 0;
  const auto end = std::chrono::steady_clock::now() + 10s;
  protocol::ImuSample s;
  protocol::ForceSample f;
  while (std::chrono::steady_clock::now() < end) {
    while (client.pop_imu(s)) {
      if (imu == 0) first_t = s.host_time_ns;
      if (imu > 0) {
        monotonic &= s.host_time_ns > last_t;
        max_gap_ms = std::max(max_gap_ms, static_cast<double>(s.host_time_ns - last_t) * 1e-6);
      }
      last_t = s.host_time_ns;
      mag += s.mag_valid ? 1 : 0;
      ++imu;
    }
    while (client.pop_force(f)) ++force;
    std::this_thread::sleep_for(2ms);
  }
  const auto st = client.stats();
  const double span_s = static_cast<double>(last_t - first_t) * 1e-9;
  const double rate_hz = static_cast<double>(imu - 1) / span_s;
  // The link loses nothing: no sequence gap, duplicate or queue overrun.
  EXPECT_EQ(st.lost, 0u);
  EXPECT_EQ(st.duplicates, 0u);
  EXPECT_EQ(st.malformed, 0u);
  EXPECT_EQ(st.imu_overruns, 0u);
  EXPECT_TRUE(monotonic);
  // The cube loses samples only when its FIFO overflowed, because the simulation's thread was held
  // off for more than the FIFO's 36 ms (a loaded machine), and then the firmware says so.
  bool fifo_overflowed = false;
  if (st.errors_received > 0) {
    fifo_overflowed = st.last_error.code == wire::ErrorCode::kFifoOverflow;
    EXPECT_TRUE(fifo_overflowed) << "device error: " << st.last_error_text;
  }
  // 1 kHz on the cube's clock (the host times follow it): 1 % margin, 5 % after an overflow,
  // scaled.
  const double margin = fifo_overflowed ? 0.05 : 0.01;
  EXPECT_GE(imu, static_cast<uint64_t>(10000.0 * (1.0 - test::scaled(margin))));
  EXPECT_GE(rate_hz, 1000.0 * (1.0 - test::scaled(margin)));
  EXPECT_LE(rate_hz, 1010.0);
  // A gap means a sample is missing.
  if (!fifo_overflowed) {
    EXPECT_LT(max_gap_ms, 2.0) << "a sample is missing";
  } else {
    std::printf("the simulated cube's FIFO overflowed (a loaded machine): largest gap %.1f ms\n",
                max_gap_ms);
  }
  // 100 Hz magnetometer (on the chip's clock, as the IMU samples).
  EXPECT_NEAR(static_cast<double>(mag) / static_cast<double>(imu), 0.1, 0.01);
  // 3 × 100 Hz force readings on the firmware's grid, never more. A late firmware loop restarts
  // the grid instead of catching up (firmware/core/fsr_mux.cpp, its timing is tested on a fake
  // clock in tests/firmware), so how many fewer a loaded machine gives is the load's: here only a
  // stream, not a trickle.
  const double force_hz = static_cast<double>(force) / span_s;
  EXPECT_LE(force_hz, 315.0);
  EXPECT_GE(force_hz, 300.0 - test::scaled(90.0));
  EXPECT_TRUE(st.clock_synchronized);
  // Latency from sample to host: batches of 4 at 1 kHz (4 ms), plus the loopback and scheduling
  // (the margin, scaled). It is measured and on the host clock (positive, not seconds off); its
  // figure is bench_loopback's.
  EXPECT_GT(st.latency.p50_us, 0.0);
  EXPECT_LT(st.latency.p50_us, 4000.0 + test::scaled(4000.0));
}

TEST(Loopback, SamplesAreInSIUnitsAndOnTheHostClock) {
  auto p = sim_params(4, "rest");
  auto sim = start_sim(p);
  DeviceClient client(client_params(p.device_id));
  ASSERT_EQ(client.connect(scaled(2000ms)), ConnectResult::kConnected);
  client.start(StreamMode::kExtended);
  ASSERT_TRUE(client.wait_for([](const auto& s) { return s.imu_samples > 1500; }, scaled(5000ms)));
  protocol::ImuSample s;
  int n = 0;
  double acc_norm = 0, gyr_norm = 0, mag_norm = 0;
  int mags = 0;
  int64_t newest = 0;
  bool temp = true;
  while (client.pop_imu(s)) {
    acc_norm += std::hypot(s.acc_m_s2[0], s.acc_m_s2[1], s.acc_m_s2[2]);
    gyr_norm += std::hypot(s.gyr_rad_s[0], s.gyr_rad_s[1], s.gyr_rad_s[2]);
    if (s.mag_valid) {
      mag_norm += std::hypot(s.mag_uT[0], s.mag_uT[1], s.mag_uT[2]);
      ++mags;
    }
    temp &= s.temp_valid;
    newest = s.host_time_ns;
    ++n;
  }
  ASSERT_GT(n, 1000);
  // At rest: gravity within the accelerometer's datasheet errors (3 % scale, 80 mg offset).
  EXPECT_NEAR(acc_norm / n, 9.80665, 1.2);
  // The rate is the gyro bias: at most 5 °/s per axis.
  EXPECT_LT(gyr_norm / n, 0.16);
  // The Earth's field plus hard and soft iron: tens of µT, not counts.
  ASSERT_GT(mags, 100);
  EXPECT_GT(mag_norm / mags, 10.0);
  EXPECT_LT(mag_norm / mags, 200.0);
  EXPECT_TRUE(temp) << "extended mode carries the die temperature";
  // The newest sample is from the last few milliseconds of the host's clock (not the cube's, which
  // is 123 s off): the margin is for scheduling, scaled.
  const double age_ms = static_cast<double>(protocol::host_now_ns() - newest) * 1e-6;
  EXPECT_GT(age_ms, -1.0);
  EXPECT_LT(age_ms, test::scaled(100.0));
}

TEST(Loopback, RestartedCubeIsReboundWithin1s) {
  // The restarted cube comes back on its port. A port of this process's own, outside the
  // auto-assigned 51730..51745, so that a parallel test cannot take it during the restart.
  auto p = sim_params(5);
  p.port = static_cast<uint16_t>(52000 + getpid() % 4000);
  auto sim = start_sim(p);
  auto cp = client_params(p.device_id);
  cp.targets.extra.push_back({0x7F000001, p.port});
  DeviceClient client(cp);
  ASSERT_EQ(client.connect(scaled(2000ms)), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(client.wait_for([](const auto& s) { return s.imu_samples > 500; }, scaled(3000ms)));

  sim.reset();  // power cut
  // Lost after the client's streaming lost timeout; the rest of the second is margin.
  ASSERT_TRUE(client.wait_for([](const auto& s) { return s.state == LinkState::kLost; },
                              cp.streaming_lost_timeout + scaled(750ms)));
  std::this_thread::sleep_for(300ms);

  sim = start_sim(p);
  // The lost client re-binds every rebind_period: back within that plus a margin for the new
  // boot's Hello, Check and Start (scaled): 1 s on an idle machine.
  const auto rebound_within = cp.rebind_period + scaled(900ms);
  const auto restarted = std::chrono::steady_clock::now();
  const uint64_t before = client.stats().imu_samples;
  ASSERT_TRUE(client.wait_for(
      [&](const auto& s) {
        return s.state == LinkState::kStreaming && s.imu_samples > before + 10;
      },
      rebound_within))
      << "not streaming again within 1 s; state " << protocol::to_string(client.stats().state);
  const auto took = std::chrono::steady_clock::now() - restarted;
  EXPECT_LT(took, rebound_within);
  const auto st = client.stats();
  EXPECT_EQ(st.reboots_seen, 1u);
  EXPECT_GE(st.rebinds, 1u);
  EXPECT_TRUE(wait_for_state(*sim, wire::SessionState::kStreamingNormal));
}

TEST(Loopback, ASecondHostIsRejectedAndCannotHaltOrUnbind) {
  auto p = sim_params(6);
  auto sim = start_sim(p);
  DeviceClient owner(client_params(p.device_id));
  ASSERT_EQ(owner.connect(scaled(2000ms)), ConnectResult::kConnected);
  owner.start(StreamMode::kNormal);
  ASSERT_TRUE(owner.wait_for([](const auto& s) { return s.state == LinkState::kStreaming; },
                             scaled(2000ms)));

  DeviceClient intruder(client_params(p.device_id));
  EXPECT_EQ(intruder.connect(scaled(1500ms)), ConnectResult::kRejected);
  EXPECT_EQ(intruder.stats().state, LinkState::kRejected);
  intruder.stop();

  // Raw Halt and Terminate from another socket on the same machine: ignored.
  protocol::UdpSocket raw;
  uint8_t buf[wire::kMaxDatagram];
  for (wire::Type t : {wire::Type::kHalt, wire::Type::kTerminate}) {
    wire::Packet cmd;
    cmd.header.type = t;
    const size_t n = wire::encode(cmd, buf, sizeof buf);
    for (int i = 0; i < 3; ++i) raw.send_to({0x7F000001, sim->port()}, buf, n);
  }
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(sim->state(), wire::SessionState::kStreamingNormal);
  EXPECT_EQ(owner.stats().state, LinkState::kStreaming);
  uint8_t rx[wire::kMaxDatagram];
  fw::Endpoint from;
  EXPECT_EQ(raw.receive(rx, sizeof rx, &from), 0u) << "the device answered an ignored command";

  // The owner can.
  owner.halt();
  EXPECT_TRUE(
      owner.wait_for([](const auto& s) { return s.state == LinkState::kHalted; }, scaled(1000ms)));
  owner.terminate();
  EXPECT_TRUE(owner.wait_for([](const auto& s) { return s.state == LinkState::kTerminated; },
                             scaled(1000ms)));
  EXPECT_TRUE(wait_for_state(*sim, wire::SessionState::kUnbound));
}

TEST(Loopback, DeviceFaultsReachTheUser) {
  auto p = sim_params(7);
  p.imu_missing = true;
  auto sim = start_sim(p);
  DeviceClient client(client_params(p.device_id));
  ASSERT_EQ(client.connect(scaled(2000ms)), ConnectResult::kConnected);
  ASSERT_TRUE(client.wait_for([](const auto& s) { return s.has_error; }, scaled(2000ms)));
  const auto st = client.stats();
  EXPECT_EQ(st.last_error.code, wire::ErrorCode::kImuMissing);
  EXPECT_NE(st.last_error_text.find("WHO_AM_I"), std::string::npos) << st.last_error_text;
  EXPECT_NE(st.device.hello.faults & wire::kFaultImuMissing, 0);
}

TEST(Loopback, OnDeviceGyroCalibrationAtRest) {
  auto p = sim_params(8, "rest");
  auto sim = start_sim(p);
  DeviceClient client(client_params(p.device_id));
  ASSERT_EQ(client.connect(scaled(2000ms)), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  client.request_calibration(wire::CalibrationKind::kGyroBias, 1000);
  ASSERT_TRUE(client.wait_for(
      [](const auto& s) { return s.calibration.phase == protocol::CalibrationPhase::kDone; },
      scaled(3000ms)))
      << protocol::to_string(client.stats().calibration.phase);
  // The measured bias is the simulator's drawn bias (within noise and the 0.06 °/s LSB).
  const auto c = client.stats().calibration;
  const Eigen::Vector3d bias = sim->cube().imu_simulator().errors().constants().gyro_bias_rad_s;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.values[i], bias[i], 0.003) << "axis " << i;
  EXPECT_LT(c.spread, 0.02f);
  // Streaming went on meanwhile.
  EXPECT_EQ(client.stats().state, LinkState::kStreaming);
}

TEST(Loopback, DebugModeAddsDebugPacketsAndTheAuxiliaryChannel) {
  auto p = sim_params(9);
  auto sim = start_sim(p);
  DeviceClient client(client_params(p.device_id));
  ASSERT_EQ(client.connect(scaled(2000ms)), ConnectResult::kConnected);
  client.start(StreamMode::kDebug);
  ASSERT_TRUE(client.wait_for([](const auto& s) { return s.debug_packets >= 5; }, scaled(2000ms)));
  const auto st = client.stats();
  EXPECT_GT(st.last_debug.loop_mean_us, 0u);
  EXPECT_GT(st.last_debug.adc_reads, 0u);
  // Mux channel 3 is read in extended and debug mode: a fixed mid-scale reference (1.6 V).
  protocol::ForceSample f;
  int aux = 0;
  double aux_volts = 0;
  while (client.pop_force(f)) {
    if (f.channel == 3) {
      ++aux;
      aux_volts += f.volts;
    }
  }
  ASSERT_GT(aux, 10);
  EXPECT_NEAR(aux_volts / aux, 1.6, 0.05);
}

TEST(Loopback, AHaltedCubeStaysBoundAndResumes) {
  auto p = sim_params(10);
  auto sim = start_sim(p);
  DeviceClient client(client_params(p.device_id));
  ASSERT_EQ(client.connect(scaled(2000ms)), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(client.wait_for([](const auto& s) { return s.imu_samples > 100; }, scaled(2000ms)));
  client.halt();
  ASSERT_TRUE(
      client.wait_for([](const auto& s) { return s.state == LinkState::kHalted; }, scaled(1000ms)));
  const uint64_t at_halt = client.stats().imu_samples;
  // Halted for longer than the streaming lost timeout: status packets keep it alive.
  std::this_thread::sleep_for(1500ms);
  auto st = client.stats();
  EXPECT_EQ(st.state, LinkState::kHalted);
  EXPECT_LE(st.imu_samples, at_halt + 8) << "samples kept coming after the halt";
  EXPECT_TRUE(st.has_status);
  EXPECT_TRUE(wait_for_state(*sim, wire::SessionState::kHalted));
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(client.wait_for([&](const auto& s) { return s.imu_samples > at_halt + 200; },
                              scaled(1000ms)));
  EXPECT_EQ(client.stats().times_lost, 0u);
}

}  // namespace
}  // namespace cubexr::integration

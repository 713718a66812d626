// DeviceClient against the scripted fake device over real loopback UDP.
#include <gtest/gtest.h>
#include <spdlog/cfg/env.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "core/protocol/device_client.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"
#include "tests/protocol/fake_device.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::protocol {
namespace {

using std::chrono::milliseconds;
using test::scaled;
using testing::FakeDevice;
using testing::FakeDeviceParams;

DeviceClientParams params_for(const FakeDevice& device) {
  DeviceClientParams params;
  params.device = "a4cf12f0e1d2";  // FakeDeviceParams' default id
  params.targets.interface_broadcasts = false;
  params.targets.limited_broadcast = false;
  params.targets.loopback_ports = false;
  params.targets.extra = {device.endpoint()};
  params.bind = fw::Endpoint{kLoopbackIp, 0};
  params.discovery_period = milliseconds(100);
  params.stats_period = milliseconds(20);
  return params;
}

// Drains the client's queues in the background, as the fusion thread would.
class Consumer {
 public:
  explicit Consumer(DeviceClient& client) : client_(client), thread_([this] { run(); }) {}
  ~Consumer() {
    running_ = false;
    thread_.join();
  }
  uint64_t imu() const { return imu_count_; }
  uint64_t force() const { return force_count_; }
  bool host_times_increasing() const { return increasing_; }
  bool device_times_increasing() const { return device_increasing_; }
  ImuSample last_imu() const {
    std::lock_guard lock(mutex_);
    return last_imu_;
  }
  ForceSample last_force(int channel) const {
    std::lock_guard lock(mutex_);
    return last_force_[channel];
  }
  int64_t max_device_time_us() const { return max_device_time_us_; }

 private:
  void run() {
    ImuSample imu;
    ForceSample force;
    int64_t previous_host_ns = 0;
    int64_t previous_device_us = -1;
    while (running_) {
      bool any = false;
      while (client_.pop_imu(imu)) {
        any = true;
        // Within one boot the device times must strictly increase; the host times follow them
        // (a clock-sync refit may move them by microseconds, never by a sample period).
        if (imu.device_time_us <= previous_device_us &&
            previous_device_us - imu.device_time_us < 1'000'000) {
          device_increasing_ = false;
        }
        if (previous_host_ns != 0 && imu.host_time_ns < previous_host_ns - 200'000 &&
            previous_device_us < imu.device_time_us) {
          increasing_ = false;
        }
        previous_host_ns = imu.host_time_ns;
        previous_device_us = imu.device_time_us;
        max_device_time_us_ = std::max<int64_t>(max_device_time_us_, imu.device_time_us);
        {
          std::lock_guard lock(mutex_);
          last_imu_ = imu;
        }
        ++imu_count_;
      }
      while (client_.pop_force(force)) {
        any = true;
        {
          std::lock_guard lock(mutex_);
          if (force.channel < 3) last_force_[force.channel] = force;
        }
        ++force_count_;
      }
      if (!any) std::this_thread::sleep_for(milliseconds(1));
    }
  }

  DeviceClient& client_;
  std::atomic<bool> running_{true};
  std::atomic<uint64_t> imu_count_{0};
  std::atomic<uint64_t> force_count_{0};
  std::atomic<bool> increasing_{true};
  std::atomic<bool> device_increasing_{true};
  std::atomic<int64_t> max_device_time_us_{0};
  mutable std::mutex mutex_;
  ImuSample last_imu_;
  ForceSample last_force_[3];
  std::thread thread_;
};

// SPDLOG_LEVEL=debug shows the client's state changes while debugging a test.
const bool kLogLevelsFromEnvironment = [] {
  spdlog::cfg::load_env_levels();
  return true;
}();

bool wait_state(DeviceClient& client, LinkState state, milliseconds timeout) {
  return client.wait_for([state](const DeviceClientStats& s) { return s.state == state; }, timeout);
}

TEST(DeviceClient, BindsStreamsAndDeliversSISamplesOnTheHostClock) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  EXPECT_EQ(device.state(), wire::SessionState::kBound);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  ASSERT_TRUE(client.wait_for([](const DeviceClientStats& s) { return s.imu_samples >= 1000; },
                              scaled(milliseconds(3000))));
  const int64_t now_ns = host_now_ns();
  const DeviceClientStats stats = client.stats();
  EXPECT_EQ(stats.device.id, "a4cf12f0e1d2");
  EXPECT_EQ(stats.device.endpoint, device.endpoint());
  EXPECT_EQ(stats.device.boot_id, device.boot_id());
  EXPECT_EQ(stats.lost, 0u);
  EXPECT_EQ(stats.duplicates, 0u);
  EXPECT_EQ(stats.malformed, 0u);
  EXPECT_EQ(stats.imu_overruns, 0u);
  EXPECT_GT(stats.force_samples, 0u);
  EXPECT_TRUE(stats.clock_synchronized);
  EXPECT_GT(stats.pongs_received, 0u);
  // Loopback: a sample waits for its batch (10 ms at most) plus scheduling (the margin, scaled).
  // It is measured and on the host clock (not seconds off); the figure is bench_loopback's.
  EXPECT_GT(stats.latency.count, 0u);
  EXPECT_LT(stats.latency.p50_us, 10'000.0 + scaled(5'000.0));
  EXPECT_GT(stats.latency.p50_us, -1'000.0);

  std::this_thread::sleep_for(milliseconds(50));
  const ImuSample imu = consumer.last_imu();
  EXPECT_NEAR(imu.acc_m_s2[2], 9.80665, 1e-9);  // the fake's +1 g on z at ±16 g
  // On the host clock: near now (the margin, for scheduling, scaled), not the device's clock.
  EXPECT_LT(std::abs(imu.host_time_ns - now_ns), scaled(100'000'000.0));
  EXPECT_TRUE(consumer.host_times_increasing());
  EXPECT_TRUE(consumer.device_times_increasing());
  EXPECT_GT(consumer.force(), 0u);
  EXPECT_NEAR(consumer.last_force(1).volts, 200 * 3.2 / 1023.0, 1e-9);

  client.stop();
  EXPECT_GE(device.received(wire::Type::kTerminate), 1);
  EXPECT_EQ(device.state(), wire::SessionState::kUnbound);
  EXPECT_EQ(client.state(), LinkState::kStopped);
}

TEST(DeviceClient, SendsKeepalivesAndPings) {
  FakeDevice device;
  DeviceClientParams params = params_for(device);
  params.keepalive_interval = milliseconds(100);
  params.ping_period = milliseconds(100);
  DeviceClient client(params);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  // Every 100 ms: at least 4 of each within 650 ms (a margin, scaled: the counts are the check).
  EXPECT_TRUE(test::eventually(
      [&] {
        const DeviceClientStats now = client.stats();
        return device.received(wire::Type::kKeepalive) >= 4 &&
               device.received(wire::Type::kPing) >= 4 && now.keepalives_sent >= 4 &&
               now.rtt.count >= 1;
      },
      scaled(milliseconds(650))));
  EXPECT_GE(device.received(wire::Type::kKeepalive), 4);
  EXPECT_GE(device.received(wire::Type::kPing), 4);
  const DeviceClientStats stats = client.stats();
  EXPECT_GE(stats.keepalives_sent, 4u);
  EXPECT_EQ(stats.state, LinkState::kBound);  // acks and pongs keep an idle link alive
  EXPECT_GE(stats.rtt.count, 1u);
}

TEST(DeviceClient, LostAfter250msOfSilenceAndResumesWhenDataReturns) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));

  // Lost once streaming_lost_timeout passed without a datagram: not before (the last datagram
  // may predate the silence a bit), and after it only by the I/O thread's reaction and the
  // stats publication (the margin, scaled).
  const milliseconds lost_timeout = params_for(device).streaming_lost_timeout;
  ASSERT_EQ(lost_timeout, milliseconds(250));  // the default this test is named after
  device.set_silent(true);
  const auto silence_start = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_state(client, LinkState::kLost, lost_timeout + scaled(milliseconds(750))));
  const auto detection = std::chrono::steady_clock::now() - silence_start;
  EXPECT_GE(detection, lost_timeout - milliseconds(20));
  EXPECT_LT(detection, lost_timeout + scaled(milliseconds(200)));
  EXPECT_EQ(client.stats().times_lost, 1u);

  device.set_silent(false);  // the same boot, still bound and streaming
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  const uint64_t before = client.stats().imu_samples;
  ASSERT_TRUE(
      client.wait_for([&](const DeviceClientStats& s) { return s.imu_samples > before + 200; },
                      scaled(milliseconds(2000))));
  EXPECT_EQ(client.stats().reboots_seen, 0u);
}

TEST(DeviceClient, RebindsAndRestartsWhenTheDeviceComesBackWithANewBootId) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kExtended);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  ASSERT_TRUE(client.wait_for([](const DeviceClientStats& s) { return s.imu_samples > 300; },
                              scaled(milliseconds(2000))));

  // The simulator dies and restarts: unbound, new boot id, sequence and clock from zero.
  device.set_silent(true);
  ASSERT_TRUE(wait_state(client, LinkState::kLost, scaled(milliseconds(1000))));
  device.restart(0x2002);
  device.set_silent(false);
  // The lost client re-binds every rebind_period: streaming again within that plus a margin for
  // the Hello, Check and Start (scaled).
  const milliseconds rebound_within = params_for(device).rebind_period + scaled(milliseconds(900));
  const auto back = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, rebound_within + milliseconds(500)));
  EXPECT_LT(std::chrono::steady_clock::now() - back, rebound_within);
  EXPECT_EQ(device.state(), wire::SessionState::kStreamingExtended);  // the mode is kept

  const uint64_t before = client.stats().imu_samples;
  ASSERT_TRUE(
      client.wait_for([&](const DeviceClientStats& s) { return s.imu_samples > before + 300; },
                      scaled(milliseconds(2000))));
  const DeviceClientStats stats = client.stats();
  EXPECT_EQ(stats.device.boot_id, 0x2002u);
  EXPECT_EQ(stats.reboots_seen, 1u);
  EXPECT_EQ(stats.rebinds, 1u);
  EXPECT_EQ(stats.times_lost, 1u);
  // The new boot's time base is fresh: samples are on the host clock again, near now.
  std::this_thread::sleep_for(milliseconds(30));
  EXPECT_LT(std::abs(consumer.last_imu().host_time_ns - host_now_ns()), scaled(100'000'000.0));
  EXPECT_LT(consumer.last_imu().device_time_us, 10'000'000);
}

TEST(DeviceClient, NoticesARebootWhileIdleFromItsRestartedSequence) {
  // Bound but not streaming: a rebooted device still answers pings, so the link never goes
  // quiet; its sequence starting over gives it away.
  FakeDevice device;
  DeviceClientParams params = params_for(device);
  params.ping_period = milliseconds(50);
  DeviceClient client(params);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  std::this_thread::sleep_for(milliseconds(300));
  device.restart(0x3003);
  ASSERT_TRUE(client.wait_for(
      [](const DeviceClientStats& s) {
        return s.device.boot_id == 0x3003 && s.state == LinkState::kBound;
      },
      scaled(milliseconds(1500))));
  EXPECT_EQ(device.state(), wire::SessionState::kBound);
  EXPECT_EQ(client.stats().reboots_seen, 1u);
}

TEST(DeviceClient, ReportsABindRejectedBecauseTheDeviceIsInUse) {
  FakeDevice device;
  device.set_reject_checks(true);
  DeviceClientParams params = params_for(device);
  params.rejected_retry_period = milliseconds(200);
  DeviceClient client(params);
  EXPECT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kRejected);
  const DeviceClientStats stats = client.stats();
  EXPECT_EQ(stats.state, LinkState::kRejected);
  EXPECT_NE(stats.problem.find("bound to another host"), std::string::npos) << stats.problem;

  // When the other host lets go, the retried Check binds.
  device.set_reject_checks(false);
  EXPECT_TRUE(wait_state(client, LinkState::kBound, scaled(milliseconds(1500))));
}

TEST(DeviceClient, NotFound) {
  UdpSocket nobody(UdpSocketParams{fw::Endpoint{kLoopbackIp, 0}, false, true, 0});
  DeviceClientParams params;
  params.targets.interface_broadcasts = false;
  params.targets.limited_broadcast = false;
  params.targets.loopback_ports = false;
  params.targets.extra = {nobody.local_endpoint()};
  params.bind = fw::Endpoint{kLoopbackIp, 0};
  DeviceClient client(params);
  EXPECT_EQ(client.connect(milliseconds(300)), ConnectResult::kNotFound);
  EXPECT_EQ(client.state(), LinkState::kDiscovering);
}

TEST(DeviceClient, SelectsByAddress) {
  FakeDevice device;
  DeviceClientParams params = params_for(device);
  params.device = to_string(device.endpoint());
  params.targets.extra.clear();  // the address alone is enough
  DeviceClient client(params);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  EXPECT_EQ(client.stats().device.device_id, 0xA4CF12F0E1D2u);
}

// Issue 19, bug 3: a configured id is a contract. The bound cube's simulator is killed and
// another cube is started at its address: the client says so and does not bind it (before, its
// Checks to the last address bound whatever answered there and held it), and binds the
// configured cube when that one answers again.
// Streaming from `device`; then its simulator killed and another cube (0000adf00003) started at
// its address, until that one has answered three of the client's probes of the address (one per
// rebind_period, 100 ms). Returns the Checks `device` had received before the swap.
int stream_then_replace(DeviceClient& client, FakeDevice& device) {
  EXPECT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  EXPECT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  device.set_silent(true);
  EXPECT_TRUE(wait_state(client, LinkState::kLost, scaled(milliseconds(1000))));
  device.restart_as(0x0000ADF00003, 0x5005);
  const int checks_before = device.received(wire::Type::kCheck);  // silent: none counted since
  device.set_silent(false);
  EXPECT_TRUE(client.wait_for([](const DeviceClientStats& s) { return s.other_device_hellos >= 3; },
                              scaled(milliseconds(2000))))
      << client.stats().other_device_hellos;
  return checks_before;
}

TEST(DeviceClient, RefusesAnotherDeviceAtItsAddressAndRebindsTheConfiguredOne) {
  FakeDevice device;  // a4cf12f0e1d2, the id params_for selects
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  const int checks_before = stream_then_replace(client, device);
  const DeviceClientStats refused = client.stats();
  EXPECT_EQ(refused.state, LinkState::kLost);
  EXPECT_EQ(device.received(wire::Type::kCheck), checks_before) << "a Check reached the other cube";
  EXPECT_EQ(device.state(), wire::SessionState::kUnbound);
  EXPECT_NE(refused.problem.find("0000adf00003"), std::string::npos) << refused.problem;
  EXPECT_NE(refused.problem.find("a4cf12f0e1d2"), std::string::npos) << refused.problem;
  EXPECT_EQ(refused.device.device_id, 0xA4CF12F0E1D2u);

  // The configured cube is back at the address: bound and streaming again.
  device.restart_as(0xA4CF12F0E1D2, 0x6006);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1500))));
  const DeviceClientStats back = client.stats();
  EXPECT_EQ(back.device.device_id, 0xA4CF12F0E1D2u);
  EXPECT_EQ(back.device.boot_id, 0x6006u);
  EXPECT_EQ(back.rebinds, 1u);
}

// With an address as device.id, too, the link stays with the device it bound: the tracker's
// calibration and state are that cube's. Another cube at the address is reported, not bound.
TEST(DeviceClient, AnAddressSelectorStaysWithTheDeviceItBound) {
  FakeDevice device;
  DeviceClientParams params = params_for(device);
  params.device = to_string(device.endpoint());
  params.targets.extra.clear();
  DeviceClient client(params);
  Consumer consumer(client);
  const int checks_before = stream_then_replace(client, device);
  const DeviceClientStats stats = client.stats();
  EXPECT_EQ(device.received(wire::Type::kCheck), checks_before) << "a Check reached the other cube";
  EXPECT_EQ(stats.state, LinkState::kLost);
  EXPECT_EQ(stats.device.device_id, 0xA4CF12F0E1D2u);
  EXPECT_EQ(device.state(), wire::SessionState::kUnbound);
  EXPECT_NE(stats.problem.find("stays with the device it bound first, a4cf12f0e1d2"),
            std::string::npos)
      << stats.problem;
}

// An address as device.id is the contract too: the same id answering elsewhere while the
// device at the address is silent (another test's simulator, a cloned cube) is not followed.
TEST(DeviceClient, AnAddressSelectorNeverMovesToItsIdAtAnotherAddress) {
  FakeDevice device;
  FakeDevice elsewhere;  // the same id, another port, in the discovery targets
  DeviceClientParams params = params_for(device);
  params.device = to_string(device.endpoint());
  params.targets.extra = {elsewhere.endpoint()};
  DeviceClient client(params);
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  device.set_silent(true);
  ASSERT_TRUE(wait_state(client, LinkState::kLost, scaled(milliseconds(1000))));
  const uint64_t seen = client.stats().duplicate_id_hellos;
  // The rediscovery (every rebind_period) reaches the other one, which answers.
  ASSERT_TRUE(client.wait_for(
      [&](const DeviceClientStats& s) { return s.duplicate_id_hellos >= seen + 3; },
      scaled(milliseconds(2000))));
  EXPECT_EQ(client.stats().state, LinkState::kLost);
  EXPECT_EQ(client.stats().device.endpoint, device.endpoint());
  EXPECT_EQ(elsewhere.received(wire::Type::kCheck), 0);
  EXPECT_EQ(elsewhere.state(), wire::SessionState::kUnbound);
  device.set_silent(false);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1500))));
  EXPECT_EQ(client.stats().device.endpoint, device.endpoint());
}

// Two cubes answer with one id (a cloned MAC, a simulator started twice): one is bound and kept,
// the other's answers are counted (and logged) and never make the client switch to it.
TEST(DeviceClient, TwoDevicesWithOneIdBindOneAndKeepIt) {
  FakeDevice first;
  FakeDevice second;  // the same id (FakeDeviceParams' default), another port
  DeviceClientParams params = params_for(first);
  params.targets.extra = {first.endpoint(), second.endpoint()};
  DeviceClient client(params);
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  ASSERT_TRUE(client.wait_for([](const DeviceClientStats& s) { return s.duplicate_id_hellos >= 1; },
                              scaled(milliseconds(1000))));
  const fw::Endpoint bound = client.stats().device.endpoint;
  ASSERT_TRUE(bound == first.endpoint() || bound == second.endpoint()) << to_string(bound);
  FakeDevice& chosen = bound == first.endpoint() ? first : second;
  FakeDevice& other = bound == first.endpoint() ? second : first;
  // A while later: still the same one, streaming; the other was never bound.
  const uint64_t before = client.stats().imu_samples;
  ASSERT_TRUE(
      client.wait_for([&](const DeviceClientStats& s) { return s.imu_samples > before + 300; },
                      scaled(milliseconds(2000))));
  const DeviceClientStats stats = client.stats();
  EXPECT_EQ(stats.device.endpoint, bound);
  EXPECT_EQ(stats.state, LinkState::kStreaming);
  EXPECT_EQ(chosen.state(), wire::SessionState::kStreamingNormal);
  EXPECT_EQ(other.state(), wire::SessionState::kUnbound);
  EXPECT_EQ(other.received(wire::Type::kCheck), 0);
  EXPECT_EQ(stats.rebinds, 0u);
}

TEST(DeviceClient, RejectsAMeaninglessSelector) {
  DeviceClientParams params;
  params.device = "not a device!";
  EXPECT_THROW(DeviceClient{params}, std::invalid_argument);
}

TEST(DeviceClient, MalformedAndForeignDatagramsAreCountedNotFatal) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));

  // A valid status, then damaged copies of it.
  wire::Packet status;
  status.header.type = wire::Type::kStatus;
  status.header.flags = wire::kFlagFromDevice;
  status.payload.status.state = wire::SessionState::kStreamingNormal;
  std::vector<uint8_t> good(wire::kMaxDatagram);
  good.resize(wire::encode(status, good.data(), good.size()));
  ASSERT_FALSE(good.empty());
  std::vector<uint8_t> bad_crc = good;
  bad_crc.back() ^= 0xFF;
  std::vector<uint8_t> bad_magic = good;
  bad_magic[0] = 'Z';
  const std::vector<uint8_t> truncated(good.begin(), good.begin() + 10);
  const std::vector<uint8_t> oversize(1100, 0x43);
  const std::vector<uint8_t> garbage = {0xde, 0xad, 0xbe, 0xef, 1,  2,  3,  4,  5,  6,  7,  8,
                                        9,    10,   11,   12,   13, 14, 15, 16, 17, 18, 19, 20};
  for (const auto& datagram : {bad_crc, bad_magic, truncated, oversize, garbage}) {
    device.send_raw(datagram);
  }
  // A well-formed batch from a stranger.
  UdpSocket stranger(UdpSocketParams{fw::Endpoint{kLoopbackIp, 0}, false, true, 0});
  wire::Packet batch;
  batch.header.type = wire::Type::kImuBatch;
  batch.header.flags = wire::kFlagFromDevice;
  batch.payload.imu.count = 1;
  std::vector<uint8_t> batch_bytes(wire::kMaxDatagram);
  batch_bytes.resize(wire::encode(batch, batch_bytes.data(), batch_bytes.size()));
  stranger.send_to(client.local_endpoint(), batch_bytes.data(), batch_bytes.size());

  ASSERT_TRUE(
      client.wait_for([](const DeviceClientStats& s) { return s.malformed >= 5 && s.foreign >= 1; },
                      scaled(milliseconds(1000))));
  const DeviceClientStats stats = client.stats();
  const auto dropped = [&](wire::DecodeError e) {
    return stats.decode.dropped[static_cast<size_t>(e)];
  };
  EXPECT_EQ(dropped(wire::DecodeError::kBadCrc), 1u);
  EXPECT_EQ(dropped(wire::DecodeError::kBadMagic), 2u);  // the garbage too
  EXPECT_EQ(dropped(wire::DecodeError::kTruncated), 1u);
  EXPECT_EQ(dropped(wire::DecodeError::kOversize), 1u);
  const uint64_t before = stats.imu_samples;
  ASSERT_TRUE(
      client.wait_for([&](const DeviceClientStats& s) { return s.imu_samples > before + 200; },
                      scaled(milliseconds(1000))));
  EXPECT_EQ(client.state(), LinkState::kStreaming);
}

TEST(DeviceClient, CountsDuplicatesAndDropsTheirSamples) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  device.duplicate_next();
  ASSERT_TRUE(client.wait_for([](const DeviceClientStats& s) { return s.duplicates >= 1; },
                              scaled(milliseconds(1000))));
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_EQ(client.stats().duplicates, 1u);
  EXPECT_EQ(client.stats().lost, 0u);
  EXPECT_TRUE(consumer.device_times_increasing());
}

TEST(DeviceClient, KeepsTheDevicesErrorReports) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  device.send_error(wire::ErrorCode::kImuMissing, 0, "IMU missing: WHO_AM_I read 0x00");
  ASSERT_TRUE(client.wait_for([](const DeviceClientStats& s) { return s.errors_received >= 1; },
                              scaled(milliseconds(1000))));
  const DeviceClientStats stats = client.stats();
  EXPECT_EQ(stats.last_error_text, "IMU missing: WHO_AM_I read 0x00");
  EXPECT_EQ(stats.last_error.code, wire::ErrorCode::kImuMissing);
}

TEST(DeviceClient, HaltStaysConnectedAndStartResumes) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  client.halt();
  ASSERT_TRUE(wait_state(client, LinkState::kHalted, scaled(milliseconds(1000))));
  EXPECT_EQ(device.state(), wire::SessionState::kHalted);
  // Halted devices only send 1 Hz status: that is not a loss.
  std::this_thread::sleep_for(milliseconds(600));
  EXPECT_EQ(client.state(), LinkState::kHalted);
  EXPECT_EQ(client.stats().times_lost, 0u);
  client.start(StreamMode::kDebug);
  ASSERT_TRUE(wait_state(client, LinkState::kStreaming, scaled(milliseconds(1000))));
  EXPECT_EQ(device.state(), wire::SessionState::kStreamingDebug);
}

TEST(DeviceClient, TerminateThenConnectAgain) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.terminate();
  ASSERT_TRUE(wait_state(client, LinkState::kTerminated, scaled(milliseconds(1000))));
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_EQ(device.state(), wire::SessionState::kUnbound);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  EXPECT_EQ(device.state(), wire::SessionState::kBound);
}

TEST(DeviceClient, CalibrationProgressReachesTheCallback) {
  FakeDevice device;
  DeviceClient client(params_for(device));
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  std::atomic<bool> done{false};
  client.request_calibration(wire::CalibrationKind::kGyroBias, 500,
                             [&](const CalibrationStatus& status) {
                               if (status.phase == CalibrationPhase::kDone) done = true;
                             });
  ASSERT_TRUE(client.wait_for(
      [](const DeviceClientStats& s) { return s.calibration.phase == CalibrationPhase::kDone; },
      scaled(milliseconds(1000))));
  EXPECT_TRUE(done);
  EXPECT_FLOAT_EQ(client.stats().calibration.values[0], 0.01f);
}

TEST(DeviceClient, UnwrapsTheDeviceClockAcrossItsWrap) {
  FakeDeviceParams fake;
  fake.device_time_start_us = 0xFFFFFFFFu - 300'000;  // wraps 0.3 s after start
  FakeDevice device(fake);
  DeviceClient client(params_for(device));
  Consumer consumer(client);
  ASSERT_EQ(client.connect(scaled(milliseconds(2000))), ConnectResult::kConnected);
  client.start(StreamMode::kNormal);
  ASSERT_TRUE(client.wait_for([](const DeviceClientStats& s) { return s.imu_samples > 800; },
                              scaled(milliseconds(3000))));
  std::this_thread::sleep_for(milliseconds(30));
  EXPECT_GT(consumer.max_device_time_us(), int64_t{1} << 32);
  EXPECT_TRUE(consumer.device_times_increasing());
  EXPECT_TRUE(consumer.host_times_increasing());
  EXPECT_EQ(client.stats().lost, 0u);
  EXPECT_LT(std::abs(consumer.last_imu().host_time_ns - host_now_ns()), scaled(100'000'000.0));
}

}  // namespace
}  // namespace cubexr::protocol

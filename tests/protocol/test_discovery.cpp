#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

#include "core/protocol/discovery.hpp"
#include "core/protocol/endpoint.hpp"
#include "tests/protocol/fake_device.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::protocol {
namespace {

using testing::FakeDevice;
using testing::FakeDeviceParams;

// Only the given fakes: no broadcasts, no default loopback ports (other tests and simulators
// may be running there).
DiscoveryParams only(std::vector<fw::Endpoint> targets, int timeout_ms = 300) {
  DiscoveryParams params;
  params.targets.interface_broadcasts = false;
  params.targets.limited_broadcast = false;
  params.targets.loopback_ports = false;
  params.targets.extra = std::move(targets);
  params.timeout = std::chrono::milliseconds(timeout_ms);
  params.bind = fw::Endpoint{kLoopbackIp, 0};
  return params;
}

TEST(DiscoveryTargets, DefaultsCoverBroadcastAndTheSimulatorPorts) {
  DiscoveryTargets targets;
  targets.extra.push_back({0x0A000001, 9999});
  targets.extra.push_back({0x0A000001, 9999});  // deduplicated
  const auto endpoints = discovery_endpoints(targets);
  const auto has = [&](fw::Endpoint e) {
    return std::find(endpoints.begin(), endpoints.end(), e) != endpoints.end();
  };
  EXPECT_TRUE(has({kBroadcastIp, wire::kDefaultDevicePort}));
  for (uint16_t i = 0; i < 16; ++i) {
    EXPECT_TRUE(has({kLoopbackIp, static_cast<uint16_t>(wire::kDefaultDevicePort + i)}));
  }
  EXPECT_FALSE(has({kLoopbackIp, static_cast<uint16_t>(wire::kDefaultDevicePort + 16)}));
  EXPECT_EQ(std::count(endpoints.begin(), endpoints.end(), fw::Endpoint{0x0A000001, 9999}), 1);
}

TEST(Discovery, FindsEveryDeviceWithItsHelloFields) {
  FakeDeviceParams first_params;
  first_params.device_id = 0x112233445566;
  FakeDeviceParams second_params;
  second_params.device_id = 0xAABBCCDDEEFF;
  second_params.imu_rate_hz = 500;
  FakeDevice first(first_params);
  FakeDevice second(second_params);
  const auto devices = discover(only({first.endpoint(), second.endpoint()}));
  ASSERT_EQ(devices.size(), 2u);  // each answered three times: deduplicated
  const auto by_id = [&](uint64_t id) {
    return *std::find_if(devices.begin(), devices.end(),
                         [&](const DiscoveredDevice& d) { return d.device_id == id; });
  };
  const DiscoveredDevice a = by_id(0x112233445566);
  EXPECT_EQ(a.id, "112233445566");
  EXPECT_EQ(a.endpoint, first.endpoint());
  EXPECT_EQ(a.category, wire::Category::kInstrumentedObject);
  EXPECT_EQ(a.state, wire::SessionState::kUnbound);
  EXPECT_EQ(a.firmware, "1.2.3");
  EXPECT_EQ(a.name, "fake-cube");
  EXPECT_EQ(a.hello.accel_fs_g, 16);
  EXPECT_EQ(by_id(0xAABBCCDDEEFF).hello.imu_rate_hz, 500);
}

TEST(Discovery, FiltersByCategory) {
  FakeDeviceParams hand_params;
  hand_params.device_id = 0x1;
  hand_params.category = wire::Category::kHandTracker;
  FakeDevice cube;
  FakeDevice hand(hand_params);
  DiscoveryParams params = only({cube.endpoint(), hand.endpoint()});
  params.category = wire::Category::kHandTracker;
  const auto devices = discover(params);
  ASSERT_EQ(devices.size(), 1u);
  EXPECT_EQ(devices[0].category, wire::Category::kHandTracker);
}

TEST(Discovery, StopsEarlyAfterNDevices) {
  FakeDevice cube;
  DiscoveryParams params = only({cube.endpoint()}, 2000);
  params.stop_after = 1;
  const auto start = std::chrono::steady_clock::now();
  const auto devices = discover(params);
  EXPECT_EQ(devices.size(), 1u);
  // It returned on the answer, before its timeout (which it would otherwise wait in full).
  EXPECT_LT(std::chrono::steady_clock::now() - start, params.timeout);
}

// Two cubes answering with one id (issue 19): both answers are kept and the id is named once,
// with both addresses; a single answer per id is no duplicate.
TEST(Discovery, NamesAnIdThatAnswersFromTwoAddresses) {
  FakeDevice first;
  FakeDevice second;  // the same default id
  FakeDeviceParams other_params;
  other_params.device_id = 0x0000ADF00003;
  FakeDevice other(other_params);
  const auto devices = discover(only({first.endpoint(), second.endpoint(), other.endpoint()}, 300));
  ASSERT_EQ(devices.size(), 3u);
  const std::vector<DuplicateId> duplicates = duplicate_ids(devices);
  ASSERT_EQ(duplicates.size(), 1u);
  EXPECT_EQ(duplicates[0].device_id, 0xA4CF12F0E1D2u);
  ASSERT_EQ(duplicates[0].endpoints.size(), 2u);
  EXPECT_NE(duplicates[0].endpoints[0], duplicates[0].endpoints[1]);
  for (const fw::Endpoint& e : duplicates[0].endpoints) {
    EXPECT_TRUE(e == first.endpoint() || e == second.endpoint()) << to_string(e);
  }
  EXPECT_TRUE(duplicate_ids({devices[0], devices[0]}).empty());  // one address, twice
}

TEST(DiscoveryTargets, AreDescribedForTheLog) {
  DiscoveryTargets targets;
  targets.extra = {fw::Endpoint{0x0A000007, 51730}};
  EXPECT_EQ(describe_targets(targets),
            "interface broadcasts, 255.255.255.255:51730, 127.0.0.1:51730-51745, 10.0.0.7:51730");
  DiscoveryTargets none;
  none.interface_broadcasts = none.limited_broadcast = none.loopback_ports = false;
  EXPECT_EQ(describe_targets(none), "nowhere");
}

TEST(Discovery, ReturnsAtTheTimeoutWhenNobodyAnswers) {
  UdpSocket nobody(UdpSocketParams{fw::Endpoint{kLoopbackIp, 0}, false, true, 0});
  const auto start = std::chrono::steady_clock::now();
  const auto devices = discover(only({nobody.local_endpoint()}, 200));
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_TRUE(devices.empty());
  // Not before its timeout; after it only by the time to return (the margin, scaled).
  EXPECT_GE(elapsed, std::chrono::milliseconds(195));
  EXPECT_LT(elapsed, std::chrono::milliseconds(200) + test::scaled(std::chrono::milliseconds(400)));
}

}  // namespace
}  // namespace cubexr::protocol

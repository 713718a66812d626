#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <system_error>
#include <vector>

#include "core/protocol/endpoint.hpp"
#include "core/protocol/network_interfaces.hpp"
#include "core/protocol/udp_socket.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::protocol {
namespace {

UdpSocketParams loopback(uint16_t port = 0) {
  UdpSocketParams params;
  params.bind = fw::Endpoint{kLoopbackIp, port};
  return params;
}

TEST(UdpSocket, BindsAnEphemeralPortAndReportsIt) {
  UdpSocket socket(loopback());
  EXPECT_NE(socket.port(), 0);
  EXPECT_EQ(socket.local_endpoint().ip, kLoopbackIp);
  EXPECT_GE(socket.fd(), 0);
  EXPECT_GT(socket.receive_buffer_bytes(), 0);
}

TEST(UdpSocket, SendsAndReceivesWithTheSenderEndpoint) {
  UdpSocket a(loopback());
  UdpSocket b(loopback());
  const uint8_t message[] = {1, 2, 3, 4, 5};
  ASSERT_TRUE(a.send_to(b.local_endpoint(), message, sizeof(message)));
  uint8_t buffer[64];
  fw::Endpoint from;
  const ReceiveResult result =
      b.receive(buffer, sizeof(buffer), &from, std::chrono::milliseconds(500));
  ASSERT_EQ(result.status, ReceiveStatus::kDatagram);
  EXPECT_EQ(result.length, sizeof(message));
  EXPECT_EQ(std::memcmp(buffer, message, sizeof(message)), 0);
  EXPECT_EQ(from, a.local_endpoint());
}

TEST(UdpSocket, ReceiveTimesOut) {
  UdpSocket socket(loopback());
  uint8_t buffer[16];
  const auto start = std::chrono::steady_clock::now();
  const ReceiveResult result =
      socket.receive(buffer, sizeof(buffer), nullptr, std::chrono::milliseconds(50));
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(result.status, ReceiveStatus::kTimeout);
  // Not before the timeout; after it only by the time to return (the margin, scaled).
  EXPECT_GE(elapsed, std::chrono::milliseconds(45));
  EXPECT_LT(elapsed, std::chrono::milliseconds(50) + test::scaled(std::chrono::milliseconds(450)));
  // The HAL form never blocks.
  EXPECT_EQ(socket.receive(buffer, sizeof(buffer), nullptr), 0u);
}

TEST(UdpSocket, ReportsTheFullLengthOfAnOversizeDatagram) {
  UdpSocket a(loopback());
  UdpSocket b(loopback());
  const std::vector<uint8_t> big(2000, 0xAB);
  ASSERT_TRUE(a.send_to(b.local_endpoint(), big.data(), big.size()));
  uint8_t buffer[100];
  ASSERT_TRUE(b.wait_readable(std::chrono::milliseconds(500)));
  const ReceiveResult result =
      b.receive(buffer, sizeof(buffer), nullptr, std::chrono::milliseconds(0));
  EXPECT_EQ(result.status, ReceiveStatus::kTruncated);
  EXPECT_EQ(result.length, 2000u);
}

TEST(UdpSocket, WorksThroughTheHalInterface) {
  UdpSocket device_socket(loopback());
  UdpSocket host(loopback());
  fw::DatagramSocket& hal = device_socket;
  const uint8_t ping[] = {42};
  ASSERT_TRUE(host.send_to(device_socket.local_endpoint(), ping, 1));
  ASSERT_TRUE(device_socket.wait_readable(std::chrono::milliseconds(500)));
  uint8_t buffer[8];
  fw::Endpoint from;
  ASSERT_EQ(hal.receive(buffer, sizeof(buffer), &from), 1u);
  EXPECT_EQ(from, host.local_endpoint());
  EXPECT_TRUE(hal.send_to(from, buffer, 1));
}

TEST(UdpSocket, BindErrorsThrowWithTheErrnoText) {
  UdpSocketParams exclusive = loopback();
  exclusive.reuse_address = false;
  UdpSocket first(exclusive);
  exclusive.bind.port = first.port();
  try {
    UdpSocket second(exclusive);
    FAIL() << "binding a used port succeeded";
  } catch (const std::system_error& error) {
    EXPECT_EQ(error.code().value(), EADDRINUSE);
    EXPECT_NE(std::string(error.what()).find(std::to_string(first.port())), std::string::npos);
  }
  UdpSocketParams foreign;
  foreign.bind = fw::Endpoint{0x01020304, 0};  // not an address of this machine
  EXPECT_THROW(UdpSocket{foreign}, std::system_error);
}

TEST(UdpSocket, MovesOwnership) {
  UdpSocket a(loopback());
  const int fd = a.fd();
  UdpSocket b(std::move(a));
  EXPECT_EQ(b.fd(), fd);
  EXPECT_EQ(a.fd(), -1);  // NOLINT(bugprone-use-after-move): checking the moved-from state
}

TEST(NetworkInterfaces, ListsLoopback) {
  const auto interfaces = list_ipv4_interfaces();
  const bool has_loopback = std::any_of(interfaces.begin(), interfaces.end(), [](const auto& i) {
    return i.loopback && i.address == kLoopbackIp;
  });
  EXPECT_TRUE(has_loopback);
  for (const uint32_t broadcast : ipv4_broadcast_addresses()) {
    EXPECT_NE(broadcast, 0u);
    EXPECT_NE(broadcast >> 24, 127u);  // loopback has no broadcast address
  }
}

}  // namespace
}  // namespace cubexr::protocol

// Device discovery (seed Fig. 3.1): a Discover to every target, Hellos collected until the
// timeout. Every device answers, bound or not; the Hello says whether it is free.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/protocol/udp_socket.hpp"
#include "firmware/core/hal.hpp"
#include "firmware/core/wire.hpp"

namespace cubexr::protocol {

// Where a Discover is sent.
struct DiscoveryTargets {
  // The broadcast address of every IPv4 interface that is up (getifaddrs), at device_port.
  bool interface_broadcasts = true;
  // 255.255.255.255 at device_port.
  bool limited_broadcast = true;
  // 127.0.0.1 at device_port … device_port + loopback_port_count − 1: where simulated cubes
  // live (one port each).
  bool loopback_ports = true;
  uint16_t device_port = wire::kDefaultDevicePort;
  uint16_t loopback_port_count = 16;
  // Further unicast or broadcast targets (e.g. a cube behind a router, a test's fake device).
  std::vector<fw::Endpoint> extra;
};

// The distinct endpoints a Discover goes to.
std::vector<fw::Endpoint> discovery_endpoints(const DiscoveryTargets& targets);
// Where discovery looks, in words for a log ("interface broadcasts, 255.255.255.255:51730,
// 127.0.0.1:51730-51745, 10.0.0.7:51730"); "nowhere" when every target is off.
std::string describe_targets(const DiscoveryTargets& targets);

// The devices that answered with one id from more than one address ("two cubes with one id":
// a cloned MAC, or a simulator started twice): each such id once, with every address, in the
// order they answered. Empty when every id answered from one address.
struct DuplicateId {
  uint64_t device_id = 0;
  std::vector<fw::Endpoint> endpoints;
};

struct DiscoveryParams {
  // Category asked for; kGeneral = every category. Hellos of other categories are dropped.
  wire::Category category = wire::Category::kGeneral;
  DiscoveryTargets targets;
  // discover() returns when this much time has passed (or earlier, see stop_after).
  std::chrono::milliseconds timeout{1000};
  // The request is sent this many times, evenly spread over the timeout, because UDP
  // broadcasts get lost (Wi-Fi sends them at the lowest rate, without retries).
  int sends = 3;
  // Return as soon as this many distinct devices answered; 0 = wait for the whole timeout.
  size_t stop_after = 0;
  // The local socket's address (port 0 = ephemeral).
  fw::Endpoint bind{0, 0};
};

struct DiscoveredDevice {
  std::string id;          // format_device_id(device_id): "a4cf12f0e1d2"
  uint64_t device_id = 0;  // the 48-bit MAC id
  wire::Category category = wire::Category::kInstrumentedObject;
  fw::Endpoint endpoint;  // where the Hello came from: the device's address and port
  wire::SessionState state = wire::SessionState::kUnbound;
  std::string firmware;  // "1.2.3"
  std::string name;
  wire::Hello hello;  // every field, full scales and rates included
};

// Whether a device of category `device` answers a request for `wanted`.
bool category_matches(wire::Category wanted, wire::Category device);

DiscoveredDevice make_discovered_device(const wire::Hello& hello, const fw::Endpoint& from);

// Encodes a Discover request into `out`; returns its length (0 when capacity is too small).
size_t encode_discover(wire::Category category, uint32_t seq, uint8_t* out, size_t capacity);

std::vector<DuplicateId> duplicate_ids(const std::vector<DiscoveredDevice>& devices);

// Runs one discovery on a socket of its own. Devices are deduplicated by id and endpoint and
// returned in the order they answered; one id answering from several addresses is logged as a
// warning (duplicate_ids) and every answer kept. Throws std::system_error only when no socket can be
// opened; unreachable targets are skipped.
std::vector<DiscoveredDevice> discover(const DiscoveryParams& params);

// The same on a caller's socket (datagrams that are not Hellos are skipped).
std::vector<DiscoveredDevice> discover(UdpSocket& socket, const DiscoveryParams& params);

}  // namespace cubexr::protocol

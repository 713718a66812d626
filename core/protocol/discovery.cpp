#include "core/protocol/discovery.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <string>

#include "core/protocol/core_log.hpp"
#include "core/protocol/device_id.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/protocol/network_interfaces.hpp"

namespace cubexr::protocol {

namespace {

void add_unique(std::vector<fw::Endpoint>* endpoints, const fw::Endpoint& endpoint) {
  if (std::find(endpoints->begin(), endpoints->end(), endpoint) == endpoints->end()) {
    endpoints->push_back(endpoint);
  }
}

std::string joined(const std::vector<std::string>& parts) {
  std::string text;
  for (const std::string& part : parts) text += (text.empty() ? "" : ", ") + part;
  return text;
}

}  // namespace

std::vector<fw::Endpoint> discovery_endpoints(const DiscoveryTargets& targets) {
  std::vector<fw::Endpoint> endpoints;
  if (targets.interface_broadcasts) {
    for (const uint32_t broadcast : ipv4_broadcast_addresses()) {
      add_unique(&endpoints, {broadcast, targets.device_port});
    }
  }
  if (targets.limited_broadcast) add_unique(&endpoints, {kBroadcastIp, targets.device_port});
  if (targets.loopback_ports) {
    for (uint32_t i = 0; i < targets.loopback_port_count; ++i) {
      const uint32_t port = targets.device_port + i;
      if (port > 65535) break;
      add_unique(&endpoints, {kLoopbackIp, static_cast<uint16_t>(port)});
    }
  }
  for (const fw::Endpoint& extra : targets.extra) add_unique(&endpoints, extra);
  return endpoints;
}

std::string describe_targets(const DiscoveryTargets& targets) {
  std::vector<std::string> parts;
  if (targets.interface_broadcasts) parts.emplace_back("interface broadcasts");
  if (targets.limited_broadcast) {
    parts.push_back(to_string(fw::Endpoint{kBroadcastIp, targets.device_port}));
  }
  if (targets.loopback_ports && targets.loopback_port_count > 0) {
    const uint32_t last = std::min<uint32_t>(
        65535u, uint32_t{targets.device_port} + targets.loopback_port_count - 1u);
    parts.push_back(to_string(fw::Endpoint{kLoopbackIp, targets.device_port}) +
                    (last > targets.device_port ? "-" + std::to_string(last) : ""));
  }
  for (const fw::Endpoint& extra : targets.extra) parts.push_back(to_string(extra));
  return parts.empty() ? "nowhere" : joined(parts);
}

std::vector<DuplicateId> duplicate_ids(const std::vector<DiscoveredDevice>& devices) {
  std::vector<DuplicateId> duplicates;
  for (size_t i = 0; i < devices.size(); ++i) {
    const uint64_t id = devices[i].device_id;
    const bool listed = std::any_of(duplicates.begin(), duplicates.end(),
                                    [&](const DuplicateId& d) { return d.device_id == id; });
    if (listed) continue;
    DuplicateId entry{id, {devices[i].endpoint}};
    for (size_t j = i + 1; j < devices.size(); ++j) {
      if (devices[j].device_id == id) add_unique(&entry.endpoints, devices[j].endpoint);
    }
    if (entry.endpoints.size() > 1) duplicates.push_back(std::move(entry));
  }
  return duplicates;
}

bool category_matches(wire::Category wanted, wire::Category device) {
  return wanted == wire::Category::kGeneral || wanted == device;
}

DiscoveredDevice make_discovered_device(const wire::Hello& hello, const fw::Endpoint& from) {
  DiscoveredDevice device;
  device.id = format_device_id(hello.device_id);
  device.device_id = hello.device_id;
  device.category = hello.category;
  device.endpoint = from;
  device.state = hello.state;
  device.firmware = firmware_version(hello);
  device.name = device_name(hello);
  device.hello = hello;
  return device;
}

size_t encode_discover(wire::Category category, uint32_t seq, uint8_t* out, size_t capacity) {
  wire::Packet packet;
  packet.header.type = wire::Type::kDiscover;
  packet.header.seq = seq;
  packet.header.time_us = static_cast<uint32_t>(host_now_ns() / 1000);
  packet.payload.discover = wire::Discover{category};
  return wire::encode(packet, out, capacity);
}

std::vector<DiscoveredDevice> discover(const DiscoveryParams& params) {
  UdpSocketParams socket_params;
  socket_params.bind = params.bind;
  socket_params.receive_buffer_bytes = 1 << 20;
  UdpSocket socket(socket_params);
  return discover(socket, params);
}

std::vector<DiscoveredDevice> discover(UdpSocket& socket, const DiscoveryParams& params) {
  using std::chrono::milliseconds;
  using std::chrono::nanoseconds;
  const std::vector<fw::Endpoint> targets = discovery_endpoints(params.targets);
  const int sends = std::max(params.sends, 1);
  const int64_t start_ns = host_now_ns();
  const int64_t timeout_ns = nanoseconds(params.timeout).count();
  const int64_t deadline_ns = start_ns + timeout_ns;
  const int64_t send_interval_ns = timeout_ns / sends;

  std::vector<DiscoveredDevice> devices;
  std::array<uint8_t, wire::kMaxDatagram> tx{};
  std::array<uint8_t, wire::kMaxDatagram> rx{};
  wire::Packet packet;
  uint32_t seq = 0;
  int sent_rounds = 0;
  int64_t next_send_ns = start_ns;

  for (;;) {
    const int64_t now_ns = host_now_ns();
    if (now_ns >= deadline_ns) break;
    if (sent_rounds < sends && now_ns >= next_send_ns) {
      const size_t len = encode_discover(params.category, seq++, tx.data(), tx.size());
      for (const fw::Endpoint& target : targets) {
        if (!socket.send_to(target, tx.data(), len)) {
          core_log().debug("discovery: sending to {} failed: {}", to_string(target),
                        std::strerror(socket.last_send_error()));
        }
      }
      ++sent_rounds;
      next_send_ns = start_ns + sent_rounds * send_interval_ns;
    }
    const int64_t wake_ns = sent_rounds < sends ? std::min(next_send_ns, deadline_ns) : deadline_ns;
    const auto wait =
        std::chrono::ceil<milliseconds>(nanoseconds(std::max<int64_t>(wake_ns - now_ns, 0)));
    fw::Endpoint from;
    const ReceiveResult result = socket.receive(rx.data(), rx.size(), &from, wait);
    if (result.status != ReceiveStatus::kDatagram) continue;
    if (wire::decode(rx.data(), result.length, &packet) != wire::DecodeError::kOk) continue;
    if (packet.header.type != wire::Type::kHello) continue;
    const wire::Hello& hello = packet.payload.hello;
    if (!category_matches(params.category, hello.category)) continue;
    const bool known = std::any_of(devices.begin(), devices.end(), [&](const DiscoveredDevice& d) {
      return d.device_id == hello.device_id && d.endpoint == from;
    });
    if (known) continue;
    devices.push_back(make_discovered_device(hello, from));
    core_log().debug("discovery: {} at {} ({})", devices.back().id, to_string(from),
                  availability_name(hello.state));
    if (params.stop_after > 0 && devices.size() >= params.stop_after) break;
  }
  for (const DuplicateId& duplicate : duplicate_ids(devices)) {
    std::vector<std::string> where;
    for (const fw::Endpoint& endpoint : duplicate.endpoints) where.push_back(to_string(endpoint));
    core_log().warn("discovery: {} devices answer with id {} (at {}): a cloned id, or a "
                    "simulator started twice; a client bound by this id takes the first",
                    duplicate.endpoints.size(), format_device_id(duplicate.device_id),
                    joined(where));
  }
  return devices;
}

}  // namespace cubexr::protocol

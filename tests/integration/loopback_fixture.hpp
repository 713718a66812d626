// Shared helpers of the loopback integration tests: simulated cubes with ids unique to this
// test process (ctest runs tests in parallel, and every test's discovery sees every cube on
// the machine), and a client bound to one of them.
#pragma once

#include <unistd.h>

#include <chrono>
#include <memory>
#include <thread>

#include "core/protocol/device_client.hpp"
#include "core/protocol/device_id.hpp"
#include "firmware/host/simulated_device.hpp"
#include "tests/support/time_scale.hpp"

namespace cubexr::integration {

// 02:xx:... locally administered; the process id keeps parallel tests apart.
inline uint64_t unique_device_id(int index) {
  return 0x020000000000ull | (static_cast<uint64_t>(getpid() & 0xFFFFFF) << 8) |
         static_cast<uint64_t>(index & 0xFF);
}

inline fwhost::SimulatedDeviceParams sim_params(int index, const char* motion = "slow") {
  fwhost::SimulatedDeviceParams p;
  p.device_id = unique_device_id(index);
  p.port = 0;  // the first free loopback port in 51730..51745
  p.cube.motion = motion;
  p.cube.seed = static_cast<uint64_t>(index + 1);
  return p;
}

inline std::unique_ptr<fwhost::SimulatedDevice> start_sim(const fwhost::SimulatedDeviceParams& p) {
  auto d = std::make_unique<fwhost::SimulatedDevice>(p);
  d->start();
  return d;
}

inline protocol::DeviceClientParams client_params(uint64_t device_id) {
  protocol::DeviceClientParams p;
  p.device = protocol::format_device_id(device_id);
  // Loopback only: the test's cubes live there, and the CI machine's LAN is not ours.
  p.targets.interface_broadcasts = false;
  p.targets.limited_broadcast = false;
  return p;
}

using namespace std::chrono_literals;

// The simulated board mirrors the firmware's session state after each loop pass, and the pass
// sends its answer before it ends: a client can hold the answer (Bound, the first sample) a
// moment before state() says so. Waits up to `timeout` (scaled: test::time_scale()) for it; true
// when it is `state`.
inline bool wait_for_state(const fwhost::SimulatedDevice& device, wire::SessionState state,
                           std::chrono::milliseconds timeout = 200ms) {
  const auto deadline = std::chrono::steady_clock::now() + test::scaled(timeout);
  while (device.state() != state && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  return device.state() == state;
}

}  // namespace cubexr::integration

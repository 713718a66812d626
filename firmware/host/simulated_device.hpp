// One simulated cube: the firmware core running on the simulated board in its own thread,
// talking real UDP. `cubexr sim`, the demo and the integration tests all use it, so they
// exercise exactly the path a real cube takes.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "core/protocol/udp_socket.hpp"
#include "core/sim/simulated_cube.hpp"
#include "firmware/core/firmware.hpp"
#include "firmware/host/mpu9250_chip.hpp"
#include "firmware/host/sim_board.hpp"

namespace cubexr::fwhost {

struct SimulatedDeviceParams {
  // The device id is its MAC; 02:... is a locally administered address.
  uint64_t device_id = 0x02CBE0000001ull;
  // Where the device listens. Port 0: the first free one of 51730..51745 (where discovery
  // looks on loopback).
  uint32_t bind_ip = 0x7F000001;
  uint16_t port = wire::kDefaultDevicePort;
  std::string name = "cubexr-sim";
  sim::SimulatedCube::Params cube;
  uint16_t imu_rate_hz = 1000;  // 1000 / (1 + SMPLRT_DIV): 1000, 500, 333, 250, 200, ...
  // The board's clock against the host's: a real cube's micros() starts at boot and its
  // crystal is off by tens of ppm.
  int64_t clock_offset_us = 123456789;
  double clock_drift_ppm = 25.0;
  double imu_oscillator_ppm = -40.0;  // the MPU-9250's own sample clock (datasheet: ±1 %)
  double imu_sample_jitter_us = 5.0;
  // Fault injection (tests, and showing the user what errors look like).
  bool imu_missing = false;
  bool mag_missing = false;
  // Time between firmware loop iterations. The real loop spins; 200 µs keeps the host's CPU
  // free while the FIFO (36 samples deep at 1 kHz) never fills.
  uint32_t loop_period_us = 200;
};

class SimulatedDevice {
 public:
  // Binds the socket (throws std::system_error when the port is taken, std::invalid_argument
  // for a bad motion or grip name). Does not start the firmware.
  explicit SimulatedDevice(const SimulatedDeviceParams& params);
  ~SimulatedDevice();
  SimulatedDevice(const SimulatedDevice&) = delete;
  SimulatedDevice& operator=(const SimulatedDevice&) = delete;

  void start();
  void stop();
  bool running() const { return running_.load(); }

  uint16_t port() const { return socket_->port(); }
  const SimulatedDeviceParams& params() const { return params_; }
  // Read from any thread (updated by the firmware thread every loop).
  wire::SessionState state() const { return state_.load(); }
  uint64_t imu_samples_sent() const { return imu_samples_.load(); }
  // The device id as the host prints it: 12 hex digits.
  std::string id_string() const;

  // Ground truth, for tests and the studio.
  const sim::SimulatedCube& cube() const { return *cube_; }
  double sim_time_s() const { return clock_.sim_time_s(); }
  // Host steady-clock time of simulation time 0: truth(t_s) is the cube at host time
  // sim_start_host_ns() + t_s * 1e9.
  int64_t sim_start_host_ns() const { return clock_.start_host_ns(); }

 private:
  void run();

  SimulatedDeviceParams params_;
  SimClock clock_;
  std::unique_ptr<sim::SimulatedCube> cube_;
  std::unique_ptr<protocol::UdpSocket> socket_;
  Mpu9250Chip chip_;
  SimGpio gpio_;
  SimAnalog analog_;
  SimBoardInfo board_;
  std::unique_ptr<fw::Firmware> firmware_;
  std::atomic<bool> running_{false};
  std::atomic<wire::SessionState> state_{wire::SessionState::kUnbound};
  std::atomic<uint64_t> imu_samples_{0};
  std::thread thread_;
};

}  // namespace cubexr::fwhost

// The simulated board: the HAL of firmware/core implemented on the host. The MPU-9250 is the
// register-level chip model, the FSRs are the simulator's force model read through the
// HCF4052B's select lines, the network is a real UDP socket.
#pragma once

#include <atomic>
#include <cstdint>

#include "core/protocol/udp_socket.hpp"
#include "core/sim/simulated_cube.hpp"
#include "firmware/core/hal.hpp"

namespace cubexr::fwhost {

// The board's micros(): the host's steady clock with an offset and a drift, so that a
// simulated cube's clock disagrees with the host's the way a real one does.
class SimClock final : public fw::Clock {
 public:
  SimClock(int64_t offset_us, double drift_ppm);
  uint32_t micros() override;
  // Seconds since the board was made: the simulation time the physics runs on.
  double sim_time_s() const;
  // The host steady-clock time of simulation time 0.
  int64_t start_host_ns() const { return start_ns_; }

 private:
  int64_t start_ns_;
  int64_t offset_us_;
  double rate_;
};

// The two select lines of the HCF4052B, remembered as the firmware drives them.
class SimGpio final : public fw::DigitalOutputs {
 public:
  SimGpio(uint8_t pin_a, uint8_t pin_b) : pin_a_(pin_a), pin_b_(pin_b) {}
  void write_pin(uint8_t pin, bool high) override;
  int mux_channel() const { return (a_ ? 1 : 0) + (b_ ? 2 : 0); }

 private:
  uint8_t pin_a_, pin_b_;
  bool a_ = false, b_ = false;
};

// A0 behind the multiplexer: the divider voltage of the selected FSR.
class SimAnalog final : public fw::AnalogInput {
 public:
  SimAnalog(sim::SimulatedCube& cube, const SimGpio& gpio, const SimClock& clock)
      : cube_(cube), gpio_(gpio), clock_(clock) {}
  uint16_t read_adc() override;

 private:
  sim::SimulatedCube& cube_;
  const SimGpio& gpio_;
  const SimClock& clock_;
};

class SimBoardInfo final : public fw::BoardInfo {
 public:
  SimBoardInfo(uint64_t device_id, uint32_t boot_id, const SimClock& clock)
      : device_id_(device_id), boot_id_(boot_id), clock_(clock) {}
  void mac_address(uint8_t out[6]) override;
  uint32_t boot_id() override { return boot_id_; }
  // A LiPo cell discharging from 4.15 V at ~0.2 V per hour of streaming.
  uint16_t battery_mv() override;
  int8_t wifi_rssi_dbm() override { return -48; }

 private:
  uint64_t device_id_;
  uint32_t boot_id_;
  const SimClock& clock_;
};

}  // namespace cubexr::fwhost

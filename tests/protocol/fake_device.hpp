// A scripted fake cube for the client tests: real UDP on loopback, answers built with the wire
// codec, its own minimal session logic (independent of firmware/core/session) so that a test
// can make it misbehave: stay silent, reject binds, restart with a new boot id, send garbage.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/protocol/udp_socket.hpp"
#include "firmware/core/hal.hpp"
#include "firmware/core/wire.hpp"

namespace cubexr::protocol::testing {

struct FakeDeviceParams {
  uint64_t device_id = 0xA4CF12F0E1D2;
  uint32_t boot_id = 0x1001;
  wire::Category category = wire::Category::kInstrumentedObject;
  // The device clock at start (set close to 2^32 to exercise the host's unwrap).
  uint32_t device_time_start_us = 0;
  double drift_ppm = 0;  // the device clock runs this much faster than the host's
  int imu_rate_hz = 1000;
  uint8_t imu_batch = 10;
  int force_rate_hz = 100;  // per channel, 3 channels
  uint8_t accel_fs_g = 16;
  uint16_t gyro_fs_dps = 2000;
};

class FakeDevice {
 public:
  explicit FakeDevice(const FakeDeviceParams& params = {});
  ~FakeDevice();

  fw::Endpoint endpoint() const { return {0x7F000001, socket_.port()}; }

  // Script.
  void set_silent(bool silent) { silent_ = silent; }
  void set_reject_checks(bool reject) { reject_checks_ = reject; }
  // Like a rebooted simulator: unbound, sequence and clock restarted, a new boot id.
  void restart(uint32_t new_boot_id);
  // Like another simulator started at this address after this one was killed: restarted, and
  // answering with another device id.
  void restart_as(uint64_t device_id, uint32_t new_boot_id);
  // A raw datagram to the bound host (or the last host that talked to us).
  void send_raw(const std::vector<uint8_t>& bytes);
  void send_error(wire::ErrorCode code, uint16_t detail, const std::string& text);
  // Sends the next stream datagram twice (a duplicate on the wire).
  void duplicate_next() { duplicate_next_ = true; }

  // Observations.
  int received(wire::Type type) const;
  wire::SessionState state() const;
  uint32_t boot_id() const;

 private:
  void run();
  void handle(const uint8_t* data, size_t len, const fw::Endpoint& from, uint32_t now_us);
  void stream(uint32_t now_us);
  void send(wire::Packet& packet, const fw::Endpoint& to, uint32_t now_us);
  void send_ack(wire::Type command, const fw::Endpoint& to, uint32_t now_us);
  uint32_t micros() const;
  wire::Hello hello() const;

  FakeDeviceParams params_;
  UdpSocket socket_;
  std::atomic<bool> running_{true};
  std::atomic<bool> silent_{false};
  std::atomic<bool> reject_checks_{false};
  std::atomic<bool> duplicate_next_{false};

  mutable std::mutex mutex_;  // everything below
  uint64_t device_id_;
  uint32_t boot_id_;
  int64_t clock_origin_ns_ = 0;
  uint32_t clock_start_us_ = 0;
  // Like the firmware: the bound host's datagrams are numbered apart from everyone else's.
  uint32_t host_seq_ = 0;
  uint32_t other_seq_ = 0;
  wire::SessionState state_ = wire::SessionState::kUnbound;
  fw::Endpoint host_;
  fw::Endpoint last_sender_;
  uint32_t next_imu_us_ = 0;
  uint32_t next_force_us_ = 0;
  uint8_t next_force_channel_ = 0;
  uint32_t next_status_us_ = 0;
  wire::ImuBatch imu_batch_;
  wire::ForceBatch force_batch_;
  uint32_t sample_index_ = 0;
  int received_[256] = {};

  std::thread thread_;
};

}  // namespace cubexr::protocol::testing

#include "tests/protocol/fake_device.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "core/protocol/host_clock.hpp"

namespace cubexr::protocol::testing {

namespace {

UdpSocketParams loopback_ephemeral() {
  UdpSocketParams params;
  params.bind = fw::Endpoint{0x7F000001, 0};
  params.broadcast = false;
  params.receive_buffer_bytes = 1 << 20;
  return params;
}

bool is_streaming(wire::SessionState state) {
  return state == wire::SessionState::kStreamingNormal ||
         state == wire::SessionState::kStreamingExtended ||
         state == wire::SessionState::kStreamingDebug;
}

// Device-time comparison across the wrap: a is at or after b.
bool reached(uint32_t a, uint32_t b) {
  return static_cast<int32_t>(a - b) >= 0;
}

}  // namespace

FakeDevice::FakeDevice(const FakeDeviceParams& params)
    : params_(params),
      socket_(loopback_ephemeral()),
      device_id_(params.device_id),
      boot_id_(params.boot_id) {
  clock_origin_ns_ = host_now_ns();
  clock_start_us_ = params.device_time_start_us;
  thread_ = std::thread(&FakeDevice::run, this);
}

FakeDevice::~FakeDevice() {
  running_ = false;
  thread_.join();
}

uint32_t FakeDevice::micros() const {
  const double elapsed_us = static_cast<double>(host_now_ns() - clock_origin_ns_) / 1000.0 *
                            (1.0 + params_.drift_ppm * 1e-6);
  return clock_start_us_ + static_cast<uint32_t>(static_cast<uint64_t>(elapsed_us));
}

void FakeDevice::restart(uint32_t new_boot_id) {
  std::lock_guard lock(mutex_);
  boot_id_ = new_boot_id;
  clock_origin_ns_ = host_now_ns();
  clock_start_us_ = 0;
  host_seq_ = 0;
  other_seq_ = 0;
  state_ = wire::SessionState::kUnbound;
  host_ = fw::Endpoint{};
  imu_batch_.count = 0;
  force_batch_.count = 0;
}

void FakeDevice::restart_as(uint64_t device_id, uint32_t new_boot_id) {
  restart(new_boot_id);
  std::lock_guard lock(mutex_);
  device_id_ = device_id;
}

int FakeDevice::received(wire::Type type) const {
  std::lock_guard lock(mutex_);
  return received_[static_cast<uint8_t>(type)];
}

wire::SessionState FakeDevice::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

uint32_t FakeDevice::boot_id() const {
  std::lock_guard lock(mutex_);
  return boot_id_;
}

wire::Hello FakeDevice::hello() const {
  wire::Hello hello;
  hello.device_id = device_id_;
  hello.boot_id = boot_id_;
  hello.category = params_.category;
  hello.state = state_;
  hello.fw_major = 1;
  hello.fw_minor = 2;
  hello.fw_patch = 3;
  hello.accel_fs_g = params_.accel_fs_g;
  hello.gyro_fs_dps = params_.gyro_fs_dps;
  hello.mag_lsb_nT = 150;
  hello.imu_rate_hz = static_cast<uint16_t>(params_.imu_rate_hz);
  hello.mag_rate_hz = 100;
  hello.force_rate_hz = static_cast<uint16_t>(params_.force_rate_hz);
  hello.imu_batch = params_.imu_batch;
  hello.force_channels = 3;
  hello.adc_full_scale_mv = 3200;
  hello.adc_max_count = 1023;
  hello.supply_mv = 3300;
  hello.divider_ohm = 10000;
  hello.capabilities = wire::kCapAccel | wire::kCapGyro | wire::kCapMag | wire::kCapForce;
  std::memcpy(hello.name, "fake-cube", 9);
  return hello;
}

void FakeDevice::send(wire::Packet& packet, const fw::Endpoint& to, uint32_t now_us) {
  packet.header.flags = wire::kFlagFromDevice;
  const bool to_host = state_ != wire::SessionState::kUnbound && to == host_;
  packet.header.seq = to_host ? host_seq_++ : other_seq_++;
  packet.header.time_us = now_us;
  uint8_t buffer[wire::kMaxDatagram];
  const size_t len = wire::encode(packet, buffer, sizeof(buffer));
  if (len > 0) socket_.send_to(to, buffer, len);
}

void FakeDevice::send_ack(wire::Type command, const fw::Endpoint& to, uint32_t now_us) {
  wire::Packet packet;
  packet.header.type = wire::Type::kAck;
  packet.payload.ack = wire::Ack{command, state_};
  send(packet, to, now_us);
}

void FakeDevice::send_raw(const std::vector<uint8_t>& bytes) {
  std::lock_guard lock(mutex_);
  const fw::Endpoint to = host_.port != 0 ? host_ : last_sender_;
  socket_.send_to(to, bytes.data(), bytes.size());
}

void FakeDevice::send_error(wire::ErrorCode code, uint16_t detail, const std::string& text) {
  std::lock_guard lock(mutex_);
  wire::Packet packet;
  packet.header.type = wire::Type::kError;
  packet.payload.error.code = code;
  packet.payload.error.detail = detail;
  std::memcpy(packet.payload.error.text, text.data(), std::min(text.size(), wire::kErrorTextLen));
  send(packet, host_, micros());
}

void FakeDevice::run() {
  uint8_t buffer[wire::kMaxDatagram + 1];
  while (running_) {
    socket_.wait_readable(std::chrono::milliseconds(1));
    for (;;) {
      fw::Endpoint from;
      const size_t len = socket_.receive(buffer, sizeof(buffer), &from);
      if (len == 0) break;
      std::lock_guard lock(mutex_);
      if (!silent_) handle(buffer, len, from, micros());
    }
    std::lock_guard lock(mutex_);
    if (!silent_) stream(micros());
  }
}

void FakeDevice::handle(const uint8_t* data, size_t len, const fw::Endpoint& from,
                        uint32_t now_us) {
  wire::Packet in;
  if (len > wire::kMaxDatagram || wire::decode(data, len, &in) != wire::DecodeError::kOk) return;
  ++received_[static_cast<uint8_t>(in.header.type)];
  last_sender_ = from;
  const bool bound = state_ != wire::SessionState::kUnbound;
  const bool from_host = bound && from == host_;
  wire::Packet out;
  switch (in.header.type) {
    case wire::Type::kDiscover:
      if (in.payload.discover.category == wire::Category::kGeneral ||
          in.payload.discover.category == params_.category) {
        out.header.type = wire::Type::kHello;
        out.payload.hello = hello();
        send(out, from, now_us);
      }
      return;
    case wire::Type::kPing:
      out.header.type = wire::Type::kPong;
      out.payload.pong.host_time_ns = in.payload.ping.host_time_ns;
      out.payload.pong.device_rx_us = now_us;
      send(out, from, now_us);
      return;
    case wire::Type::kCheck:
      if (reject_checks_ || (bound && !from_host)) {
        out.header.type = wire::Type::kReject;
        out.payload.reject =
            wire::Reject{wire::Type::kCheck, wire::RejectReason::kBoundToOtherHost};
        send(out, from, now_us);
        return;
      }
      if (!bound) {
        state_ = wire::SessionState::kBound;
        host_ = from;
        next_status_us_ = now_us;
      }
      send_ack(wire::Type::kCheck, from, now_us);
      return;
    default:
      break;
  }
  if (!bound) {
    out.header.type = wire::Type::kReject;
    out.payload.reject = wire::Reject{in.header.type, wire::RejectReason::kNotBound};
    send(out, from, now_us);
    return;
  }
  if (!from_host) return;  // commands from anyone but the bound host are ignored
  switch (in.header.type) {
    case wire::Type::kStartNormal:
    case wire::Type::kStartExtended:
    case wire::Type::kStartDebug:
      if (!is_streaming(state_)) {
        next_imu_us_ = now_us;
        next_force_us_ = now_us;
        imu_batch_.count = 0;
        force_batch_.count = 0;
      }
      state_ = in.header.type == wire::Type::kStartNormal ? wire::SessionState::kStreamingNormal
               : in.header.type == wire::Type::kStartExtended
                   ? wire::SessionState::kStreamingExtended
                   : wire::SessionState::kStreamingDebug;
      send_ack(in.header.type, from, now_us);
      return;
    case wire::Type::kHalt:
      if (is_streaming(state_)) state_ = wire::SessionState::kHalted;
      send_ack(in.header.type, from, now_us);
      return;
    case wire::Type::kTerminate:
      state_ = wire::SessionState::kUnbound;
      send_ack(in.header.type, from, now_us);
      host_ = fw::Endpoint{};
      return;
    case wire::Type::kKeepalive:
      send_ack(in.header.type, from, now_us);
      return;
    case wire::Type::kCalibrate:
      send_ack(in.header.type, from, now_us);
      out.header.type = wire::Type::kCalibrationProgress;
      out.payload.calibration.kind = in.payload.calibrate.kind;
      out.payload.calibration.state = wire::CalibrationState::kDone;
      out.payload.calibration.percent = 100;
      out.payload.calibration.values[0] = 0.01f;
      out.payload.calibration.spread = 0.001f;
      send(out, from, now_us);
      return;
    default:
      return;
  }
}

void FakeDevice::stream(uint32_t now_us) {
  if (state_ == wire::SessionState::kUnbound) return;
  if (reached(now_us, next_status_us_)) {
    wire::Packet status;
    status.header.type = wire::Type::kStatus;
    status.payload.status.state = state_;
    status.payload.status.battery_mv = 4000;
    send(status, host_, now_us);
    next_status_us_ = now_us + 1'000'000;
  }
  if (!is_streaming(state_)) return;
  const uint32_t imu_period_us = static_cast<uint32_t>(1'000'000 / params_.imu_rate_hz);
  while (reached(now_us, next_imu_us_)) {
    wire::ImuSample& sample = imu_batch_.samples[imu_batch_.count++];
    sample = wire::ImuSample{};
    sample.t_us = next_imu_us_;
    sample.acc[2] = static_cast<int16_t>(32768 / params_.accel_fs_g);  // +1 g on z
    sample.gyr[0] = static_cast<int16_t>(sample_index_ % 100);
    sample.mag[0] = 200;
    sample.flags = (sample_index_ % 10 == 0) ? wire::kImuMagValid : 0;
    ++sample_index_;
    next_imu_us_ += imu_period_us;
    if (imu_batch_.count == params_.imu_batch) {
      wire::Packet packet;
      packet.header.type = wire::Type::kImuBatch;
      packet.payload.imu = imu_batch_;
      send(packet, host_, now_us);
      if (duplicate_next_.exchange(false)) {
        --host_seq_;  // the same datagram again
        send(packet, host_, now_us);
      }
      imu_batch_.count = 0;
    }
  }
  if (params_.force_rate_hz > 0) {
    const uint32_t force_period_us = static_cast<uint32_t>(1'000'000 / (params_.force_rate_hz * 3));
    while (reached(now_us, next_force_us_)) {
      wire::ForceReading& reading = force_batch_.readings[force_batch_.count++];
      reading.t_us = next_force_us_;
      reading.channel = next_force_channel_;
      reading.adc = static_cast<uint16_t>(100 * (next_force_channel_ + 1));
      next_force_channel_ = static_cast<uint8_t>((next_force_channel_ + 1) % 3);
      next_force_us_ += force_period_us;
      if (force_batch_.count == 6) {
        wire::Packet packet;
        packet.header.type = wire::Type::kForceBatch;
        packet.payload.force = force_batch_;
        send(packet, host_, now_us);
        force_batch_.count = 0;
      }
    }
  }
}

}  // namespace cubexr::protocol::testing

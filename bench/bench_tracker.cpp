// The tracker's cost (issue 5, part 7), each figure next to its baseline, in one run:
//
// Latency, IMU datagram in -> snapshot out (target p99 <= 100 µs). The bench plays the device: a
// fake cube socket on loopback answers the client's handshake (Hello, Ack, Pong) and then sends
// an ImuBatch of 4 every millisecond, its samples stamped with the send time on the cube's own
// clock (the host's steady clock, offset). After each sendto() the sending thread spins on the
// consumer until that datagram's newest sample is out:
//   raw      the same datagram through the kernel into a thread blocked in poll() (the floor:
//            one socket wake-up, as the client's I/O thread has)
//   client   a bare DeviceClient: the sample with that device time popped from its queue
//   tracker  a Tracker with its own DeviceClient: Tracker::latest() whose t_ns (the host time
//            of the newest IMU sample fused) is that sample's (the client's I/O thread wakes
//            the fusion thread per datagram: protocol::Wakeup)
//   The tracker's snapshot carries no sample id: the datagram is out with the first snapshot
//   published after the send (sequence) whose t_ns reaches that sample's host time, which the
//   client derives from the device time with its clock sync (expected: device time + the
//   client's published offset; the fake's clients send no pings, see fake_client_params). The
//   "id check" column is the largest |t_ns - expected| of the snapshots taken: well below the
//   250 µs sample spacing, or the row is flagged.
//
// CPU, no camera (detection excluded), at 1 kHz (target <= 10 % of one core for eight cubes).
// The cubes are real simulated devices (firmware core, physics, batches of 4 IMU samples, force
// batches, status) in a child process, `cubexr sim`, so getrusage(RUSAGE_SELF) over a wall
// interval counts the host side only; the child's own CPU over the same interval is shown
// for information. Baseline: DeviceClients alone (their queues drained every 10 ms by one
// thread), so the fusion thread's share is the difference.
//
// Usage: bench_tracker [--seconds S] [--datagrams N] [--cli PATH]
//   --seconds    CPU interval per configuration (default 5)
//   --datagrams  measured datagrams per latency path (default 3000, after a 500-datagram warm-up)
//   --cli        the cubexr command line that runs the simulated cubes (default: this build's)
// Exit status: 0 when every measurement ran (the targets are reported, not enforced), 1 when a
// device never streamed or a measurement failed.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bench/cube_hello.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/device_id.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/protocol/udp_socket.hpp"
#include "core/tracker/sample_source.hpp"
#include "core/tracker/tracker.hpp"
#include "firmware/core/wire.hpp"

#ifndef CUBEXR_CLI
#define CUBEXR_CLI "cubexr"
#endif

namespace {

using namespace cubexr;
using namespace std::chrono_literals;

// ---- options and small helpers ----

struct Options {
  double cpu_seconds = 5.0;
  int datagrams = 3000;
  std::string cli = CUBEXR_CLI;
};

constexpr auto kPeriod = 1000us;           // one datagram per millisecond
constexpr int kWarmupDatagrams = 500;      // the client's ping burst (20 x 25 ms) is over by then
constexpr uint8_t kBatch = 4;              // samples per ImuBatch (the firmware's default)
constexpr uint32_t kSampleSpacingUs = 250;  // within a batch
// A datagram not out after this long counts as missed (and the schedule moves on).
constexpr int64_t kMissAfterNs = 20'000'000;
// The tracker row's datagram is recognised within half a sample spacing of its expected t_ns.
constexpr int64_t kIdToleranceNs = kSampleSpacingUs * 1000 / 2;

struct Percentiles {
  double p50_us = 0, p99_us = 0, max_us = 0;
  size_t n = 0;
};

Percentiles percentiles(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))]; };
  return {at(0.5), at(0.99), v.back(), v.size()};
}

// 02:xx:... locally administered, unique to this process (other processes' cubes may share the
// loopback ports; every client below selects its cube by endpoint anyway).
uint64_t unique_device_id(int index) {
  return 0x02B000000000ull | (static_cast<uint64_t>(getpid() & 0xFFFFFF) << 8) |
         static_cast<uint64_t>(index & 0xFF);
}

protocol::DeviceClientParams client_params(const std::string& endpoint) {
  protocol::DeviceClientParams p;
  p.device = endpoint;
  // Loopback only, and only the selected endpoint: no broadcasts, no scan of the sim ports.
  p.targets.interface_broadcasts = false;
  p.targets.limited_broadcast = false;
  p.targets.loopback_ports = false;
  return p;
}

// The client of the fake cube sends no pings: the fake answers control datagrams only between
// batches (up to a period late), which would skew the round-trip clock sync by up to half a
// millisecond and with it the expected sample times (the one-way arrivals it then relies on
// are stamped just before the send). The latency itself does not depend on the clock.
protocol::DeviceClientParams fake_client_params(const std::string& endpoint) {
  protocol::DeviceClientParams p = client_params(endpoint);
  p.ping_period = std::chrono::milliseconds(0);
  return p;
}

tracker::TrackerParams tracker_params(double poll_period_s) {
  tracker::TrackerParams p;
  p.load_device_calibration = false;  // hermetic: no file of this machine's user
  p.poll_period_s = poll_period_s;
  return p;
}

template <typename Predicate>
bool wait_until(const Predicate& predicate, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (predicate()) return true;
    std::this_thread::sleep_for(2ms);
  }
  return predicate();
}

// ---- the fake cube ----

// Just enough of the device side of docs/protocol.md for a client to bind and stream: Hello,
// Ack/Reject of the commands, Pong. It sends only what the bench tells it to (no force, no
// status), so the only traffic on the measured path is the batch just sent. Single-threaded:
// whoever drives it calls serve() between sends.
class FakeCube {
 public:
  explicit FakeCube(uint64_t device_id)
      : socket_(socket_params()), epoch_ns_(protocol::host_now_ns()) {
    hello_ = bench::default_cube_hello();
    hello_.device_id = device_id;
    hello_.boot_id = static_cast<uint32_t>(epoch_ns_ ^ (epoch_ns_ >> 32));
    hello_.category = wire::Category::kInstrumentedObject;
    hello_.fw_major = 1;
    hello_.imu_rate_hz = 1000;
    hello_.mag_rate_hz = 100;
    hello_.force_rate_hz = 100;
    hello_.imu_batch = kBatch;
    hello_.force_channels = 3;
    hello_.supply_mv = 3300;
    hello_.divider_ohm = 10000;
    hello_.capabilities = wire::kCapAccel | wire::kCapGyro | wire::kCapMag | wire::kCapForce;
    std::snprintf(hello_.name, sizeof hello_.name, "bench-fake");

    batch_.header.type = wire::Type::kImuBatch;
    batch_.payload.imu.count = kBatch;
    for (uint8_t i = 0; i < kBatch; ++i) {
      batch_.payload.imu.samples[i].acc[2] = 4096;  // 1 g at 8 g full scale: at rest, upright
    }
  }

  std::string address() const { return protocol::to_string(socket_.local_endpoint()); }
  bool streaming() const {
    return state_ == wire::SessionState::kStreamingNormal ||
           state_ == wire::SessionState::kStreamingExtended ||
           state_ == wire::SessionState::kStreamingDebug;
  }
  // The cube's clock: the host's steady clock in µs since the cube was made (no wrap in a run).
  uint32_t device_us(int64_t host_ns) const {
    return static_cast<uint32_t>((host_ns - epoch_ns_) / 1000);
  }
  // The size of one batch datagram (the raw baseline sends the same).
  size_t batch_bytes() {
    uint8_t buf[wire::kMaxDatagram];
    return wire::encode(batch_, buf, sizeof buf);
  }

  // Answers every control datagram waiting.
  void serve() {
    for (;;) {
      fw::Endpoint from;
      const size_t n = socket_.receive(rx_, sizeof rx_, &from);
      if (n == 0) return;
      if (n > sizeof rx_ || wire::decode(rx_, n, &in_) != wire::DecodeError::kOk) continue;
      handle(in_, from, protocol::host_now_ns());
    }
  }

  // Answers control datagrams until `stop` is set (while a client shuts down and waits for the
  // Ack of its Terminate).
  void serve_until(const std::atomic<bool>& stop) {
    while (!stop.load(std::memory_order_acquire)) {
      socket_.wait_readable(2ms);
      serve();
    }
  }

  // Sends one batch to the bound host; its newest sample is taken at host time `now_ns`.
  // Returns that sample's device time.
  uint32_t send_batch(int64_t now_ns) {
    const uint32_t last_us = device_us(now_ns);
    for (uint8_t i = 0; i < kBatch; ++i) {
      batch_.payload.imu.samples[i].t_us =
          last_us - static_cast<uint32_t>(kBatch - 1 - i) * kSampleSpacingUs;
    }
    stamp(batch_, now_ns);
    const size_t len = wire::encode(batch_, tx_, sizeof tx_);
    socket_.send_to(host_, tx_, len);
    return last_us;
  }

 private:
  static protocol::UdpSocketParams socket_params() {
    protocol::UdpSocketParams p;
    p.bind = {0x7F000001, 0};
    p.reuse_address = false;  // own the port, as a device does
    p.broadcast = false;
    return p;
  }

  void stamp(wire::Packet& packet, int64_t now_ns) {
    packet.header.flags = wire::kFlagFromDevice;
    packet.header.seq = tx_seq_++;
    packet.header.time_us = device_us(now_ns);
  }

  void send(wire::Packet& packet, const fw::Endpoint& to, int64_t now_ns) {
    stamp(packet, now_ns);
    const size_t len = wire::encode(packet, tx_, sizeof tx_);
    if (len > 0) socket_.send_to(to, tx_, len);
  }

  void ack(wire::Type command, const fw::Endpoint& to, int64_t now_ns) {
    out_ = wire::Packet{};
    out_.header.type = wire::Type::kAck;
    out_.payload.ack.command = command;
    out_.payload.ack.state = state_;
    send(out_, to, now_ns);
  }

  void reject(wire::Type command, wire::RejectReason reason, const fw::Endpoint& to,
              int64_t now_ns) {
    out_ = wire::Packet{};
    out_.header.type = wire::Type::kReject;
    out_.payload.reject.command = command;
    out_.payload.reject.reason = reason;
    send(out_, to, now_ns);
  }

  void handle(const wire::Packet& in, const fw::Endpoint& from, int64_t now_ns) {
    const bool bound = state_ != wire::SessionState::kUnbound;
    const bool from_host = bound && from == host_;
    const wire::Type type = in.header.type;
    switch (type) {
      case wire::Type::kDiscover:
        out_ = wire::Packet{};
        out_.header.type = wire::Type::kHello;
        out_.payload.hello = hello_;
        out_.payload.hello.state = state_;
        send(out_, from, now_ns);
        break;
      case wire::Type::kCheck:
        if (bound && !from_host) {
          reject(type, wire::RejectReason::kBoundToOtherHost, from, now_ns);
          break;
        }
        host_ = from;
        if (!bound) state_ = wire::SessionState::kBound;
        ack(type, from, now_ns);
        break;
      case wire::Type::kStartNormal:
      case wire::Type::kStartExtended:
      case wire::Type::kStartDebug:
      case wire::Type::kHalt:
      case wire::Type::kKeepalive:
      case wire::Type::kTerminate:
        if (!from_host) {
          reject(type, wire::RejectReason::kNotBound, from, now_ns);
          break;
        }
        if (type == wire::Type::kStartNormal) state_ = wire::SessionState::kStreamingNormal;
        if (type == wire::Type::kStartExtended) state_ = wire::SessionState::kStreamingExtended;
        if (type == wire::Type::kStartDebug) state_ = wire::SessionState::kStreamingDebug;
        if (type == wire::Type::kHalt) state_ = wire::SessionState::kHalted;
        if (type == wire::Type::kTerminate) state_ = wire::SessionState::kUnbound;
        ack(type, from, now_ns);
        break;
      case wire::Type::kPing:
        out_ = wire::Packet{};
        out_.header.type = wire::Type::kPong;
        out_.payload.pong.host_time_ns = in.payload.ping.host_time_ns;
        out_.payload.pong.device_rx_us = device_us(now_ns);
        send(out_, from, now_ns);
        break;
      case wire::Type::kCalibrate:
        reject(type, wire::RejectReason::kUnsupported, from, now_ns);
        break;
      default:
        break;  // device-to-host types: not for a device
    }
  }

  protocol::UdpSocket socket_;
  int64_t epoch_ns_;
  wire::Hello hello_;
  wire::SessionState state_ = wire::SessionState::kUnbound;
  fw::Endpoint host_;
  uint32_t tx_seq_ = 0;
  wire::Packet batch_, in_, out_;
  uint8_t rx_[wire::kMaxDatagram + 1] = {};
  uint8_t tx_[wire::kMaxDatagram] = {};
};

// Serves the cube until the stream starts (the client binds in its own thread).
bool await_stream(FakeCube& cube, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!cube.streaming()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    cube.serve();
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// Stops a client or tracker while the cube answers its Terminate (else stop() waits out the
// terminate timeout).
template <typename Stop>
void stop_while_serving(FakeCube& cube, Stop stop) {
  std::atomic<bool> done{false};
  std::thread server([&] { cube.serve_until(done); });
  stop();
  done.store(true, std::memory_order_release);
  server.join();
}

// ---- latency ----

struct LatencyRow {
  Percentiles p;
  int missed = 0;
  double id_check_us = -1;  // tracker rows: max |t_ns - expected|; < 0: exact id (not needed)
  bool ok = false;
};

// Sends `count` batches at 1 kHz. `seen(last_us)` is polled after each send until it returns
// true (the datagram is out); the latency is the time from just before the sendto().
// `between(i)` runs before each send (serving the cube first, noting the consumer's state).
template <typename Seen, typename Between>
void drive(FakeCube& cube, int count, bool measure, Seen seen, Between between,
           std::vector<double>* latencies, int* missed) {
  auto next = std::chrono::steady_clock::now();
  auto last_send = next - kPeriod;
  for (int i = 0; i < count; ++i) {
    // 1 kHz, and never two batches closer than a period (after a stall: no burst), so batches'
    // sample times never overlap.
    next = std::max(next + kPeriod, last_send + kPeriod);
    std::this_thread::sleep_until(next);
    cube.serve();
    between(i);
    last_send = std::chrono::steady_clock::now();
    const int64_t t_send = protocol::host_now_ns();
    const uint32_t last_us = cube.send_batch(t_send);
    if (!measure) continue;
    for (;;) {
      if (seen(last_us)) {
        latencies->push_back(static_cast<double>(protocol::host_now_ns() - t_send) * 1e-3);
        break;
      }
      if (protocol::host_now_ns() - t_send > kMissAfterNs) {
        ++*missed;
        break;
      }
    }
  }
}

LatencyRow raw_latency(FakeCube& cube_for_size, int datagrams) {
  // The same bytes as a batch datagram; its index in the header's seq field.
  const size_t size = cube_for_size.batch_bytes();
  protocol::UdpSocket rx(protocol::UdpSocketParams{{0x7F000001, 0}});
  protocol::UdpSocket tx;
  std::atomic<uint32_t> received{UINT32_MAX};
  std::atomic<bool> done{false};
  std::thread receiver([&] {
    uint8_t buf[wire::kMaxDatagram];
    while (!done.load(std::memory_order_acquire)) {
      fw::Endpoint from;
      const auto r = rx.receive(buf, sizeof buf, &from, 100ms);
      if (r.status != protocol::ReceiveStatus::kDatagram || r.length < 8) continue;
      uint32_t seq = 0;
      std::memcpy(&seq, buf + 4, 4);
      received.store(seq, std::memory_order_release);
    }
  });
  LatencyRow row;
  std::vector<double> lat;
  lat.reserve(static_cast<size_t>(datagrams));
  uint8_t buf[wire::kMaxDatagram] = {};
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < datagrams + kWarmupDatagrams; ++i) {
    next += kPeriod;
    std::this_thread::sleep_until(next);
    const auto seq = static_cast<uint32_t>(i);
    const int64_t t_send = protocol::host_now_ns();
    std::memcpy(buf + 4, &seq, 4);
    tx.send_to(rx.local_endpoint(), buf, size);
    while (received.load(std::memory_order_acquire) != seq) {
      if (protocol::host_now_ns() - t_send > kMissAfterNs) break;
    }
    const int64_t t_seen = protocol::host_now_ns();
    if (i < kWarmupDatagrams) continue;
    if (received.load(std::memory_order_acquire) == seq) {
      lat.push_back(static_cast<double>(t_seen - t_send) * 1e-3);
    } else {
      ++row.missed;
    }
  }
  done.store(true, std::memory_order_release);
  receiver.join();
  row.p = percentiles(std::move(lat));
  row.ok = row.p.n > 0;
  return row;
}

LatencyRow client_latency(int datagrams) {
  LatencyRow row;
  FakeCube cube(unique_device_id(0xA0));
  protocol::DeviceClient client(fake_client_params(cube.address()));
  client.start(protocol::StreamMode::kNormal);
  if (!await_stream(cube, 3000ms)) {
    std::fprintf(stderr, "bench_tracker: the DeviceClient never started the fake cube's stream (link %s)\n",
                 protocol::to_string(client.state()));
    stop_while_serving(cube, [&] { client.stop(); });
    return row;
  }
  protocol::ImuSample s;
  // Pops until the batch's newest sample (its device time) is out of the queue.
  auto seen = [&](uint32_t last_us) {
    while (client.pop_imu(s)) {
      if (static_cast<uint32_t>(s.device_time_us) == last_us) return true;
    }
    return false;
  };
  auto drain = [&](int) {
    while (client.pop_imu(s)) {
    }
  };
  std::vector<double> lat;
  lat.reserve(static_cast<size_t>(datagrams));
  drive(cube, kWarmupDatagrams, false, seen, drain, &lat, &row.missed);
  drive(cube, datagrams, true, seen, drain, &lat, &row.missed);
  stop_while_serving(cube, [&] { client.stop(); });
  row.p = percentiles(std::move(lat));
  row.ok = row.p.n > 0;
  return row;
}

LatencyRow tracker_latency(int datagrams, double poll_period_s) {
  LatencyRow row;
  FakeCube cube(unique_device_id(0xB0));
  tracker::Tracker tracker(fake_client_params(cube.address()), tracker::TrackerSetup{},
                           tracker_params(poll_period_s));
  tracker.start();
  auto* source = dynamic_cast<tracker::DeviceSampleSource*>(&tracker.source());
  if (source == nullptr) {
    std::fprintf(stderr, "bench_tracker: the tracker's source is not a DeviceSampleSource\n");
    stop_while_serving(cube, [&] { tracker.stop(); });
    return row;
  }
  if (!await_stream(cube, 3000ms)) {
    std::fprintf(stderr, "bench_tracker: the tracker's client never started the fake cube's stream (link %s)\n",
                 protocol::to_string(tracker.stats().link));
    stop_while_serving(cube, [&] { tracker.stop(); });
    return row;
  }
  // The datagram is out when a snapshot newer than the last one before the send holds its
  // newest sample: the host time the client gives a sample of device time d is d + offset
  // (its clock sync, published every 50 ms; refreshed every 50 datagrams).
  int64_t offset_ns = 0;
  uint64_t sequence_before = 0;
  tracker::PoseSnapshot snapshot;
  auto before_send = [&](int i) {
    if (i % 50 == 0) offset_ns = std::llround(source->client().stats().clock_offset_us * 1000.0);
    tracker.latest(snapshot);
    sequence_before = snapshot.sequence;
  };
  int64_t id_check_ns = 0;
  auto seen = [&](uint32_t last_us) {
    tracker.latest(snapshot);
    const int64_t expected = static_cast<int64_t>(last_us) * 1000 + offset_ns;
    if (snapshot.sequence <= sequence_before || snapshot.t_ns < expected - kIdToleranceNs) {
      return false;
    }
    id_check_ns = std::max(id_check_ns, std::abs(snapshot.t_ns - expected));
    return true;
  };
  std::vector<double> lat;
  lat.reserve(static_cast<size_t>(datagrams));
  drive(cube, kWarmupDatagrams, false, seen, before_send, &lat, &row.missed);
  drive(cube, datagrams, true, seen, before_send, &lat, &row.missed);
  const tracker::TrackerStats stats = tracker.stats();
  stop_while_serving(cube, [&] { tracker.stop(); });
  row.p = percentiles(std::move(lat));
  row.id_check_us = static_cast<double>(id_check_ns) * 1e-3;
  row.ok = row.p.n > 0 && stats.imu_samples > 0;
  if (stats.imu_samples == 0) {
    std::fprintf(stderr, "bench_tracker: the tracker consumed no IMU sample\n");
  }
  return row;
}

// ---- CPU ----

double cpu_seconds_self() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return s(ru.ru_utime) + s(ru.ru_stime);
}

// utime + stime of another process (/proc/PID/stat fields 14 and 15); < 0 when unreadable.
double cpu_seconds_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t paren = text.rfind(')');
  if (paren == std::string::npos) return -1;
  std::istringstream fields(text.substr(paren + 2));
  std::string field;
  // After "pid (comm) ": state is field 3, utime 14, stime 15.
  unsigned long long utime = 0, stime = 0;
  for (int f = 3; f <= 15 && fields >> field; ++f) {
    if (f == 14) utime = std::stoull(field);
    if (f == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// `cubexr sim --count N --port 0` in a child process, its cubes' endpoints read from its output.
class SimProcess {
 public:
  SimProcess(const std::string& cli, int count, double seconds) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    const std::string id = protocol::format_device_id(unique_device_id(0x10));
    const std::string count_text = std::to_string(count);
    const std::string seconds_text = std::to_string(seconds);
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(fds[1], STDOUT_FILENO);
      close(fds[0]);
      close(fds[1]);
      execl(cli.c_str(), cli.c_str(), "sim", "--count", count_text.c_str(), "--port", "0", "--id",
            id.c_str(), "--seconds", seconds_text.c_str(), static_cast<char*>(nullptr));
      std::fprintf(stderr, "bench_tracker: cannot run %s: %s\n", cli.c_str(), std::strerror(errno));
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
    read_endpoints(count);
  }
  ~SimProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGINT);
      for (int i = 0; i < 100 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i) {
        std::this_thread::sleep_for(20ms);
      }
      if (waitpid(pid_, nullptr, WNOHANG) == 0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
      }
    }
    if (out_ >= 0) close(out_);
  }
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  const std::vector<std::string>& endpoints() const { return endpoints_; }
  pid_t pid() const { return pid_; }

 private:
  // "simulated cube <id> listening on 127.0.0.1:<port> (...)", one line per cube.
  void read_endpoints(int count) {
    std::string pending;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (static_cast<int>(endpoints_.size()) < count) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd pfd{out_, POLLIN, 0};
      if (left.count() <= 0 || poll(&pfd, 1, static_cast<int>(left.count())) <= 0) {
        throw std::runtime_error("the simulated cubes did not start within 10 s");
      }
      char buf[512];
      const ssize_t n = read(out_, buf, sizeof buf);
      if (n <= 0) throw std::runtime_error("the simulator exited before its cubes listened");
      pending.append(buf, static_cast<size_t>(n));
      size_t eol;
      while ((eol = pending.find('\n')) != std::string::npos) {
        const std::string line = pending.substr(0, eol);
        pending.erase(0, eol + 1);
        const std::string key = " listening on ";
        const size_t at = line.find(key);
        if (at == std::string::npos) continue;
        const size_t begin = at + key.size();
        endpoints_.push_back(line.substr(begin, line.find(' ', begin) - begin));
      }
    }
  }

  pid_t pid_ = -1;
  int out_ = -1;
  std::vector<std::string> endpoints_;
};

struct CpuRow {
  double cpu_pct = 0;         // of one core, this process
  double rate_hz = 0;         // IMU samples consumed per cube per second
  double devices_pct = -1;    // the simulator process over the same interval (excluded)
  bool ok = false;
};

// The common measurement: `samples()` is the running IMU sample count of all cubes, `work()`
// what the measuring thread does meanwhile (draining queues, or nothing).
CpuRow measure_cpu(const SimProcess& sim, int cubes, double seconds,
                   const std::function<uint64_t()>& samples, const std::function<void()>& work) {
  CpuRow row;
  const auto warm_until = std::chrono::steady_clock::now() + 500ms;
  while (std::chrono::steady_clock::now() < warm_until) work();
  const double cpu0 = cpu_seconds_self();
  const double dev0 = cpu_seconds_of(sim.pid());
  const uint64_t n0 = samples();
  const auto t0 = std::chrono::steady_clock::now();
  const auto until = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(seconds));
  while (std::chrono::steady_clock::now() < until) work();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu1 = cpu_seconds_self();
  const double dev1 = cpu_seconds_of(sim.pid());
  const uint64_t n1 = samples();
  row.cpu_pct = 100.0 * (cpu1 - cpu0) / wall;
  if (dev0 >= 0 && dev1 >= 0) row.devices_pct = 100.0 * (dev1 - dev0) / wall;
  row.rate_hz = static_cast<double>(n1 - n0) / wall / cubes;
  row.ok = row.rate_hz > 500.0;  // a cube that stopped streaming midway would show here
  if (!row.ok) {
    std::fprintf(stderr, "bench_tracker: only %.0f IMU samples/s per cube during the CPU interval\n",
                 row.rate_hz);
  }
  return row;
}

CpuRow clients_cpu(const SimProcess& sim, int cubes, double seconds) {
  std::vector<std::unique_ptr<protocol::DeviceClient>> clients;
  for (int i = 0; i < cubes; ++i) {
    clients.push_back(std::make_unique<protocol::DeviceClient>(client_params(sim.endpoints()[i])));
    if (clients.back()->connect(3000ms) != protocol::ConnectResult::kConnected) {
      std::fprintf(stderr, "bench_tracker: simulated cube %s did not bind: %s\n",
                   sim.endpoints()[i].c_str(), clients.back()->stats().problem.c_str());
      return {};
    }
    clients.back()->start(protocol::StreamMode::kNormal);
  }
  for (int i = 0; i < cubes; ++i) {
    if (!clients[i]->wait_for([](const auto& s) { return s.imu_samples > 200; }, 3000ms)) {
      std::fprintf(stderr, "bench_tracker: simulated cube %s never streamed (link %s)\n",
                   sim.endpoints()[i].c_str(), protocol::to_string(clients[i]->state()));
      return {};
    }
  }
  uint64_t popped = 0;
  protocol::ImuSample s;
  protocol::ForceSample f;
  // One consumer thread for every queue, every 10 ms: the cheapest consumer there is.
  auto drain = [&] {
    for (auto& c : clients) {
      while (c->pop_imu(s)) ++popped;
      while (c->pop_force(f)) {
      }
    }
    std::this_thread::sleep_for(10ms);
  };
  CpuRow row = measure_cpu(sim, cubes, seconds, [&] { return popped; }, drain);
  for (auto& c : clients) c->stop();
  return row;
}

CpuRow trackers_cpu(const SimProcess& sim, int cubes, double seconds) {
  std::vector<std::unique_ptr<tracker::Tracker>> trackers;
  for (int i = 0; i < cubes; ++i) {
    trackers.push_back(std::make_unique<tracker::Tracker>(
        client_params(sim.endpoints()[i]), tracker::TrackerSetup{},
        tracker_params(tracker::TrackerParams{}.poll_period_s)));
    trackers.back()->start();
  }
  for (int i = 0; i < cubes; ++i) {
    const bool streaming = wait_until(
        [&] {
          const tracker::TrackerStats st = trackers[i]->stats();
          return st.link == protocol::LinkState::kStreaming && st.imu_samples > 200;
        },
        5000ms);
    if (!streaming) {
      std::fprintf(stderr, "bench_tracker: simulated cube %s never streamed to its tracker (link %s)\n",
                   sim.endpoints()[i].c_str(), protocol::to_string(trackers[i]->stats().link));
      return {};
    }
  }
  auto total = [&] {
    uint64_t n = 0;
    for (auto& t : trackers) n += t->stats().imu_samples;
    return n;
  };
  CpuRow row = measure_cpu(sim, cubes, seconds, total, [] { std::this_thread::sleep_for(100ms); });
  for (auto& t : trackers) t->stop();
  return row;
}

// ---- report ----

// The first three fields of /proc/loadavg: the measurements share the machine.
std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

const char* verdict(bool pass) { return pass ? "meets" : "MISSES"; }

bool parse_options(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--seconds" && has_value) {
      o->cpu_seconds = std::atof(argv[++i]);
    } else if (a == "--datagrams" && has_value) {
      o->datagrams = std::atoi(argv[++i]);
    } else if (a == "--cli" && has_value) {
      o->cli = argv[++i];
    } else {
      std::fprintf(stderr, "usage: bench_tracker [--seconds S] [--datagrams N] [--cli PATH]\n");
      return false;
    }
  }
  if (o->cpu_seconds <= 0 || o->datagrams <= 0) {
    std::fprintf(stderr, "bench_tracker: --seconds and --datagrams must be positive\n");
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse_options(argc, argv, &o)) return 2;
  spdlog::set_level(spdlog::level::warn);  // bind/stream chatter of a dozen clients

  const double default_poll_s = tracker::TrackerParams{}.poll_period_s;
  bool ok = true;

  const std::string load_at_start = load_average();
  // Latency.
  FakeCube sizing(unique_device_id(0x01));
  const size_t datagram_bytes = sizing.batch_bytes();
  const LatencyRow raw = raw_latency(sizing, o.datagrams);
  const LatencyRow client = client_latency(o.datagrams);
  const LatencyRow tracked = tracker_latency(o.datagrams, default_poll_s);
  ok = raw.ok && client.ok && tracked.ok;

  std::printf("## Tracker latency: IMU datagram in -> snapshot out\n\n");
  std::printf("load average at the start: %s (on %ld cores)\n\n", load_at_start.c_str(),
              sysconf(_SC_NPROCESSORS_ONLN));
  std::printf("%d datagrams per path (ImuBatch of %d, %zu bytes) at 1 kHz on loopback, after %d "
              "warm-up; the sending thread spins on the consumer. Target: tracker p99 <= 100 us.\n\n",
              o.datagrams, kBatch, datagram_bytes, kWarmupDatagrams);
  std::printf("| path | p50 [us] | p99 [us] | max [us] | p50 / raw | p99 / raw | n | missed | id check [us] |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  auto latency_row = [&](const char* name, const LatencyRow& r) {
    char id[32] = "exact";
    if (r.id_check_us >= 0) std::snprintf(id, sizeof id, "%.1f", r.id_check_us);
    std::printf("| %s | %.1f | %.1f | %.1f | %.2f | %.2f | %zu | %d | %s |\n", name, r.p.p50_us,
                r.p.p99_us, r.p.max_us, r.p.p50_us / raw.p.p50_us, r.p.p99_us / raw.p.p99_us, r.p.n,
                r.missed, id);
  };
  latency_row("raw UDP into a poll()ing thread (baseline)", raw);
  latency_row("DeviceClient alone: sample popped", client);
  char name[96];
  std::snprintf(name, sizeof name, "Tracker: snapshot out (woken per datagram)");
  latency_row(name, tracked);
  std::printf("\ntracker p99 %.1f us: %s the 100 us target; tracker - client p50: %.1f us\n",
              tracked.p.p99_us, verdict(tracked.p.p99_us <= 100.0), tracked.p.p50_us - client.p.p50_us);
  for (const LatencyRow* r : {&tracked}) {
    if (r->id_check_us > static_cast<double>(kIdToleranceNs) * 1e-3) {
      std::printf("WARNING: a tracker snapshot's t_ns was %.1f us off the expected sample time: "
                  "the datagram may have been misidentified\n", r->id_check_us);
    }
  }
  std::fflush(stdout);

  // CPU.
  std::unique_ptr<SimProcess> sim;
  try {
    // Long enough for all four configurations; stopped (SIGINT) when done.
    sim = std::make_unique<SimProcess>(o.cli, 8, 4 * (o.cpu_seconds + 6.0) + 10.0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_tracker: simulated cubes (%s sim): %s\n", o.cli.c_str(), e.what());
    return 1;
  }
  const CpuRow client1 = clients_cpu(*sim, 1, o.cpu_seconds);
  const CpuRow tracker1 = client1.ok ? trackers_cpu(*sim, 1, o.cpu_seconds) : CpuRow{};
  const CpuRow client8 = tracker1.ok ? clients_cpu(*sim, 8, o.cpu_seconds) : CpuRow{};
  const CpuRow tracker8 = client8.ok ? trackers_cpu(*sim, 8, o.cpu_seconds) : CpuRow{};
  sim.reset();
  ok = ok && client1.ok && tracker1.ok && client8.ok && tracker8.ok;

  std::printf("\n## Tracker CPU, no camera, simulated cubes at 1 kHz\n\n");
  std::printf("getrusage(RUSAGE_SELF) over %.1f s per row; the cubes run in a separate `cubexr sim` "
              "process (its CPU shown, not counted). Target: 8 trackers <= 10 %% of one core.\n\n",
              o.cpu_seconds);
  std::printf("| configuration | CPU [%% of a core] | per cube [%%] | IMU per cube [Hz] | cubes' process [%%] |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: |\n");
  auto cpu_row = [](const char* label, const CpuRow& r, int cubes) {
    std::printf("| %s | %.2f | %.2f | %.0f | %.1f |\n", label, r.cpu_pct, r.cpu_pct / cubes,
                r.rate_hz, r.devices_pct);
  };
  cpu_row("1 DeviceClient alone (baseline)", client1, 1);
  cpu_row("1 Tracker", tracker1, 1);
  cpu_row("8 DeviceClients alone (baseline)", client8, 8);
  cpu_row("8 Trackers", tracker8, 8);
  std::printf("\nfusion thread's share (tracker - client): %.2f %% for 1 cube, %.2f %% for 8; "
              "8 trackers %.2f %%: %s the 10 %% target\n",
              tracker1.cpu_pct - client1.cpu_pct, tracker8.cpu_pct - client8.cpu_pct,
              tracker8.cpu_pct, verdict(tracker8.cpu_pct <= 10.0));
  if (!ok) std::fprintf(stderr, "bench_tracker: some measurements failed (see above)\n");
  return ok ? 0 : 1;
}

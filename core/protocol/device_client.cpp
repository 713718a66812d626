#include "core/protocol/device_client.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "core/protocol/core_log.hpp"
#include "core/protocol/device_id.hpp"
#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"

namespace cubexr::protocol {

namespace {

constexpr wire::Type kNoCommand = wire::Type::kHello;  // marks "no command pending"
// The I/O loop wakes at least this often to run its timers (lost detection, retries).
constexpr int kMaxPollMs = 10;
// At most this many datagrams are handled between two timer passes, so a flood cannot starve
// the timers.
constexpr int kMaxDatagramsPerPass = 256;
constexpr int kCalibrationAttempts = 5;
// A device clock that goes back by more than this (batches and reordering stay far below)
// means the device rebooted.
constexpr int64_t kDeviceTimeJumpUs = 1'000'000;
constexpr int64_t kTerminateResendNs = 100'000'000;
// Identical Error packets are logged again only after this long (the device repeats them
// every 5 s while the fault lasts).
constexpr int64_t kErrorRelogNs = 30'000'000'000;

int64_t to_ns(std::chrono::milliseconds duration) {
  return duration.count() * 1'000'000;
}

// While the clock sync converges its corrections can step back by more than a sample period;
// consumers get non-decreasing host times for increasing device times all the same.
int64_t monotonic_host_ns(int64_t host_ns, int64_t device_us, int64_t* last_device_us,
                          int64_t* last_host_ns) {
  if (device_us > *last_device_us) {
    host_ns = std::max(host_ns, *last_host_ns + 1);
    *last_device_us = device_us;
    *last_host_ns = host_ns;
  }
  return host_ns;
}

wire::Type start_command(StreamMode mode) {
  switch (mode) {
    case StreamMode::kNormal:
      return wire::Type::kStartNormal;
    case StreamMode::kExtended:
      return wire::Type::kStartExtended;
    case StreamMode::kDebug:
      return wire::Type::kStartDebug;
  }
  return wire::Type::kStartNormal;
}

wire::SessionState streaming_state(StreamMode mode) {
  switch (mode) {
    case StreamMode::kNormal:
      return wire::SessionState::kStreamingNormal;
    case StreamMode::kExtended:
      return wire::SessionState::kStreamingExtended;
    case StreamMode::kDebug:
      return wire::SessionState::kStreamingDebug;
  }
  return wire::SessionState::kStreamingNormal;
}

bool is_streaming(wire::SessionState state) {
  return state == wire::SessionState::kStreamingNormal ||
         state == wire::SessionState::kStreamingExtended ||
         state == wire::SessionState::kStreamingDebug;
}

bool is_start(wire::Type type) {
  return type == wire::Type::kStartNormal || type == wire::Type::kStartExtended ||
         type == wire::Type::kStartDebug;
}

UdpSocketParams socket_params_for(const DeviceClientParams& params) {
  UdpSocketParams socket_params;
  socket_params.bind = params.bind;
  return socket_params;
}

}  // namespace

const char* to_string(StreamMode mode) {
  switch (mode) {
    case StreamMode::kNormal:
      return "normal";
    case StreamMode::kExtended:
      return "extended";
    case StreamMode::kDebug:
      return "debug";
  }
  return "unknown";
}

std::optional<StreamMode> parse_stream_mode(std::string_view text) {
  if (text == "normal") return StreamMode::kNormal;
  if (text == "extended") return StreamMode::kExtended;
  if (text == "debug") return StreamMode::kDebug;
  return std::nullopt;
}

const char* to_string(LinkState state) {
  switch (state) {
    case LinkState::kIdle:
      return "idle";
    case LinkState::kDiscovering:
      return "discovering";
    case LinkState::kBinding:
      return "binding";
    case LinkState::kBound:
      return "bound";
    case LinkState::kStreaming:
      return "streaming";
    case LinkState::kHalted:
      return "halted";
    case LinkState::kLost:
      return "lost";
    case LinkState::kRejected:
      return "rejected";
    case LinkState::kTerminated:
      return "terminated";
    case LinkState::kStopped:
      return "stopped";
  }
  return "unknown";
}

bool is_connected(LinkState state) {
  return state == LinkState::kBound || state == LinkState::kStreaming ||
         state == LinkState::kHalted;
}

const char* to_string(ConnectResult result) {
  switch (result) {
    case ConnectResult::kConnected:
      return "connected";
    case ConnectResult::kNotFound:
      return "not found";
    case ConnectResult::kRejected:
      return "bound to another host";
    case ConnectResult::kTimeout:
      return "bind not acknowledged";
  }
  return "unknown";
}

const char* to_string(CalibrationPhase phase) {
  switch (phase) {
    case CalibrationPhase::kIdle:
      return "idle";
    case CalibrationPhase::kRequested:
      return "requested";
    case CalibrationPhase::kRunning:
      return "running";
    case CalibrationPhase::kDone:
      return "done";
    case CalibrationPhase::kFailed:
      return "failed";
    case CalibrationPhase::kRejected:
      return "rejected";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// Caller side.

DeviceClient::DeviceClient(DeviceClientParams params)
    : params_(std::move(params)),
      socket_(socket_params_for(params_)),
      imu_queue_(params_.imu_queue_capacity),
      force_queue_(params_.force_queue_capacity),
      clock_(params_.clock),
      latency_(params_.latency_window) {
  if (!params_.device.empty()) {
    if (const auto id = parse_device_id(params_.device)) {
      selector_id_ = *id;
    } else {
      std::string error;
      const auto endpoint = parse_endpoint(params_.device, params_.targets.device_port, &error);
      if (!endpoint) {
        throw std::invalid_argument("device '" + params_.device +
                                    "' is neither a device id nor an address: " + error);
      }
      selector_endpoint_ = *endpoint;
      params_.targets.extra.push_back(*endpoint);
    }
  }
  discovery_targets_ = discovery_endpoints(params_.targets);
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
  requests_.reserve(16);
  requests_taken_.reserve(16);
  work_.local_endpoint = socket_.local_endpoint();
  published_ = work_;
}

DeviceClient::~DeviceClient() {
  stop();
  close(wake_fd_);
}

void DeviceClient::post(Request request) {
  {
    std::lock_guard lock(request_mutex_);
    requests_.push_back(std::move(request));
  }
  const uint64_t one = 1;
  // A failed write only means the counter is already non-zero: the thread wakes either way.
  [[maybe_unused]] const ssize_t written = write(wake_fd_, &one, sizeof(one));
}

void DeviceClient::ensure_thread() {
  std::lock_guard lock(lifecycle_mutex_);
  if (!stopped_ && !thread_.joinable()) thread_ = std::thread(&DeviceClient::run, this);
}

ConnectResult DeviceClient::connect(std::chrono::milliseconds timeout) {
  {
    std::lock_guard lock(lifecycle_mutex_);
    if (stopped_) {
      core_log().error("DeviceClient::connect after stop(): a stopped client cannot reconnect");
      return ConnectResult::kNotFound;
    }
  }
  ensure_thread();
  post(Request{Request::Kind::kConnect});
  wait_for(
      [](const DeviceClientStats& stats) {
        return is_connected(stats.state) || stats.state == LinkState::kRejected;
      },
      timeout);
  const LinkState now = state();
  if (is_connected(now)) return ConnectResult::kConnected;
  if (now == LinkState::kRejected) return ConnectResult::kRejected;
  if (now == LinkState::kBinding || now == LinkState::kLost) return ConnectResult::kTimeout;
  return ConnectResult::kNotFound;
}

void DeviceClient::start(StreamMode mode) {
  ensure_thread();
  Request request{Request::Kind::kStart};
  request.mode = mode;
  post(std::move(request));
}

void DeviceClient::halt() {
  post(Request{Request::Kind::kHalt});
}

void DeviceClient::terminate() {
  post(Request{Request::Kind::kTerminate});
}

void DeviceClient::request_calibration(wire::CalibrationKind kind, uint16_t duration_ms,
                                       CalibrationCallback on_progress) {
  Request request{Request::Kind::kCalibrate};
  request.calibration_kind = kind;
  request.duration_ms = duration_ms;
  request.on_progress = std::move(on_progress);
  post(std::move(request));
}

void DeviceClient::stop() {
  std::lock_guard lock(lifecycle_mutex_);
  if (stopped_) return;
  stopped_ = true;
  if (thread_.joinable()) {
    post(Request{Request::Kind::kStop});
    thread_.join();
  }
  state_.store(LinkState::kStopped, std::memory_order_release);
  {
    std::lock_guard stats_lock(stats_mutex_);
    published_.state = LinkState::kStopped;
  }
  stats_changed_.notify_all();
  wake_consumer();
}

DeviceClientStats DeviceClient::stats() const {
  std::lock_guard lock(stats_mutex_);
  return published_;
}

bool DeviceClient::wait_for(const std::function<bool(const DeviceClientStats&)>& predicate,
                            std::chrono::milliseconds timeout) const {
  std::unique_lock lock(stats_mutex_);
  return stats_changed_.wait_for(lock, timeout, [&] { return predicate(published_); });
}

// ---------------------------------------------------------------------------------------------
// I/O thread.

void DeviceClient::run() {
  core_log().debug("device client: I/O thread on {}", to_string(socket_.local_endpoint()));
  for (;;) {
    const int64_t now_ns = host_now_ns();
    if (handle_requests(now_ns)) break;
    tick(now_ns);
    if (now_ns >= next_publish_ns_) publish(now_ns);

    const int64_t until_publish_ms = (next_publish_ns_ - host_now_ns()) / 1'000'000;
    const int timeout_ms = static_cast<int>(std::clamp<int64_t>(until_publish_ms, 1, kMaxPollMs));
    pollfd fds[2] = {{socket_.fd(), POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    if (poll(fds, 2, timeout_ms) > 0 && (fds[1].revents & POLLIN) != 0) {
      uint64_t count = 0;
      [[maybe_unused]] const ssize_t drained = read(wake_fd_, &count, sizeof(count));
    }
    receive_all();
  }
  terminate_handshake();
  enter(LinkState::kStopped, host_now_ns());
}

bool DeviceClient::handle_requests(int64_t now_ns) {
  {
    std::lock_guard lock(request_mutex_);
    requests_taken_.swap(requests_);
  }
  bool stop_requested = false;
  for (Request& request : requests_taken_) {
    switch (request.kind) {
      case Request::Kind::kStop:
        stop_requested = true;
        break;
      case Request::Kind::kConnect:
      case Request::Kind::kStart:
        if (request.kind == Request::Kind::kStart) {
          goal_ = Goal::kStream;
          goal_mode_ = request.mode;
        } else if (goal_ == Goal::kNone) {
          goal_ = Goal::kBound;
        }
        if (link_ == LinkState::kIdle || link_ == LinkState::kTerminated) {
          if (have_device_) {
            // Known device (connect after terminate): its address again; a fresh Hello confirms
            // that it is still this device (and which boot) before the Check.
            hello_confirmed_ = false;
            enter(LinkState::kBinding, now_ns);
            next_hello_probe_ns_ = now_ns;
          } else {
            enter(LinkState::kDiscovering, now_ns);
            next_discovery_ns_ = now_ns;
          }
        }
        break;
      case Request::Kind::kHalt:
        if (goal_ != Goal::kNone) goal_ = Goal::kHalt;
        break;
      case Request::Kind::kTerminate:
        goal_ = Goal::kNone;
        pending_command_ = kNoCommand;
        if (link_ == LinkState::kBinding || link_ == LinkState::kLost || is_connected(link_)) {
          terminate_pending_ = true;
          terminate_attempts_ = 0;
          next_terminate_ns_ = now_ns;
        }
        if (link_ != LinkState::kIdle) enter(LinkState::kTerminated, now_ns);
        break;
      case Request::Kind::kCalibrate:
        work_.calibration = CalibrationStatus{};
        work_.calibration.phase = CalibrationPhase::kRequested;
        work_.calibration.kind = request.calibration_kind;
        calibration_duration_ms_ = request.duration_ms;
        calibration_callback_ = std::move(request.on_progress);
        calibration_send_pending_ = true;
        calibration_attempts_ = 0;
        next_calibration_ns_ = now_ns;
        notify_calibration();
        break;
    }
  }
  requests_taken_.clear();
  return stop_requested;
}

void DeviceClient::tick(int64_t now_ns) {
  switch (link_) {
    case LinkState::kIdle:
    case LinkState::kStopped:
      return;

    case LinkState::kTerminated:
      if (terminate_pending_ && now_ns >= next_terminate_ns_) {
        if (terminate_attempts_++ < 3) {
          send(wire::Type::kTerminate, device_endpoint_, now_ns);
          next_terminate_ns_ = now_ns + kTerminateResendNs;
        } else {
          terminate_pending_ = false;
        }
      }
      return;

    case LinkState::kDiscovering:
      if (now_ns >= next_discovery_ns_) {
        if (busy_candidate_ && now_ns - state_since_ns_ >= to_ns(params_.discovery_period)) {
          // Only busy devices answered: take the first, the bind will say who holds it.
          const DiscoveredDevice candidate = *busy_candidate_;
          adopt_device(candidate.hello, candidate.endpoint);
          enter(LinkState::kBinding, now_ns);
          send_check(now_ns);
          return;
        }
        send_discover_all(now_ns);
        next_discovery_ns_ = now_ns + to_ns(params_.discovery_period);
      }
      return;

    case LinkState::kBinding:
    case LinkState::kRejected: {
      const int64_t quiet_ns = now_ns - std::max(last_rx_ns_, state_since_ns_);
      if (quiet_ns > to_ns(params_.idle_lost_timeout)) {
        if (was_connected_) {
          enter_lost(now_ns);
        } else {
          core_log().info("device {}: no answer to the bind, discovering again",
                       format_device_id(device_id_));
          have_device_ = false;
          enter(LinkState::kDiscovering, now_ns);
          next_discovery_ns_ = now_ns;
        }
        return;
      }
      if (now_ns >= next_check_ns_) send_check(now_ns);
      if (!hello_confirmed_ && now_ns >= next_hello_probe_ns_) {
        send(wire::Type::kDiscover, device_endpoint_, now_ns);
        next_hello_probe_ns_ = now_ns + to_ns(params_.rebind_period);
      }
      return;
    }

    case LinkState::kLost:
      // The last address is asked for its Hello first: a Check binds whatever cube answers
      // there, and another one may have taken the address (handle_hello binds ours).
      if (hello_confirmed_) {
        if (now_ns >= next_check_ns_) send_check(now_ns);
      } else if (now_ns >= next_hello_probe_ns_) {
        send(wire::Type::kDiscover, device_endpoint_, now_ns);
        next_hello_probe_ns_ = now_ns + to_ns(params_.rebind_period);
      }
      if (now_ns >= next_discovery_ns_) {
        // The device may come back at another address (DHCP, a simulator on another port).
        send_discover_all(now_ns);
        next_discovery_ns_ = now_ns + to_ns(params_.rebind_period);
      }
      return;

    case LinkState::kBound:
    case LinkState::kStreaming:
    case LinkState::kHalted: {
      const auto timeout = link_ == LinkState::kStreaming ? params_.streaming_lost_timeout
                                                          : params_.idle_lost_timeout;
      if (now_ns - last_rx_ns_ > to_ns(timeout)) {
        enter_lost(now_ns);
        return;
      }
      reconcile(now_ns);
      if (!hello_confirmed_ && now_ns >= next_hello_probe_ns_) {
        send(wire::Type::kDiscover, device_endpoint_, now_ns);
        next_hello_probe_ns_ = now_ns + to_ns(params_.rebind_period);
      }
      if (now_ns >= next_keepalive_ns_) {
        if (send(wire::Type::kKeepalive, device_endpoint_, now_ns)) ++work_.keepalives_sent;
        next_keepalive_ns_ = now_ns + to_ns(params_.keepalive_interval);
      }
      if (params_.ping_period.count() > 0 && now_ns >= next_ping_ns_) {
        send_ping(now_ns);
        const bool burst = ++pings_since_bind_ < params_.ping_burst_count;
        next_ping_ns_ = now_ns + to_ns(burst ? params_.ping_burst_period : params_.ping_period);
      }
      if (calibration_send_pending_ && now_ns >= next_calibration_ns_) {
        if (calibration_attempts_++ < kCalibrationAttempts) {
          send_calibrate(now_ns);
          next_calibration_ns_ = now_ns + to_ns(params_.command_retry_period);
        } else {
          calibration_send_pending_ = false;
          work_.calibration.phase = CalibrationPhase::kRejected;
          core_log().warn("device {}: calibration request not answered", format_device_id(device_id_));
          notify_calibration();
        }
      }
      return;
    }
  }
}

void DeviceClient::reconcile(int64_t now_ns) {
  wire::Type wanted = kNoCommand;
  if (goal_ == Goal::kStream) {
    // After a loss the stream restarts only once the device's boot is confirmed, so a
    // restarted device's samples never mix with the old boot's time base.
    if (hello_confirmed_ &&
        (!device_state_known_ || device_state_ != streaming_state(goal_mode_))) {
      wanted = start_command(goal_mode_);
    }
  } else if (goal_ == Goal::kHalt) {
    if (is_streaming(device_state_) || link_ == LinkState::kStreaming) wanted = wire::Type::kHalt;
  }
  if (wanted == kNoCommand) {
    pending_command_ = kNoCommand;
    return;
  }
  if (pending_command_ != wanted || now_ns >= next_command_ns_) {
    if (is_start(wanted)) {
      send_start(goal_mode_, now_ns);
    } else {
      send(wanted, device_endpoint_, now_ns);
    }
    pending_command_ = wanted;
    next_command_ns_ = now_ns + to_ns(params_.command_retry_period);
  }
}

void DeviceClient::receive_all() {
  for (int i = 0; i < kMaxDatagramsPerPass; ++i) {
    fw::Endpoint from;
    const ReceiveResult result =
        socket_.receive(rx_buffer_, sizeof(rx_buffer_), &from, std::chrono::milliseconds(0));
    const int64_t arrival_ns = host_now_ns();
    if (result.status == ReceiveStatus::kTimeout) return;
    if (result.status == ReceiveStatus::kError) {
      core_log().debug("device client: receive failed: {}", std::strerror(result.error_number));
      return;
    }
    if (result.status == ReceiveStatus::kTruncated || result.length > wire::kMaxDatagram) {
      work_.decode.count(wire::DecodeError::kOversize);
      continue;
    }
    handle_datagram(rx_buffer_, result.length, from, arrival_ns);
  }
}

void DeviceClient::handle_datagram(const uint8_t* data, size_t len, const fw::Endpoint& from,
                                   int64_t arrival_ns) {
  const bool from_device = have_device_ && from == device_endpoint_;
  const bool searching = link_ == LinkState::kDiscovering || link_ == LinkState::kBinding ||
                         link_ == LinkState::kLost || link_ == LinkState::kRejected;
  if (link_ == LinkState::kIdle || link_ == LinkState::kStopped || (!from_device && !searching)) {
    ++work_.foreign;
    // A late answer to the discovery from a second device with our id: still worth saying.
    if (is_connected(link_) && len > 3 && data[3] == static_cast<uint8_t>(wire::Type::kHello)) {
      note_duplicate_hello(data, len, from, arrival_ns);
    }
    return;
  }
  const wire::DecodeError error = wire::decode(data, len, &rx_packet_);
  work_.decode.count(error);
  if (error != wire::DecodeError::kOk) return;
  const wire::Packet& packet = rx_packet_;
  const wire::Type type = packet.header.type;
  if (!wire::is_device_to_host(type)) {
    ++work_.unexpected;
    return;
  }

  if (link_ == LinkState::kTerminated) {
    // Only the answer to our Terminate matters now.
    if (from_device &&
        ((type == wire::Type::kAck && packet.payload.ack.command == wire::Type::kTerminate) ||
         (type == wire::Type::kReject &&
          packet.payload.reject.command == wire::Type::kTerminate))) {
      terminate_pending_ = false;
    }
    return;
  }

  if (type == wire::Type::kHello) {
    handle_hello(packet.payload.hello, from, arrival_ns);
    const bool current = have_device_ && from == device_endpoint_ &&
                         packet.payload.hello.device_id == device_id_ &&
                         packet.payload.hello.boot_id == boot_id_;
    if (!current) return;
  } else if (!from_device) {
    ++work_.foreign;
    return;
  }

  last_rx_ns_ = arrival_ns;
  work_.last_packet_ns = arrival_ns;
  const bool is_data = type == wire::Type::kImuBatch || type == wire::Type::kForceBatch;
  // After a loss, until a Hello confirms the boot, a control packet may come from a restarted
  // device (the Ack of our Check): keep it out of the sequence and clock state. Unsolicited
  // data only comes from a device still bound to us, i.e. the same boot.
  const bool trusted = hello_confirmed_ || is_data;
  // Devices number the datagrams to their bound host separately from those to anyone else
  // (discovery answers, rejects, pongs to strangers). Track only the bound host's sequence:
  // everything while connected; while re-binding only what a device sends its bound host.
  const bool to_bound_host =
      is_connected(link_) ||
      ((link_ == LinkState::kLost || link_ == LinkState::kBinding) && type != wire::Type::kHello &&
       type != wire::Type::kReject && type != wire::Type::kPong);
  SequenceVerdict verdict = SequenceVerdict::kInOrder;
  int64_t device_send_us = 0;
  if (trusted && to_bound_host) {
    verdict = sequence_.on_sequence(packet.header.seq);
    // A number seen before, or far behind: a duplicate on the wire, or a device that
    // restarted its sequence (a rebooted device still answers pings). Ask for its Hello.
    if (!is_new(verdict)) suspect_reboot(arrival_ns);
    if (is_data && !is_new(verdict)) return;  // duplicate or stale: already delivered
  }
  if (trusted) {
    const bool had_time = unwrap_.started();
    const int64_t previous_us = unwrap_.last_us();
    device_send_us = unwrap_.unwrap(packet.header.time_us);
    if (had_time && device_send_us < previous_us - kDeviceTimeJumpUs) {
      // The device clock went back: a reboot. Keep this packet out of the clock sync.
      suspect_reboot(arrival_ns);
    } else if (type != wire::Type::kPong) {
      clock_.add_arrival(device_send_us, arrival_ns);
    }
  }
  const bool deliver = verdict != SequenceVerdict::kReordered || params_.deliver_reordered;

  switch (type) {
    case wire::Type::kHello:
      break;
    case wire::Type::kAck:
      handle_ack(packet.payload.ack, arrival_ns);
      break;
    case wire::Type::kReject:
      handle_reject(packet.payload.reject, arrival_ns);
      break;
    case wire::Type::kImuBatch:
      infer_streaming(arrival_ns);
      handle_imu(packet.payload.imu, arrival_ns, deliver);
      break;
    case wire::Type::kForceBatch:
      infer_streaming(arrival_ns);
      handle_force(packet.payload.force, deliver);
      break;
    case wire::Type::kStatus:
      handle_status(packet.payload.status, arrival_ns);
      break;
    case wire::Type::kError:
      handle_error(packet.payload.error, arrival_ns);
      break;
    case wire::Type::kPong: {
      ++work_.pongs_received;
      const wire::Pong& pong = packet.payload.pong;
      const auto host_send_ns = static_cast<int64_t>(pong.host_time_ns);
      if (trusted && host_send_ns <= arrival_ns && arrival_ns - host_send_ns < 1'000'000'000) {
        clock_.add_round_trip(host_send_ns, unwrap_.unwrap(pong.device_rx_us), device_send_us,
                              arrival_ns);
      }
      break;
    }
    case wire::Type::kCalibrationProgress:
      handle_calibration(packet.payload.calibration);
      break;
    case wire::Type::kDebug:
      ++work_.debug_packets;
      work_.has_debug = true;
      work_.last_debug = packet.payload.debug;
      break;
    default:
      ++work_.unexpected;
      break;
  }
}

void DeviceClient::suspect_reboot(int64_t now_ns) {
  if (!hello_confirmed_) return;
  core_log().debug("device {}: sequence or clock went back, asking for its Hello",
                format_device_id(device_id_));
  hello_confirmed_ = false;
  next_hello_probe_ns_ = now_ns;
}

bool DeviceClient::selector_accepts(const wire::Hello& hello, const fw::Endpoint& from) const {
  if (selector_id_) return hello.device_id == *selector_id_;
  if (selector_endpoint_) return from == *selector_endpoint_;
  return true;
}

void DeviceClient::handle_hello(const wire::Hello& hello, const fw::Endpoint& from,
                                int64_t now_ns) {
  if (!category_matches(params_.category, hello.category)) {
    ++work_.foreign;
    return;
  }
  if (link_ == LinkState::kDiscovering) {
    if (!selector_accepts(hello, from)) {
      ++work_.foreign;
      return;
    }
    const std::string scale_problem = check_full_scales(hello);
    if (!scale_problem.empty()) {
      work_.problem = "device " + format_device_id(hello.device_id) + ": " + scale_problem;
      if (!problem_logged_) core_log().error("{}; ignoring it", work_.problem);
      problem_logged_ = true;
      return;
    }
    const bool explicit_selector = selector_id_ || selector_endpoint_;
    if (!explicit_selector && hello.state != wire::SessionState::kUnbound) {
      if (!busy_candidate_) busy_candidate_ = make_discovered_device(hello, from);
      return;
    }
    adopt_device(hello, from);
    core_log().info("device {} found at {} ({}), binding", format_device_id(device_id_),
                 to_string(from), availability_name(hello.state));
    enter(LinkState::kBinding, now_ns);
    send_check(now_ns);
    return;
  }

  if (!have_device_) {
    ++work_.foreign;
    return;
  }
  if (hello.device_id != device_id_) {
    if (from == device_endpoint_) {
      refuse_other_device(hello, now_ns);
    } else {
      ++work_.foreign;  // another cube somewhere, answering the rediscovery
    }
    return;
  }
  if (from != device_endpoint_ && !accept_move(from, now_ns)) return;
  if (hello.boot_id != boot_id_) {
    const std::string scale_problem = check_full_scales(hello);
    if (!scale_problem.empty()) {
      work_.problem = "device " + format_device_id(hello.device_id) + ": " + scale_problem;
      core_log().error("{}; ignoring it", work_.problem);
      return;
    }
    core_log().info(
        "device {} restarted (boot {:08x} -> {:08x}): resetting sequence, clock and "
        "time unwrapping",
        format_device_id(device_id_), boot_id_, hello.boot_id);
    ++work_.reboots_seen;
    // Forgets any Ack received meanwhile: it may have come from either boot. The new boot
    // gets a Check of its own below.
    adopt_device(hello, from);
    if (is_connected(link_)) enter(LinkState::kBinding, now_ns);
  } else if (!hello_confirmed_) {
    hello_confirmed_ = true;
    if (bind_acked_ && !is_connected(link_)) {
      // The Check was acknowledged by this very boot: bound.
      on_bound(acked_state_, now_ns);
      return;
    }
  }
  hello_confirmed_ = true;
  if (link_ == LinkState::kLost || link_ == LinkState::kBinding) send_check(now_ns);
}

void DeviceClient::refuse_other_device(const wire::Hello& hello, int64_t now_ns) {
  // Once bound, the link stays with its device: a configured id is a contract, and the
  // tracker's calibration and state are that cube's. (Another cube that took the address after
  // ours went away would otherwise be bound by the re-bind, and held.)
  ++work_.other_device_hellos;
  const std::string ours = format_device_id(device_id_);
  const std::string why = selector_id_ ? "the device configured is " + ours
                                       : "this link stays with the device it bound first, " + ours;
  work_.problem = "device " + format_device_id(hello.device_id) + " answers at " +
                  to_string(device_endpoint_) + ", where device " + ours +
                  " was: not binding it (" + why + ")";
  if (last_other_device_log_ns_ == 0 || now_ns - last_other_device_log_ns_ > kErrorRelogNs) {
    core_log().warn("{}", work_.problem);
    last_other_device_log_ns_ = now_ns;
  }
}

void DeviceClient::note_duplicate_hello(const uint8_t* data, size_t len,
                                        const fw::Endpoint& from, int64_t now_ns) {
  if (wire::decode(data, len, &rx_packet_) != wire::DecodeError::kOk ||
      rx_packet_.header.type != wire::Type::kHello ||
      rx_packet_.payload.hello.device_id != device_id_ || from == device_endpoint_) {
    return;
  }
  report_duplicate(from, now_ns);
}

void DeviceClient::report_duplicate(const fw::Endpoint& from, int64_t now_ns) {
  ++work_.duplicate_id_hellos;
  if (last_duplicate_log_ns_ == 0 || now_ns - last_duplicate_log_ns_ > kErrorRelogNs) {
    core_log().warn("two devices answer with id {}: at {} ({}) and at {}; keeping the first",
                    format_device_id(device_id_), to_string(device_endpoint_), to_string(link_),
                    to_string(from));
    last_duplicate_log_ns_ = now_ns;
  }
}

bool DeviceClient::accept_move(const fw::Endpoint& from, int64_t now_ns) {
  // Our id from a second address while the first still answers: two devices with one id (a
  // cloned MAC, a simulator started twice). The first is kept; switching would bind both. With
  // an address as the selector the device never moves: the address is what was asked for.
  const bool current_answers =
      is_connected(link_) || link_ == LinkState::kRejected ||
      (link_ == LinkState::kBinding && last_rx_ns_ >= state_since_ns_);
  if (current_answers || selector_endpoint_) {
    report_duplicate(from, now_ns);
    return false;
  }
  core_log().info("device {} moved from {} to {}", format_device_id(device_id_),
                  to_string(device_endpoint_), to_string(from));
  device_endpoint_ = from;
  work_.device.endpoint = from;
  // Found there: binding. A second device with our id answering meanwhile is then a duplicate.
  if (link_ == LinkState::kLost) enter(LinkState::kBinding, now_ns);
  return true;
}

void DeviceClient::adopt_device(const wire::Hello& hello, const fw::Endpoint& from) {
  have_device_ = true;
  device_endpoint_ = from;
  device_id_ = hello.device_id;
  boot_id_ = hello.boot_id;
  hello_ = hello;
  hello_confirmed_ = true;
  busy_candidate_.reset();
  converter_ = SampleConverter(hello);
  reset_boot_state();
  device_state_ = hello.state;
  work_.device.known = true;
  work_.device.id = format_device_id(hello.device_id);
  work_.device.device_id = hello.device_id;
  work_.device.boot_id = hello.boot_id;
  work_.device.endpoint = from;
  work_.device.name = device_name(hello);
  work_.device.firmware = firmware_version(hello);
  work_.device.hello = hello;
}

void DeviceClient::reset_boot_state() {
  sequence_.restart_sequence();
  unwrap_.reset();
  clock_.reset();
  latency_.clear();
  last_imu_device_us_ = INT64_MIN;
  last_imu_host_ns_ = INT64_MIN + 1;
  last_force_device_us_ = INT64_MIN;
  last_force_host_ns_ = INT64_MIN + 1;
  device_state_known_ = false;
  pending_command_ = kNoCommand;
  bind_acked_ = false;
}

void DeviceClient::handle_ack(const wire::Ack& ack, int64_t now_ns) {
  switch (ack.command) {
    case wire::Type::kCheck:
      if (!hello_confirmed_ && !is_connected(link_)) {
        // After a loss: bound, but to which boot? Wait for the Hello (probed meanwhile).
        bind_acked_ = true;
        acked_state_ = ack.state;
        device_state_ = ack.state;
      } else {
        on_bound(ack.state, now_ns);
      }
      break;
    case wire::Type::kStartNormal:
    case wire::Type::kStartExtended:
    case wire::Type::kStartDebug:
    case wire::Type::kHalt:
      if (pending_command_ == ack.command) pending_command_ = kNoCommand;
      apply_device_state(ack.state, now_ns);
      break;
    case wire::Type::kKeepalive:
      apply_device_state(ack.state, now_ns);
      break;
    case wire::Type::kCalibrate:
      calibration_send_pending_ = false;
      if (work_.calibration.phase == CalibrationPhase::kRequested) {
        work_.calibration.phase = CalibrationPhase::kRunning;
        notify_calibration();
      }
      break;
    default:
      ++work_.unexpected;
      break;
  }
}

void DeviceClient::on_bound(wire::SessionState device_state, int64_t now_ns) {
  bind_acked_ = false;
  // A Check is acknowledged with the state after it: bound, or still streaming/halted when
  // the device had kept our binding.
  if (device_state == wire::SessionState::kUnbound) device_state = wire::SessionState::kBound;
  apply_device_state(device_state, now_ns);
}

void DeviceClient::apply_device_state(wire::SessionState device_state, int64_t now_ns) {
  device_state_ = device_state;
  device_state_known_ = true;
  // Not connected and the boot not confirmed: a report from a restarted device must not
  // revive the link before its Hello has reset the per-boot state.
  if (!hello_confirmed_ && !is_connected(link_)) return;
  switch (device_state) {
    case wire::SessionState::kUnbound:
      // The device forgot us (its bind timeout, or a reboot not yet seen): bind again, and
      // restart the stream only once a Hello has told which boot this is.
      if (link_ != LinkState::kBinding) {
        core_log().info("device {}: no longer bound, binding again", format_device_id(device_id_));
        suspect_reboot(now_ns);  // the Check follows the Hello (handle_hello)
        enter(LinkState::kBinding, now_ns);
      }
      break;
    case wire::SessionState::kBound:
      enter(LinkState::kBound, now_ns);
      break;
    case wire::SessionState::kStreamingNormal:
    case wire::SessionState::kStreamingExtended:
    case wire::SessionState::kStreamingDebug:
      enter(LinkState::kStreaming, now_ns);
      break;
    case wire::SessionState::kHalted:
      enter(LinkState::kHalted, now_ns);
      break;
  }
}

void DeviceClient::handle_reject(const wire::Reject& reject, int64_t now_ns) {
  switch (reject.reason) {
    case wire::RejectReason::kBoundToOtherHost:
      work_.problem = "device " + format_device_id(device_id_) + " at " +
                      to_string(device_endpoint_) + " is bound to another host";
      if (link_ != LinkState::kRejected) core_log().warn("{}", work_.problem);
      enter(LinkState::kRejected, now_ns);
      next_check_ns_ = now_ns + to_ns(params_.rejected_retry_period);
      break;
    case wire::RejectReason::kNotBound:
      if (reject.command == wire::Type::kCalibrate && calibration_send_pending_) {
        // Sent again once bound.
        calibration_attempts_ = 0;
      }
      device_state_ = wire::SessionState::kUnbound;
      if (link_ != LinkState::kBinding && link_ != LinkState::kLost) {
        apply_device_state(wire::SessionState::kUnbound, now_ns);
      }
      break;
    case wire::RejectReason::kBusy:
    case wire::RejectReason::kUnsupported:
      if (reject.command == wire::Type::kCalibrate) {
        calibration_send_pending_ = false;
        work_.calibration.phase = CalibrationPhase::kRejected;
        work_.calibration.reject_reason = reject.reason;
        core_log().warn("device {}: calibration rejected ({})", format_device_id(device_id_),
                     reject.reason == wire::RejectReason::kBusy ? "busy" : "unsupported");
        notify_calibration();
      } else {
        ++work_.unexpected;
      }
      break;
  }
}

void DeviceClient::infer_streaming(int64_t now_ns) {
  // Data while lost: the device never stopped (our link hiccuped). Data while bound: the
  // Start's Ack was lost. Data while halted is still in flight from before the halt: ignored.
  if (link_ == LinkState::kLost) {
    core_log().info("device {}: data again, stream resumed", format_device_id(device_id_));
    enter(LinkState::kStreaming, now_ns);
  } else if (link_ == LinkState::kBound) {
    enter(LinkState::kStreaming, now_ns);
  }
}

void DeviceClient::handle_imu(const wire::ImuBatch& batch, int64_t arrival_ns, bool deliver) {
  for (uint8_t i = 0; i < batch.count; ++i) {
    const wire::ImuSample& raw = batch.samples[i];
    const int64_t device_us = unwrap_.unwrap(raw.t_us);
    ++work_.imu_samples;
    if (!deliver) {
      ++work_.late_samples_dropped;
      continue;
    }
    const int64_t host_ns = monotonic_host_ns(clock_.to_host_ns(device_us), device_us,
                                              &last_imu_device_us_, &last_imu_host_ns_);
    if (!imu_queue_.try_push(converter_.convert(raw, device_us, host_ns))) ++work_.imu_overruns;
    latency_.add(static_cast<double>(arrival_ns - host_ns) / 1000.0);
  }
  if (deliver && batch.count > 0) wake_consumer();
}

void DeviceClient::handle_force(const wire::ForceBatch& batch, bool deliver) {
  for (uint8_t i = 0; i < batch.count; ++i) {
    const wire::ForceReading& raw = batch.readings[i];
    const int64_t device_us = unwrap_.unwrap(raw.t_us);
    ++work_.force_samples;
    if (!deliver) {
      ++work_.late_samples_dropped;
      continue;
    }
    const int64_t host_ns = monotonic_host_ns(clock_.to_host_ns(device_us), device_us,
                                              &last_force_device_us_, &last_force_host_ns_);
    if (!force_queue_.try_push(converter_.convert(raw, device_us, host_ns))) {
      ++work_.force_overruns;
    }
  }
  if (deliver && batch.count > 0) wake_consumer();
}

void DeviceClient::handle_status(const wire::Status& status, int64_t now_ns) {
  work_.has_status = true;
  work_.last_status = status;
  apply_device_state(status.state, now_ns);
}

void DeviceClient::handle_error(const wire::Error& error, int64_t now_ns) {
  const std::string text(error.text, strnlen(error.text, wire::kErrorTextLen));
  const bool repeated = work_.has_error && work_.last_error.code == error.code &&
                        work_.last_error.detail == error.detail && work_.last_error_text == text;
  ++work_.errors_received;
  work_.has_error = true;
  work_.last_error = error;
  work_.last_error_text = text;
  if (!repeated || now_ns - last_error_log_ns_ > kErrorRelogNs) {
    core_log().warn("device {} reports an error: {} (code {}, detail 0x{:x})",
                 format_device_id(device_id_), text, static_cast<int>(error.code), error.detail);
    last_error_log_ns_ = now_ns;
  }
}

void DeviceClient::handle_calibration(const wire::CalibrationProgress& progress) {
  calibration_send_pending_ = false;
  CalibrationStatus& status = work_.calibration;
  status.kind = progress.kind;
  status.percent = progress.percent;
  switch (progress.state) {
    case wire::CalibrationState::kRunning:
      status.phase = CalibrationPhase::kRunning;
      break;
    case wire::CalibrationState::kDone:
      status.phase = CalibrationPhase::kDone;
      break;
    case wire::CalibrationState::kFailed:
      status.phase = CalibrationPhase::kFailed;
      break;
  }
  std::copy(std::begin(progress.values), std::end(progress.values), std::begin(status.values));
  status.spread = progress.spread;
  if (status.phase == CalibrationPhase::kDone || status.phase == CalibrationPhase::kFailed) {
    core_log().info("device {}: calibration {} (spread {:.4g})", format_device_id(device_id_),
                 to_string(status.phase), status.spread);
  }
  notify_calibration();
}

void DeviceClient::notify_calibration() {
  if (calibration_callback_) calibration_callback_(work_.calibration);
}

void DeviceClient::enter(LinkState next, int64_t now_ns) {
  if (next == link_) return;
  core_log().debug("device {}: {} -> {}", have_device_ ? format_device_id(device_id_) : "?",
                to_string(link_), to_string(next));
  if (is_connected(next) && !is_connected(link_)) {
    if (!was_connected_) {
      core_log().info("device {} at {}: bound", format_device_id(device_id_),
                   to_string(device_endpoint_));
    } else if (link_ == LinkState::kLost || link_ == LinkState::kBinding) {
      ++work_.rebinds;
      core_log().info("device {} at {}: connected again", format_device_id(device_id_),
                   to_string(device_endpoint_));
    }
    was_connected_ = true;
    work_.problem.clear();
    problem_logged_ = false;
    next_keepalive_ns_ = now_ns + to_ns(params_.keepalive_interval);
    next_ping_ns_ = now_ns;
    pings_since_bind_ = 0;
    next_hello_probe_ns_ = now_ns;
  }
  link_ = next;
  state_since_ns_ = now_ns;
  state_.store(next, std::memory_order_release);
  publish(now_ns);
  wake_consumer();
}

void DeviceClient::enter_lost(int64_t now_ns) {
  const auto silent_ms = (now_ns - last_rx_ns_) / 1'000'000;
  core_log().warn("device {} at {}: lost (nothing received for {} ms), re-binding",
               format_device_id(device_id_), to_string(device_endpoint_), silent_ms);
  ++work_.times_lost;
  hello_confirmed_ = false;
  pending_command_ = kNoCommand;
  next_check_ns_ = now_ns;
  next_hello_probe_ns_ = now_ns;
  next_discovery_ns_ = now_ns;
  enter(LinkState::kLost, now_ns);
}

void DeviceClient::terminate_handshake() {
  const bool maybe_bound = link_ == LinkState::kBinding || link_ == LinkState::kLost ||
                           is_connected(link_) || terminate_pending_;
  if (!maybe_bound || !have_device_) return;
  if (link_ != LinkState::kTerminated) {
    enter(LinkState::kTerminated, host_now_ns());
    terminate_pending_ = true;
    terminate_attempts_ = 0;
    next_terminate_ns_ = 0;
  }
  const int64_t deadline_ns = host_now_ns() + to_ns(params_.terminate_timeout);
  while (terminate_pending_) {
    const int64_t now_ns = host_now_ns();
    if (now_ns >= deadline_ns) break;
    if (now_ns >= next_terminate_ns_) {
      send(wire::Type::kTerminate, device_endpoint_, now_ns);
      next_terminate_ns_ = now_ns + kTerminateResendNs;
    }
    socket_.wait_readable(std::chrono::milliseconds(5));
    receive_all();
  }
  if (terminate_pending_) {
    core_log().debug("device {}: terminate not acknowledged", format_device_id(device_id_));
  }
  terminate_pending_ = false;
}

bool DeviceClient::send_packet(wire::Packet& packet, const fw::Endpoint& to, int64_t now_ns) {
  packet.header.flags = 0;
  packet.header.seq = tx_seq_++;
  packet.header.time_us = static_cast<uint32_t>(now_ns / 1000);
  const size_t len = wire::encode(packet, tx_buffer_, sizeof(tx_buffer_));
  if (len == 0) {
    core_log().error("device client: cannot encode a packet of type 0x{:02x}",
                  static_cast<int>(packet.header.type));
    return false;
  }
  if (!socket_.send_to(to, tx_buffer_, len)) {
    ++work_.send_failures;
    return false;
  }
  return true;
}

bool DeviceClient::send(wire::Type type, const fw::Endpoint& to, int64_t now_ns) {
  tx_packet_ = wire::Packet{};
  tx_packet_.header.type = type;
  if (type == wire::Type::kDiscover) tx_packet_.payload.discover.category = params_.category;
  return send_packet(tx_packet_, to, now_ns);
}

void DeviceClient::send_discover_all(int64_t now_ns) {
  for (const fw::Endpoint& target : discovery_targets_) {
    send(wire::Type::kDiscover, target, now_ns);
  }
}

void DeviceClient::send_check(int64_t now_ns) {
  // A Check binds whatever device answers at the address: only once a Hello from there has
  // confirmed that it is ours (its id; which boot) since the link was last in doubt.
  if (!hello_confirmed_) return;
  tx_packet_ = wire::Packet{};
  tx_packet_.header.type = wire::Type::kCheck;
  tx_packet_.payload.check.flags = params_.calibrate_on_bind ? wire::kCheckCalibrate : 0;
  send_packet(tx_packet_, device_endpoint_, now_ns);
  const auto period = link_ == LinkState::kRejected ? params_.rejected_retry_period
                      : link_ == LinkState::kLost   ? params_.rebind_period
                                                    : params_.command_retry_period;
  next_check_ns_ = now_ns + to_ns(period);
}

void DeviceClient::send_start(StreamMode mode, int64_t now_ns) {
  tx_packet_ = wire::Packet{};
  tx_packet_.header.type = start_command(mode);
  tx_packet_.payload.start.imu_batch = params_.imu_batch;
  send_packet(tx_packet_, device_endpoint_, now_ns);
}

void DeviceClient::send_ping(int64_t now_ns) {
  tx_packet_ = wire::Packet{};
  tx_packet_.header.type = wire::Type::kPing;
  tx_packet_.payload.ping.host_time_ns = static_cast<uint64_t>(now_ns);
  if (send_packet(tx_packet_, device_endpoint_, now_ns)) ++work_.pings_sent;
}

void DeviceClient::send_calibrate(int64_t now_ns) {
  tx_packet_ = wire::Packet{};
  tx_packet_.header.type = wire::Type::kCalibrate;
  tx_packet_.payload.calibrate.kind = work_.calibration.kind;
  tx_packet_.payload.calibrate.duration_ms = calibration_duration_ms_;
  send_packet(tx_packet_, device_endpoint_, now_ns);
}

void DeviceClient::publish(int64_t now_ns) {
  work_.state = link_;
  work_.device_state = device_state_;
  work_.snapshot_ns = now_ns;
  const SequenceCounts& counts = sequence_.counts();
  work_.datagrams = counts.received;
  work_.lost = counts.lost;
  work_.duplicates = counts.duplicates;
  work_.reordered = counts.reordered;
  work_.stale = counts.stale;
  work_.malformed = work_.decode.total_dropped();
  work_.latency = latency_.percentiles();
  work_.clock_synchronized = clock_.has_estimate();
  work_.clock_offset_us = clock_.offset_us();
  work_.clock_drift_ppm = clock_.drift_ppm();
  work_.clock_delay_bias_us = clock_.delay_bias_us();
  work_.rtt = clock_.rtt();
  {
    std::lock_guard lock(stats_mutex_);
    published_ = work_;
  }
  stats_changed_.notify_all();
  next_publish_ns_ = now_ns + to_ns(params_.stats_period);
}

}  // namespace cubexr::protocol

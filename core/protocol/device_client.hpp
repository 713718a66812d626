// The host's link to one device: discovery, bind, stream control, keepalive, loss detection and
// automatic re-bind, clock sync, and decoded SI samples on the host clock.
//
// Threading (one design, no alternative entry points):
//  * The client owns one I/O thread, started by the first connect() and joined by stop() (or the
//    destructor). Only that thread touches the socket and the protocol state.
//  * connect(), start(), halt(), terminate(), request_calibration() and stop() may be called from
//    any thread: they post a request to the I/O thread (a short mutex-protected list plus an
//    eventfd wake-up) and return; connect() then waits for the outcome.
//  * Samples leave through two single-producer/single-consumer queues (pop_imu, pop_force):
//    exactly one consumer thread per queue; the I/O thread never blocks on them and never
//    allocates per sample. A full queue drops the sample and counts an overrun.
//  * stats() returns a copy of a snapshot the I/O thread publishes every stats_period and on
//    every state change (a mutex that the sample path never takes).
//  * Calibration callbacks run on the I/O thread: keep them short.
//
// The client keeps a goal (bound / streaming in a mode / halted) and converges the device to it:
// commands are re-sent until acknowledged, and after a loss (no datagram for 250 ms while
// streaming, 3 s otherwise) it asks the last address for its Hello and rediscovers by id every
// rebind_period; when the device answers — a restarted one with a new boot id resets sequence
// tracking, clock sync and time unwrapping — it binds again and restarts the stream.
//
// Once bound, the link stays with that device (its id): a Check goes to an address only after a
// Hello from there has confirmed the id, so another device that answers at the address (a cube
// started where ours was) is reported (stats().problem, a warning) and never bound; our id from
// a second address while the first answers (two devices with one id) is reported and ignored,
// and is taken as the device's new address only when the first has gone silent.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/protocol/clock_sync.hpp"
#include "core/protocol/device_time.hpp"
#include "core/protocol/discovery.hpp"
#include "core/protocol/latency_window.hpp"
#include "core/protocol/sample_converter.hpp"
#include "core/protocol/samples.hpp"
#include "core/protocol/sequence_tracker.hpp"
#include "core/protocol/spsc_queue.hpp"
#include "core/protocol/wakeup.hpp"
#include "core/protocol/udp_socket.hpp"
#include "firmware/core/hal.hpp"
#include "firmware/core/wire.hpp"

namespace cubexr::protocol {

enum class StreamMode : uint8_t {
  kNormal,    // S: IMU and forces
  kExtended,  // SM: plus die temperature and the auxiliary analog channel
  kDebug,     // D: extended plus Debug packets
};
const char* to_string(StreamMode mode);
std::optional<StreamMode> parse_stream_mode(std::string_view text);  // "normal", ...

enum class LinkState : uint8_t {
  kIdle,         // connect() not called yet
  kDiscovering,  // looking for the device
  kBinding,      // found; Check sent, waiting for the Ack
  kBound,        // bound, not streaming
  kStreaming,
  kHalted,
  kLost,        // was bound; silent for the lost timeout; re-binding every rebind_period
  kRejected,    // the device is bound to another host (Check retried every rejected_retry)
  kTerminated,  // unbound by terminate()
  kStopped,     // the I/O thread has ended
};
const char* to_string(LinkState state);
// Bound, streaming or halted.
bool is_connected(LinkState state);

enum class ConnectResult : uint8_t {
  kConnected,  // bound (the stream may still be starting)
  kNotFound,   // no matching device answered discovery in time
  kRejected,   // the device is bound to another host
  kTimeout,    // found, but the bind was not acknowledged in time
};
const char* to_string(ConnectResult result);

struct DeviceClientParams {
  // Which device: an id ("a4cf12f0e1d2", colons allowed), or an endpoint ("10.0.0.7:51730",
  // "cube.local"; the default port is targets.device_port). Empty: the first free device of
  // the category (a busy one only when no free one answers within a discovery period).
  // Hex-only text is read as an id.
  std::string device;
  // Category asked for in discovery (kGeneral = any).
  wire::Category category = wire::Category::kInstrumentedObject;
  DiscoveryTargets targets;
  // Local socket (port 0 = ephemeral).
  fw::Endpoint bind{0, 0};

  // Seed ch. 3: the bound host sends a keepalive every 5 s (the device unbinds after 15 s).
  std::chrono::milliseconds keepalive_interval{wire::kKeepaliveIntervalMs};
  // Lost when no datagram came for this long while streaming...
  std::chrono::milliseconds streaming_lost_timeout{250};
  // ... or for this long while bound or halted (only 1 Hz Status, pongs and acks then).
  std::chrono::milliseconds idle_lost_timeout{3000};
  // While lost: Check to the last address and rediscovery by id, this often.
  std::chrono::milliseconds rebind_period{100};
  // While discovering: Discover to every target, this often.
  std::chrono::milliseconds discovery_period{250};
  // A command that was not acknowledged is re-sent after this long.
  std::chrono::milliseconds command_retry_period{200};
  // While rejected (bound elsewhere): Check again this often, in case the other host lets go.
  std::chrono::milliseconds rejected_retry_period{1000};
  // Pings for the round-trip clock sync (2 Hz); 0 = no pings. After every bind the first
  // ping_burst_count go out ping_burst_period apart, so the sync converges within a second.
  std::chrono::milliseconds ping_period{500};
  int ping_burst_count = 20;
  std::chrono::milliseconds ping_burst_period{25};
  // stop(): how long to wait for the Terminate's Ack (re-sent every 100 ms meanwhile).
  std::chrono::milliseconds terminate_timeout{300};
  // How often stats() is refreshed.
  std::chrono::milliseconds stats_period{50};

  // Samples per ImuBatch asked for in Start (0 = the device's default).
  uint8_t imu_batch = 0;
  // Check with the calibrate flag (gyro bias on bind).
  bool calibrate_on_bind = false;
  // Late (reordered) datagrams are counted either way; their samples are queued only when
  // this is set, because the consumers (fusion) expect non-decreasing sample times.
  bool deliver_reordered = false;

  // Queue capacities (powers of two): 8192 IMU samples = 8 s at 1 kHz.
  size_t imu_queue_capacity = 8192;
  size_t force_queue_capacity = 4096;
  // Latency percentiles are over the last this many IMU samples.
  size_t latency_window = 2048;
  ClockSyncParams clock;
};

enum class CalibrationPhase : uint8_t {
  kIdle,       // none requested
  kRequested,  // sent, no answer yet
  kRunning,    // acknowledged / progress coming
  kDone,
  kFailed,    // the device reported failure (e.g. the cube moved)
  kRejected,  // the device refused (busy, unsupported, not bound) or never answered
};
const char* to_string(CalibrationPhase phase);

struct CalibrationStatus {
  CalibrationPhase phase = CalibrationPhase::kIdle;
  wire::CalibrationKind kind = wire::CalibrationKind::kGyroBias;
  uint8_t percent = 0;
  float values[3] = {0, 0, 0};  // the result when done (see wire::CalibrationKind)
  float spread = 0;
  wire::RejectReason reject_reason = wire::RejectReason::kUnsupported;  // for kRejected
};
using CalibrationCallback = std::function<void(const CalibrationStatus&)>;

struct DeviceInfo {
  bool known = false;  // a Hello has been received
  std::string id;      // "a4cf12f0e1d2"
  uint64_t device_id = 0;
  uint32_t boot_id = 0;
  fw::Endpoint endpoint;
  std::string name;
  std::string firmware;
  wire::Hello hello;
};

struct DeviceClientStats {
  LinkState state = LinkState::kIdle;
  wire::SessionState device_state = wire::SessionState::kUnbound;  // as last reported
  std::string problem;  // the current trouble in words ("bound to another host"), or empty
  DeviceInfo device;
  fw::Endpoint local_endpoint;
  int64_t snapshot_ns = 0;     // host time of this snapshot
  int64_t last_packet_ns = 0;  // host time of the last datagram from the device (0: none)

  // Samples.
  uint64_t imu_samples = 0;  // received (queued or overrun)
  uint64_t force_samples = 0;
  uint64_t imu_overruns = 0;  // dropped because the consumer did not keep up
  uint64_t force_overruns = 0;
  uint64_t late_samples_dropped = 0;  // in reordered datagrams (see deliver_reordered)

  // Datagrams from the device, by sequence number (see SequenceTracker).
  uint64_t datagrams = 0;  // distinct
  uint64_t lost = 0;
  uint64_t duplicates = 0;
  uint64_t reordered = 0;
  uint64_t stale = 0;

  // Dropped input.
  wire::DecodeStats decode;    // per reason
  uint64_t malformed = 0;      // decode.total_dropped()
  uint64_t foreign = 0;        // from addresses other than the device's, or other devices
  // Hellos of another device from the bound device's address (a cube started where ours was:
  // not bound unless device.id is that address) and of the device's own id from a second
  // address while the first answers (two cubes with one id: the first is kept).
  uint64_t other_device_hellos = 0;
  uint64_t duplicate_id_hellos = 0;
  uint64_t unexpected = 0;     // valid but out of place (host-to-device types, stray acks)
  uint64_t send_failures = 0;  // datagrams the local stack refused

  // Session.
  uint64_t keepalives_sent = 0;
  uint64_t pings_sent = 0;
  uint64_t pongs_received = 0;
  uint32_t times_lost = 0;    // transitions into kLost
  uint32_t rebinds = 0;       // returns to a connected state after a loss or a dropped binding
  uint32_t reboots_seen = 0;  // Hellos with a new boot id of the same device

  // Timing.
  LatencyPercentiles latency;  // arrival − sample host time, µs
  bool clock_synchronized = false;
  double clock_offset_us = 0;  // host − device
  double clock_drift_ppm = 0;
  double clock_delay_bias_us = 0;
  RttStats rtt;

  // Device reports.
  bool has_status = false;
  wire::Status last_status;
  uint32_t errors_received = 0;
  bool has_error = false;
  wire::Error last_error;
  std::string last_error_text;  // "IMU missing: WHO_AM_I read 0x00"
  uint64_t debug_packets = 0;
  bool has_debug = false;
  wire::Debug last_debug;
  CalibrationStatus calibration;
};

class DeviceClient {
 public:
  // Opens the socket (throws std::system_error) and parses the selector (throws
  // std::invalid_argument). No thread and no traffic yet.
  explicit DeviceClient(DeviceClientParams params);
  // stop().
  ~DeviceClient();
  DeviceClient(const DeviceClient&) = delete;
  DeviceClient& operator=(const DeviceClient&) = delete;

  // Starts the I/O thread if needed, asks it to find and bind the device, and waits up to
  // `timeout` for the outcome. On anything but kConnected the client keeps trying in the
  // background (stats().state / problem tell where it stands); call stop() to give up.
  ConnectResult connect(std::chrono::milliseconds timeout);
  // Asks for streaming in `mode` (kept as the goal: restarted after every re-bind).
  void start(StreamMode mode);
  // Stop streaming, stay bound.
  void halt();
  // Unbind (T); the client stays terminated until connect() is called again.
  void terminate();
  // Terminate when bound, end the I/O thread. Idempotent.
  void stop();
  // On-device calibration; progress goes to `on_progress` (I/O thread) and stats().calibration.
  void request_calibration(wire::CalibrationKind kind, uint16_t duration_ms,
                           CalibrationCallback on_progress = {});

  // Consumer side of the sample queues (one consumer thread each).
  bool pop_imu(ImuSample& sample) { return imu_queue_.try_pop(sample); }
  // The consumer's wake-up: notified (from the I/O thread) after every datagram that delivered
  // samples and on every link change. Not owned; set before start(), or nullptr to clear.
  void set_wakeup(Wakeup* wakeup) { wakeup_.store(wakeup, std::memory_order_release); }
  bool pop_force(ForceSample& sample) { return force_queue_.try_pop(sample); }

  LinkState state() const { return state_.load(std::memory_order_acquire); }
  DeviceClientStats stats() const;
  // Waits until `predicate(stats)` holds (checked on every publication) or the timeout.
  bool wait_for(const std::function<bool(const DeviceClientStats&)>& predicate,
                std::chrono::milliseconds timeout) const;
  const fw::Endpoint& local_endpoint() const { return socket_.local_endpoint(); }
  const DeviceClientParams& params() const { return params_; }

 private:
  enum class Goal : uint8_t { kNone, kBound, kStream, kHalt };
  struct Request {
    enum class Kind : uint8_t { kConnect, kStart, kHalt, kTerminate, kCalibrate, kStop };
    explicit Request(Kind request_kind) : kind(request_kind) {}
    Kind kind;
    StreamMode mode = StreamMode::kNormal;
    wire::CalibrationKind calibration_kind = wire::CalibrationKind::kGyroBias;
    uint16_t duration_ms = 0;
    CalibrationCallback on_progress;
  };

  void post(Request request);
  void ensure_thread();
  void run();

  // I/O thread only.
  bool handle_requests(int64_t now_ns);  // true when stop was requested
  void tick(int64_t now_ns);
  void receive_all();
  void handle_datagram(const uint8_t* data, size_t len, const fw::Endpoint& from,
                       int64_t arrival_ns);
  void handle_hello(const wire::Hello& hello, const fw::Endpoint& from, int64_t now_ns);
  void handle_ack(const wire::Ack& ack, int64_t now_ns);
  void handle_reject(const wire::Reject& reject, int64_t now_ns);
  void infer_streaming(int64_t now_ns);
  void handle_imu(const wire::ImuBatch& batch, int64_t arrival_ns, bool deliver);
  void handle_force(const wire::ForceBatch& batch, bool deliver);
  void handle_status(const wire::Status& status, int64_t now_ns);
  void handle_error(const wire::Error& error, int64_t now_ns);
  void handle_calibration(const wire::CalibrationProgress& progress);
  void terminate_handshake();

  void adopt_device(const wire::Hello& hello, const fw::Endpoint& from);
  // Another device's Hello from our device's address: counted, said, never bound.
  void refuse_other_device(const wire::Hello& hello, int64_t now_ns);
  // Our id from another address: a move (the device's address is silent) or a duplicate.
  bool accept_move(const fw::Endpoint& from, int64_t now_ns);
  // A datagram from elsewhere while connected that may be a Hello of our id (a duplicate).
  void note_duplicate_hello(const uint8_t* data, size_t len, const fw::Endpoint& from,
                            int64_t now_ns);
  void report_duplicate(const fw::Endpoint& from, int64_t now_ns);
  void reset_boot_state();
  bool selector_accepts(const wire::Hello& hello, const fw::Endpoint& from) const;
  // Sequence or clock went back: the device may have rebooted; probe its Hello.
  void suspect_reboot(int64_t now_ns);
  void enter(LinkState next, int64_t now_ns);
  void enter_lost(int64_t now_ns);
  void on_bound(wire::SessionState device_state, int64_t now_ns);
  void apply_device_state(wire::SessionState device_state, int64_t now_ns);
  void reconcile(int64_t now_ns);
  void notify_calibration();

  bool send(wire::Type type, const fw::Endpoint& to, int64_t now_ns);
  bool send_packet(wire::Packet& packet, const fw::Endpoint& to, int64_t now_ns);
  void send_discover_all(int64_t now_ns);
  void send_check(int64_t now_ns);
  void send_start(StreamMode mode, int64_t now_ns);
  void send_ping(int64_t now_ns);
  void send_calibrate(int64_t now_ns);

  void publish(int64_t now_ns);

  DeviceClientParams params_;
  std::optional<uint64_t> selector_id_;
  std::optional<fw::Endpoint> selector_endpoint_;
  std::vector<fw::Endpoint> discovery_targets_;
  UdpSocket socket_;
  int wake_fd_ = -1;

  // Requests (any thread -> I/O thread).
  std::mutex request_mutex_;
  std::vector<Request> requests_;
  std::vector<Request> requests_taken_;  // I/O thread's swap buffer
  std::thread thread_;
  std::mutex lifecycle_mutex_;
  bool stopped_ = false;

  // Published snapshot.
  mutable std::mutex stats_mutex_;
  mutable std::condition_variable stats_changed_;
  DeviceClientStats published_;
  std::atomic<LinkState> state_{LinkState::kIdle};
  std::atomic<Wakeup*> wakeup_{nullptr};
  void wake_consumer() {
    if (Wakeup* w = wakeup_.load(std::memory_order_acquire)) w->notify();
  }

  SpscQueue<ImuSample> imu_queue_;
  SpscQueue<ForceSample> force_queue_;

  // ---- I/O thread state ----
  DeviceClientStats work_;
  LinkState link_ = LinkState::kIdle;
  Goal goal_ = Goal::kNone;
  StreamMode goal_mode_ = StreamMode::kNormal;
  wire::SessionState device_state_ = wire::SessionState::kUnbound;
  bool device_state_known_ = false;
  bool have_device_ = false;
  fw::Endpoint device_endpoint_;
  uint64_t device_id_ = 0;
  uint32_t boot_id_ = 0;
  wire::Hello hello_;
  bool hello_confirmed_ = false;  // a Hello of the current boot since the last loss
  bool bind_acked_ = false;       // a Check was acknowledged while the boot was unconfirmed
  wire::SessionState acked_state_ = wire::SessionState::kBound;
  bool was_connected_ = false;  // bound at least once (a later bind is a re-bind)
  std::optional<DiscoveredDevice> busy_candidate_;
  bool problem_logged_ = false;

  int64_t state_since_ns_ = 0;
  int64_t last_rx_ns_ = 0;
  int64_t next_discovery_ns_ = 0;
  int64_t next_check_ns_ = 0;
  int64_t next_command_ns_ = 0;
  wire::Type pending_command_ = wire::Type::kHello;  // kHello = none pending
  int64_t next_keepalive_ns_ = 0;
  int64_t next_ping_ns_ = 0;
  int pings_since_bind_ = 0;
  int64_t next_hello_probe_ns_ = 0;
  int64_t next_publish_ns_ = 0;
  bool terminate_pending_ = false;
  int terminate_attempts_ = 0;
  int64_t next_terminate_ns_ = 0;
  int64_t last_error_log_ns_ = 0;
  int64_t last_other_device_log_ns_ = 0;
  int64_t last_duplicate_log_ns_ = 0;

  // Calibration.
  bool calibration_send_pending_ = false;
  int calibration_attempts_ = 0;
  int64_t next_calibration_ns_ = 0;
  uint16_t calibration_duration_ms_ = 0;
  CalibrationCallback calibration_callback_;

  // Newest delivered sample per stream (host times are kept non-decreasing).
  int64_t last_imu_device_us_ = INT64_MIN;
  int64_t last_imu_host_ns_ = INT64_MIN + 1;
  int64_t last_force_device_us_ = INT64_MIN;
  int64_t last_force_host_ns_ = INT64_MIN + 1;

  uint32_t tx_seq_ = 0;
  SequenceTracker sequence_;
  DeviceTimeUnwrapper unwrap_;
  ClockSync clock_;
  SampleConverter converter_;
  LatencyWindow latency_;
  wire::Packet rx_packet_;
  wire::Packet tx_packet_;
  uint8_t rx_buffer_[wire::kMaxDatagram + 1] = {};
  uint8_t tx_buffer_[wire::kMaxDatagram] = {};
};

}  // namespace cubexr::protocol

// Where the tracker's IMU and force samples come from: a DeviceClient it owns (a real or
// simulated cube over UDP), or samples injected by a test or a benchmark. Samples are on the
// host clock (core/protocol/samples.hpp) and come in time order.
//
// Threading: the tracker's fusion thread is the only consumer (pop_imu, pop_force, state,
// device_info); start() and stop() are called by the thread that starts and stops the tracker.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>

#include "core/protocol/device_client.hpp"
#include "core/protocol/samples.hpp"
#include "core/protocol/spsc_queue.hpp"
#include "core/protocol/wakeup.hpp"

namespace cubexr::tracker {

class SampleSource {
 public:
  virtual ~SampleSource() = default;
  // Begin delivering (connect and stream). Must not block for long.
  virtual void start() = 0;
  // End delivering; after it state() is kStopped (or whatever the source reports).
  virtual void stop() = 0;
  // Consumer side, never blocking, allocation-free.
  virtual bool pop_imu(protocol::ImuSample& sample) = 0;
  virtual bool pop_force(protocol::ForceSample& sample) = 0;
  // The link: kStreaming while samples flow; kLost when the device went silent.
  virtual protocol::LinkState state() const = 0;
  // The device's identity once known (the Hello); false until then or when the source has none.
  // May allocate: called rarely (until it returns true).
  virtual bool device_info(protocol::DeviceInfo& info) const = 0;
  // The consumer's wake-up, notified whenever samples were pushed or the link changed (before
  // start(); nullptr clears it). Without it the consumer finds samples at its next poll.
  virtual void set_wakeup(protocol::Wakeup* wakeup) = 0;
};

// The tracker's own DeviceClient: start() asks for streaming (discovery and binding happen in the
// client's I/O thread, in the background), stop() unbinds and ends the client's thread.
class DeviceSampleSource final : public SampleSource {
 public:
  // Throws as DeviceClient's constructor (socket, selector).
  explicit DeviceSampleSource(protocol::DeviceClientParams params,
                              protocol::StreamMode mode = protocol::StreamMode::kNormal);

  void start() override { client_.start(mode_); }
  void stop() override { client_.stop(); }
  bool pop_imu(protocol::ImuSample& sample) override { return client_.pop_imu(sample); }
  bool pop_force(protocol::ForceSample& sample) override { return client_.pop_force(sample); }
  protocol::LinkState state() const override { return client_.state(); }
  bool device_info(protocol::DeviceInfo& info) const override;
  void set_wakeup(protocol::Wakeup* wakeup) override { client_.set_wakeup(wakeup); }

  protocol::DeviceClient& client() { return client_; }

 private:
  protocol::DeviceClient client_;
  protocol::StreamMode mode_;
};

// Samples pushed by one producer thread (a test, a benchmark, a replay). The link state is
// whatever the producer sets (kStreaming from the start).
class InjectedSampleSource final : public SampleSource {
 public:
  // Capacities are powers of two (std::invalid_argument otherwise).
  explicit InjectedSampleSource(size_t imu_capacity = 8192, size_t force_capacity = 4096);

  // Producer side (one thread). False when the queue is full (the sample is dropped).
  bool push_imu(const protocol::ImuSample& sample) { return notified(imu_.try_push(sample)); }
  bool push_force(const protocol::ForceSample& sample) { return notified(force_.try_push(sample)); }
  void set_state(protocol::LinkState state) {
    state_.store(state, std::memory_order_release);
    notified(true);
  }
  // The identity device_info() reports (before start()).
  void set_device_info(const protocol::DeviceInfo& info);

  void start() override { started_.store(true, std::memory_order_release); }
  void stop() override { set_state(protocol::LinkState::kStopped); }
  bool pop_imu(protocol::ImuSample& sample) override { return imu_.try_pop(sample); }
  bool pop_force(protocol::ForceSample& sample) override { return force_.try_pop(sample); }
  protocol::LinkState state() const override { return state_.load(std::memory_order_acquire); }
  bool device_info(protocol::DeviceInfo& info) const override;
  void set_wakeup(protocol::Wakeup* wakeup) override { wakeup_.store(wakeup, std::memory_order_release); }

  bool started() const { return started_.load(std::memory_order_acquire); }

 private:
  protocol::SpscQueue<protocol::ImuSample> imu_;
  protocol::SpscQueue<protocol::ForceSample> force_;
  std::atomic<protocol::LinkState> state_{protocol::LinkState::kStreaming};
  bool notified(bool pushed) {
    if (protocol::Wakeup* w = wakeup_.load(std::memory_order_acquire); pushed && w) w->notify();
    return pushed;
  }

  std::atomic<protocol::Wakeup*> wakeup_{nullptr};
  std::atomic<bool> started_{false};
  bool has_info_ = false;  // written before start() only
  protocol::DeviceInfo info_;
};

}  // namespace cubexr::tracker

// Wakes one consumer thread when a producer has delivered something: the tracker's fusion thread
// sleeps in wait_for() until the device link has pushed a datagram's samples (or changed state),
// the camera thread has handed over a measurement, or the timeout passes. Instead of polling:
// a sample is handled within a thread wake-up of its arrival, and an idle tracker costs nothing.
//
// notify() is lock-free for the producer (an atomic exchange; a semaphore release, i.e. one
// futex wake, only when the consumer has consumed the previous signal), so it may be called at
// IMU rate from the I/O thread. Any number of producers, one consumer. A notify() between a
// wait's return and the consumer's next look at its queues is never lost: the consumer drains
// after wait_for() returns, and a later notify() makes the next wait return at once.
#pragma once

#include <atomic>
#include <chrono>
#include <semaphore>

namespace cubexr::protocol {

class Wakeup {
 public:
  void notify() {
    if (!signalled_.exchange(true, std::memory_order_acq_rel)) semaphore_.release();
  }
  // True when notified (since the last wait), false on timeout.
  bool wait_for(std::chrono::nanoseconds timeout) {
    if (!semaphore_.try_acquire_for(timeout)) return false;
    signalled_.store(false, std::memory_order_release);
    return true;
  }

 private:
  std::atomic<bool> signalled_{false};
  std::binary_semaphore semaphore_{0};  // 1 only while signalled_ (never released twice)
};

}  // namespace cubexr::protocol

#include "tests/runtime/host_clock.hpp"

namespace cubexr::test_runtime {

int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

XrTime to_xr_time(const timespec& ts, int64_t offset_ns) {
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec + offset_ns;
}

timespec to_timespec(XrTime time, int64_t offset_ns) {
  const int64_t ns = time - offset_ns;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  if (ts.tv_nsec < 0) {  // negative host times (a large offset) keep tv_nsec in [0, 1e9)
    ts.tv_nsec += 1'000'000'000;
    ts.tv_sec -= 1;
  }
  return ts;
}

}  // namespace cubexr::test_runtime

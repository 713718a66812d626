// The host clock of the whole project: int64 nanoseconds of std::chrono::steady_clock
// (CLOCK_MONOTONIC on Linux), see CONVENTIONS.md "Time".
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>

namespace cubexr::protocol {

inline int64_t host_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Seconds <-> host-clock nanoseconds (rounded to the nearest nanosecond).
inline constexpr int64_t kNsPerSecond = 1'000'000'000;
inline int64_t seconds_to_ns(double t_s) {
  return static_cast<int64_t>(std::llround(t_s * 1e9));
}
inline double ns_to_seconds(int64_t t_ns) {
  return static_cast<double>(t_ns) * 1e-9;
}

}  // namespace cubexr::protocol

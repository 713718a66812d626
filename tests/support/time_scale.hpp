// How much slower than a release build on an idle machine this test run may be: the factor the
// margins of wall-clock bounds are multiplied with (issue 18). The environment variable
// CUBEXR_TEST_TIME_SCALE sets it (the sanitizer presets do: AddressSanitizer and
// ThreadSanitizer run the code 2-15x slower); absent, empty, not a number or below 1: 1.
//
// Only margins are scaled: what the code decides (a timeout, a period, a count) stays as the
// code has it, so a bound is "the code's value + scaled(margin)", and a lower bound that follows
// from the code (a timeout cannot fire early) is not scaled at all. The shell scripts under
// tests/ read the same variable.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>

namespace cubexr::test {

// Whether this build runs under AddressSanitizer or ThreadSanitizer (GCC's macros).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// Parses a CUBEXR_TEST_TIME_SCALE value: a finite number >= 1, else 1.
inline double parse_time_scale(const char* text) {
  if (text == nullptr || *text == '\0') return 1.0;
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(value) || value < 1.0) return 1.0;
  return value;
}

// The factor of this run (>= 1), read from the environment each time (tests may set it).
inline double time_scale() {
  return parse_time_scale(std::getenv("CUBEXR_TEST_TIME_SCALE"));
}

// A margin multiplied with time_scale(), rounded up to the duration's unit.
template <typename Rep, typename Period>
std::chrono::duration<Rep, Period> scaled(std::chrono::duration<Rep, Period> margin) {
  return std::chrono::duration<Rep, Period>(
      static_cast<Rep>(std::ceil(static_cast<double>(margin.count()) * time_scale())));
}

// A margin in plain numbers (seconds, microseconds, ...) multiplied with time_scale().
inline double scaled(double margin) {
  return margin * time_scale();
}

// Polls `predicate` every `poll` until it holds or scaled(timeout) has passed; its last value.
// For "this happens within N ms" waits whose N is a generous margin, not the code's decision.
template <typename Predicate, typename Rep, typename Period>
bool eventually(const Predicate& predicate, std::chrono::duration<Rep, Period> timeout,
                std::chrono::milliseconds poll = std::chrono::milliseconds(2)) {
  const auto deadline = std::chrono::steady_clock::now() + scaled(timeout);
  while (std::chrono::steady_clock::now() < deadline) {
    if (predicate()) return true;
    std::this_thread::sleep_for(poll);
  }
  return predicate();
}

}  // namespace cubexr::test

#include "driver/time_converter.hpp"

namespace cubexr::driver {

namespace {
constexpr int64_t kNsPerS = 1'000'000'000;
}

std::optional<XrTime> TimeConverter::to_xr_time(int64_t host_ns) const noexcept {
  if (to_xr_ == nullptr) return std::nullopt;
  timespec ts{};
  // Floor division, so that a (theoretical) negative time still gives 0 <= tv_nsec < 1e9.
  int64_t seconds = host_ns / kNsPerS;
  int64_t nanos = host_ns % kNsPerS;
  if (nanos < 0) {
    nanos += kNsPerS;
    --seconds;
  }
  ts.tv_sec = static_cast<time_t>(seconds);
  ts.tv_nsec = static_cast<long>(nanos);
  XrTime time = 0;
  if (XR_FAILED(to_xr_(instance_, &ts, &time))) return std::nullopt;
  return time;
}

std::optional<int64_t> TimeConverter::to_host_ns(XrTime time) const noexcept {
  if (to_timespec_ == nullptr) return std::nullopt;
  timespec ts{};
  if (XR_FAILED(to_timespec_(instance_, time, &ts))) return std::nullopt;
  return static_cast<int64_t>(ts.tv_sec) * kNsPerS + static_cast<int64_t>(ts.tv_nsec);
}

}  // namespace cubexr::driver

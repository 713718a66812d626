// XrTime <-> host time (CONVENTIONS.md: int64 nanoseconds of steady_clock = CLOCK_MONOTONIC) via
// XR_KHR_convert_timespec_time, which the layer enables below the application when the runtime
// offers it. Without it the conversion is unavailable (the behaviour then cannot predict to an
// XrTime and reports the cube as not tracked).
#pragma once

// struct timespec must be declared before openxr_platform.h uses it.
// clang-format off
#ifndef XR_USE_TIMESPEC
#define XR_USE_TIMESPEC 1
#endif
#include <time.h>
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
// clang-format on

#include <cstdint>
#include <optional>

namespace cubexr::driver {

class TimeConverter {
 public:
  TimeConverter() = default;
  TimeConverter(XrInstance instance, PFN_xrConvertTimespecTimeToTimeKHR to_xr,
                PFN_xrConvertTimeToTimespecTimeKHR to_timespec)
      : instance_(instance), to_xr_(to_xr), to_timespec_(to_timespec) {}

  bool available() const { return to_xr_ != nullptr && to_timespec_ != nullptr; }

  // Any thread, no allocation.
  std::optional<XrTime> to_xr_time(int64_t host_ns) const noexcept;
  std::optional<int64_t> to_host_ns(XrTime time) const noexcept;

 private:
  XrInstance instance_ = XR_NULL_HANDLE;
  PFN_xrConvertTimespecTimeToTimeKHR to_xr_ = nullptr;
  PFN_xrConvertTimeToTimespecTimeKHR to_timespec_ = nullptr;
};

}  // namespace cubexr::driver

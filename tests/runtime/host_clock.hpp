// The runtime's clock: XrTime is CLOCK_MONOTONIC in nanoseconds plus Params::time_offset_ns, which
// is also what XR_KHR_convert_timespec_time converts to and from.
#pragma once

#include <openxr/openxr.h>

#include <cstdint>
#include <ctime>

namespace cubexr::test_runtime {

int64_t monotonic_ns();
XrTime to_xr_time(const timespec& ts, int64_t offset_ns);
timespec to_timespec(XrTime time, int64_t offset_ns);
inline XrTime xr_now(int64_t offset_ns) {
  return monotonic_ns() + offset_ns;
}

}  // namespace cubexr::test_runtime

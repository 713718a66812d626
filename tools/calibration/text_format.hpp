// printf-style formatting into a std::string, for the figures the calibration runs report (the
// command line printed them with printf; the runs keep the same text for the studio too).
#pragma once

#include <string>

namespace cubexr::tools::calibration {

// The text std::snprintf(pattern, ...) writes, whatever its length.
[[gnu::format(printf, 1, 2)]] std::string formatted(const char* pattern, ...);

// The same into `out`, reusing its capacity: no allocation once `out` has held text this long
// (the per-sample advice of the runs).
[[gnu::format(printf, 2, 3)]] void format_into(std::string& out, const char* pattern, ...);

}  // namespace cubexr::tools::calibration

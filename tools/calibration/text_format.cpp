#include "tools/calibration/text_format.hpp"

#include <cstdarg>
#include <cstdio>

namespace cubexr::tools::calibration {

namespace {

void vformat_into(std::string& out, const char* pattern, std::va_list args) {
  std::va_list copy;
  va_copy(copy, args);
  // Write into the present buffer first: the common case (the advice of the last sample, a
  // short figure) fits and costs no allocation.
  out.resize(out.capacity());
  const int needed = std::vsnprintf(out.data(), out.size() + 1, pattern, args);
  if (needed < 0) {
    out.clear();
  } else if (static_cast<std::size_t>(needed) <= out.size()) {
    out.resize(static_cast<std::size_t>(needed));
  } else {
    out.resize(static_cast<std::size_t>(needed));
    std::vsnprintf(out.data(), out.size() + 1, pattern, copy);
  }
  va_end(copy);
}

}  // namespace

std::string formatted(const char* pattern, ...) {
  std::string out;
  std::va_list args;
  va_start(args, pattern);
  vformat_into(out, pattern, args);
  va_end(args);
  return out;
}

void format_into(std::string& out, const char* pattern, ...) {
  std::va_list args;
  va_start(args, pattern);
  vformat_into(out, pattern, args);
  va_end(args);
}

}  // namespace cubexr::tools::calibration

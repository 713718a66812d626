// The exception barrier: no C++ exception may cross the C ABI back into the loader or the
// application. Every piece of the layer's own work inside an intercept runs through guarded();
// an exception is logged and swallowed, and the intercept then passes the call through (or
// returns what the next layer returned) as if the layer were not there.
#pragma once

#include <exception>

namespace cubexr::driver {

// Logs "<where>: <what>" (rate-limited: the first 16, then every 1024th, so that a fault on the
// frame path cannot flood the log).
void log_internal_error(const char* where, const char* what) noexcept;

// Runs f(); returns true when it completed, false when it threw (logged).
template <typename F>
bool guarded(const char* where, F&& f) noexcept {
  try {
    f();
    return true;
  } catch (const std::exception& e) {
    log_internal_error(where, e.what());
  } catch (...) {
    log_internal_error(where, "unknown exception");
  }
  return false;
}

}  // namespace cubexr::driver

#include "driver/guard.hpp"

#include <atomic>
#include <cstdint>

#include "driver/layer_log.hpp"

namespace cubexr::driver {

void log_internal_error(const char* where, const char* what) noexcept {
  static std::atomic<uint64_t> count{0};
  const uint64_t n = count.fetch_add(1, std::memory_order_relaxed);
  if (n >= 16 && n % 1024 != 0) return;
  try {
    layer_log().error("internal error in {}: {} (passing the call through; {} so far)", where, what,
                      n + 1);
  } catch (...) {
    // Logging itself failed: nothing more can be done without risking the application.
  }
}

}  // namespace cubexr::driver

#include "core/protocol/core_log.hpp"

#include <spdlog/spdlog.h>

#include <atomic>

namespace cubexr {
namespace {

std::atomic<LogProvider> g_provider{nullptr};

// spdlog makes its default logger on first use, under a static guard inside libspdlog. Made here,
// when the program (or the layer) is loaded, it exists before any of our threads does, so no two
// threads' first log calls meet in its construction (ThreadSanitizer cannot see that guard's fast
// path in the uninstrumented library, and reported the logger's fields as racing).
[[maybe_unused]] const spdlog::logger* const g_default_logger = spdlog::default_logger_raw();

}  // namespace

spdlog::logger& core_log() noexcept {
  if (const LogProvider provider = g_provider.load(std::memory_order_acquire)) return provider();
  return *spdlog::default_logger_raw();
}

void set_core_log_provider(LogProvider provider) noexcept {
  g_provider.store(provider, std::memory_order_release);
}

}  // namespace cubexr

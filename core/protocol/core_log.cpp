#include "core/protocol/core_log.hpp"

#include <spdlog/spdlog.h>

#include <atomic>

namespace cubexr {
namespace {

std::atomic<LogProvider> g_provider{nullptr};

}  // namespace

spdlog::logger& core_log() noexcept {
  if (const LogProvider provider = g_provider.load(std::memory_order_acquire)) return provider();
  return *spdlog::default_logger_raw();
}

void set_core_log_provider(LogProvider provider) noexcept {
  g_provider.store(provider, std::memory_order_release);
}

}  // namespace cubexr

// The logger core's components (discovery, the device client, the tracker) write to. spdlog's
// default logger is the process's: inside someone else's application (the OpenXR layer) core
// must not write there (it may be the application's stdout), so a host can name its own.
#pragma once

#include <spdlog/logger.h>

namespace cubexr {

using LogProvider = spdlog::logger& (*)() noexcept;

// provider() when one is set, else spdlog's default logger. Any thread.
spdlog::logger& core_log() noexcept;
// nullptr: back to spdlog's default logger. The provider is called on every log call (it may
// return a different logger over time) and must stay callable as long as core runs.
void set_core_log_provider(LogProvider provider) noexcept;

}  // namespace cubexr

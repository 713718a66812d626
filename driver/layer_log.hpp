// The layer's log: one spdlog logger of its own (not registered in spdlog's global registry,
// which an application that uses spdlog too would share), to stderr by default.
//
// Environment (read once, on first use): CUBEXR_LOG_FILE appends to that file instead of stderr;
// CUBEXR_LOG_LEVEL is one of trace, debug, info, warn, error, critical, off (default info). The
// configuration file's log level and file (issue 6, configuration) go through configure_log.
#pragma once

#include <spdlog/logger.h>

#include <string>

namespace cubexr::driver {

struct LogSettings {
  std::string level = "info";  // spdlog level name
  std::string file;            // empty: stderr
};

// Never throws; the first call creates the logger from the environment.
spdlog::logger& layer_log() noexcept;

// Replaces the sink and level. A file that cannot be opened keeps stderr and says so. Returns
// false then (or for an unknown level name, which keeps the current level).
bool configure_log(const LogSettings& settings) noexcept;

}  // namespace cubexr::driver

#include "driver/layer_log.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>

#include <cstdlib>
#include <memory>
#include <mutex>
#include <vector>

namespace cubexr::driver {

namespace {

constexpr const char* kLoggerName = "cubexr_layer";
constexpr const char* kPattern = "[%Y-%m-%d %H:%M:%S.%e] [cubexr layer] [%l] %v";

std::shared_ptr<spdlog::logger>& logger_slot() {
  static std::shared_ptr<spdlog::logger> logger;
  return logger;
}
// Replaced loggers stay alive: another thread may still hold a reference from layer_log().
std::vector<std::shared_ptr<spdlog::logger>>& retired_loggers() {
  static std::vector<std::shared_ptr<spdlog::logger>> retired;
  return retired;
}
std::mutex& logger_mutex() {
  static std::mutex mutex;
  return mutex;
}

std::shared_ptr<spdlog::logger> make_logger(const LogSettings& settings, std::string* problem) {
  spdlog::sink_ptr sink;
  if (!settings.file.empty()) {
    try {
      sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(settings.file, false);
    } catch (const std::exception& e) {
      if (problem != nullptr)
        *problem = "cannot open log file '" + settings.file + "': " + e.what();
    }
  }
  if (!sink) sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>(kLoggerName, std::move(sink));
  logger->set_pattern(kPattern);
  const spdlog::level::level_enum level = spdlog::level::from_str(settings.level);
  // from_str answers "off" for names it does not know: only an explicit "off" turns logging off.
  if (level != spdlog::level::off || settings.level == "off") {
    logger->set_level(level);
  } else {
    logger->set_level(spdlog::level::info);
    if (problem != nullptr && problem->empty()) {
      *problem = "unknown log level '" + settings.level + "' (using info)";
    }
  }
  // Info and above reach the file at once: the application may be killed at any moment, and
  // info lines are events (bound, lost, profile changed), never per frame. Debug and trace lines
  // are flushed with the next info line.
  logger->flush_on(spdlog::level::info);
  return logger;
}

LogSettings settings_from_environment() {
  LogSettings settings;
  if (const char* file = std::getenv("CUBEXR_LOG_FILE"); file != nullptr && *file != '\0') {
    settings.file = file;
  }
  if (const char* level = std::getenv("CUBEXR_LOG_LEVEL"); level != nullptr && *level != '\0') {
    settings.level = level;
  }
  return settings;
}

// The last resort when even a logger cannot be made (out of memory): discards everything.
spdlog::logger& null_logger() {
  static spdlog::logger logger(kLoggerName);
  return logger;
}

}  // namespace

spdlog::logger& layer_log() noexcept {
  try {
    std::lock_guard lock(logger_mutex());
    auto& slot = logger_slot();
    if (!slot) {
      std::string problem;
      slot = make_logger(settings_from_environment(), &problem);
      if (!problem.empty()) slot->warn("{}", problem);
    }
    return *slot;
  } catch (...) {
    return null_logger();
  }
}

bool configure_log(const LogSettings& settings) noexcept {
  try {
    std::string problem;
    auto logger = make_logger(settings, &problem);
    std::lock_guard lock(logger_mutex());
    if (logger_slot()) retired_loggers().push_back(logger_slot());
    logger_slot() = logger;
    if (!problem.empty()) {
      logger->warn("{}", problem);
      return false;
    }
    return true;
  } catch (...) {
    return false;
  }
}

}  // namespace cubexr::driver

#include "driver/layer_log.hpp"

#include <dlfcn.h>
#include <link.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>

#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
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

// ---- FFmpeg's av_log ----------------------------------------------------------------------
// libavutil's log functions, looked up at run time: the layer does not link FFmpeg (OpenCV
// does), and the libavutil to talk to is the one already in the process.
using AvLogCallback = void (*)(void*, int, const char*, va_list);

// FFmpeg's levels (libavutil/log.h; stable across its versions).
constexpr int kAvLogError = 16;
constexpr int kAvLogWarning = 24;
constexpr int kAvLogInfo = 32;
constexpr int kAvLogDebug = 48;

struct AvLog {
  void* library = nullptr;
  void (*set_callback)(AvLogCallback) = nullptr;
  int (*get_level)() = nullptr;
  void (*format_line)(void*, int, const char*, va_list, char*, int, int*) = nullptr;
  AvLogCallback default_callback = nullptr;

  bool usable() const { return set_callback != nullptr && get_level != nullptr; }
  // The layer is being unloaded (its callback would dangle in a libavutil that stays, the
  // application's own): FFmpeg's default again.
  ~AvLog() {
    if (usable() && default_callback != nullptr) set_callback(default_callback);
    if (library != nullptr) dlclose(library);
  }
};

std::string loaded_libavutil() {
  std::string name;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* found) {
        if (info->dlpi_name == nullptr || std::strstr(info->dlpi_name, "/libavutil.so") == nullptr) {
          return 0;
        }
        *static_cast<std::string*>(found) = info->dlpi_name;
        return 1;
      },
      &name);
  return name;
}

template <typename Function>
void look_up(void* library, const char* symbol, Function& out) {
  out = reinterpret_cast<Function>(dlsym(library, symbol));
}

AvLog& av_log_functions() {
  static AvLog functions = [] {
    AvLog f;
    const std::string name = loaded_libavutil();
    // RTLD_NOLOAD: only the copy already loaded (a reference on it, dropped in ~AvLog).
    if (!name.empty()) f.library = dlopen(name.c_str(), RTLD_NOW | RTLD_NOLOAD);
    if (f.library == nullptr) return f;
    look_up(f.library, "av_log_set_callback", f.set_callback);
    look_up(f.library, "av_log_get_level", f.get_level);
    look_up(f.library, "av_log_format_line2", f.format_line);
    look_up(f.library, "av_log_default_callback", f.default_callback);
    return f;
  }();
  return functions;
}

spdlog::level::level_enum level_of_av_log(int level) {
  if (level <= kAvLogError) return spdlog::level::err;
  if (level <= kAvLogWarning) return spdlog::level::warn;
  if (level <= kAvLogInfo) return spdlog::level::info;
  if (level <= kAvLogDebug) return spdlog::level::debug;
  return spdlog::level::trace;
}

void forward_av_log(void* context, int level, const char* format, va_list args) {
  try {
    const AvLog& f = av_log_functions();
    if (format == nullptr || level > f.get_level()) return;  // what FFmpeg's default would drop
    char line[1024];
    // "[tcp @ 0x...] " before the text, as FFmpeg's own callback writes it.
    int print_prefix = 1;
    if (f.format_line != nullptr) {
      f.format_line(context, level, format, args, line, sizeof(line), &print_prefix);
    } else {
      std::vsnprintf(line, sizeof(line), format, args);
    }
    size_t length = std::strlen(line);
    while (length > 0 && (line[length - 1] == '\n' || line[length - 1] == '\r')) --length;
    if (length == 0) return;
    layer_log().log(level_of_av_log(level), "ffmpeg: {}", std::string_view(line, length));
  } catch (...) {
    // Called from inside FFmpeg: nothing may escape.
  }
}

}  // namespace

bool route_ffmpeg_log() noexcept {
  try {
    AvLog& f = av_log_functions();
    if (!f.usable()) return false;
    f.set_callback(&forward_av_log);
    return true;
  } catch (...) {
    return false;
  }
}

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

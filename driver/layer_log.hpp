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

// FFmpeg (below OpenCV's video capture: network cameras, video files) writes its messages
// through av_log to the application's stderr ("[tcp @ 0x...] Connection to ... failed"), also
// when the layer logs to a file. This sends them to the layer's log instead, as "ffmpeg: ..." at
// the matching level (FFmpeg's error -> error, warning -> warn, info -> info, verbose and debug
// -> debug), of what FFmpeg's own level lets through (OpenCV sets it to errors only). OpenCV
// 4.6 offers no hook of its own for this: its OPENCV_FFMPEG_LOGLEVEL / OPENCV_FFMPEG_DEBUG make
// it install a callback that prints to stdout (which then wins, as the user asked for it), and
// its logger (cv::utils::logging, for OpenCV's own messages) has no custom handler before 4.8.
// So libavutil is found in the process (the one OpenCV's videoio is linked with) and its
// av_log_set_callback called; FFmpeg's default callback is put back when the layer is unloaded.
// Process-wide: call it only when the layer uses FFmpeg (a camera is configured). Returns false
// when libavutil is not loaded or lacks the functions (nothing changes then). Never throws.
bool route_ffmpeg_log() noexcept;

}  // namespace cubexr::driver

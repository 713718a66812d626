#include "core/vision/capture_frame_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/protocol/host_clock.hpp"

namespace cubexr::vision {
namespace {

// "N" -> N; anything else -> -1 (then the spec is a device path such as /dev/video0).
int device_index(const std::string& spec) {
  if (spec.empty() || spec.size() > 4) return -1;
  for (const char c : spec) {
    if (c < '0' || c > '9') return -1;
  }
  return std::stoi(spec);
}

std::string fourcc_text(double fourcc) {
  const auto code = static_cast<unsigned>(fourcc);
  std::string text;
  for (int shift = 0; shift < 32; shift += 8) {
    const char c = static_cast<char>((code >> shift) & 0xFFu);
    text += (c >= 32 && c < 127) ? c : '?';
  }
  return text;
}

// FFmpeg's timeout properties are whole milliseconds; at least 1 (0 would mean its default).
int timeout_ms(double seconds) {
  return static_cast<int>(std::clamp(std::llround(seconds * 1000.0), 1LL, 3'600'000LL));
}

const char* kind_prefix(CaptureKind kind) {
  switch (kind) {
    case CaptureKind::kV4l2: return "v4l2";
    case CaptureKind::kNetwork: return "network";
    case CaptureKind::kVideoFile: return "video";
  }
  return "capture";
}

}  // namespace

CaptureFrameSource::CaptureFrameSource(CaptureKind kind, const std::string& spec,
                                       const CameraOptions& options)
    : kind_(kind), spec_(spec), options_(options) {
  bool opened = false;
  try {
    switch (kind_) {
      case CaptureKind::kV4l2: {
        const int index = device_index(spec_);
        opened = index >= 0 ? capture_.open(index, cv::CAP_V4L2) : capture_.open(spec_, cv::CAP_V4L2);
        if (opened) apply_v4l2_options();
        break;
      }
      case CaptureKind::kNetwork:
        // Open-only properties: without them FFmpeg may block 30 s on a camera that went away.
        opened = capture_.open(
            spec_, cv::CAP_FFMPEG,
            {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, timeout_ms(options_.open_timeout_s),
             cv::CAP_PROP_READ_TIMEOUT_MSEC, timeout_ms(options_.read_timeout_s)});
        // Most network backends ignore it; where honoured it keeps only the newest frames.
        if (opened) capture_.set(cv::CAP_PROP_BUFFERSIZE, options_.buffer_size);
        break;
      case CaptureKind::kVideoFile:
        // FFmpeg only: CAP_ANY would also let camera backends (gphoto2, GStreamer) probe devices
        // for what is a file.
        opened = capture_.open(spec_, cv::CAP_FFMPEG);
        break;
    }
  } catch (const cv::Exception& e) {
    throw std::runtime_error(std::string(kind_prefix(kind_)) + " source '" + spec_ +
                             "': cannot open (" + e.msg + ")");
  }
  if (!opened || !capture_.isOpened()) {
    const char* hint = kind_ == CaptureKind::kV4l2      ? "no such V4L2 device, or it is busy"
                       : kind_ == CaptureKind::kNetwork ? "no stream at that URL (FFmpeg backend)"
                                                        : "not a video file OpenCV can decode";
    throw std::runtime_error(std::string(kind_prefix(kind_)) + " source '" + spec_ +
                             "': cannot open (" + hint + ")");
  }
  t_open_ns_ = protocol::host_now_ns();
}

void CaptureFrameSource::apply_v4l2_options() {
  // Order matters on V4L2: the pixel format decides which sizes and rates exist.
  if (options_.mjpg) capture_.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'));
  if (options_.width > 0) capture_.set(cv::CAP_PROP_FRAME_WIDTH, options_.width);
  if (options_.height > 0) capture_.set(cv::CAP_PROP_FRAME_HEIGHT, options_.height);
  if (options_.fps > 0) capture_.set(cv::CAP_PROP_FPS, options_.fps);
  if (options_.buffer_size > 0) capture_.set(cv::CAP_PROP_BUFFERSIZE, options_.buffer_size);
  // OpenCV's V4L2 backend passes CAP_PROP_AUTO_EXPOSURE to V4L2_CID_EXPOSURE_AUTO and
  // CAP_PROP_EXPOSURE to exposure_time_absolute unscaled (exposure_control.hpp).
  if (options_.exposure_ms >= 0) {
    capture_.set(cv::CAP_PROP_AUTO_EXPOSURE, kV4l2ExposureManual);
    capture_.set(cv::CAP_PROP_EXPOSURE, options_.exposure_ms * kV4l2ExposureUnitsPerMs);
  } else {
    capture_.set(cv::CAP_PROP_AUTO_EXPOSURE, kV4l2ExposureAperturePriority);
  }
  if (options_.gain >= 0) capture_.set(cv::CAP_PROP_GAIN, options_.gain);
  // Read back: a camera that ignores a control keeps its own value without an error.
  ExposureReadback got;
  got.auto_mode = capture_.get(cv::CAP_PROP_AUTO_EXPOSURE);
  got.exposure_units = capture_.get(cv::CAP_PROP_EXPOSURE);
  got.gain = capture_.get(cv::CAP_PROP_GAIN);
  exposure_ = evaluate_exposure(options_, got);
}

bool CaptureFrameSource::read(Frame& frame) {
  if (!error_.empty()) return false;
  try {
    if (kind_ == CaptureKind::kVideoFile) {
      if (!capture_.read(frame.image) || frame.image.empty()) return false;  // end of file
      const double pos_ms = capture_.get(cv::CAP_PROP_POS_MSEC);
      frame.t_host_ns = t_open_ns_ + static_cast<int64_t>(std::llround(pos_ms * 1e6));
    } else {
      // Stamp at grab time: decoding (retrieve) can take milliseconds for MJPG.
      if (!capture_.grab()) {
        error_ = std::string(kind_prefix(kind_)) + " source '" + spec_ +
                 "': no frame (device disconnected or stream ended)";
        return false;
      }
      frame.t_host_ns = protocol::host_now_ns() -
                        static_cast<int64_t>(std::llround(options_.latency_s * 1e9));
      if (!capture_.retrieve(frame.image) || frame.image.empty()) {
        error_ = std::string(kind_prefix(kind_)) + " source '" + spec_ + "': frame could not be decoded";
        return false;
      }
    }
  } catch (const cv::Exception& e) {
    error_ = std::string(kind_prefix(kind_)) + " source '" + spec_ + "': " + e.msg;
    return false;
  }
  frame.index = next_index_++;
  frame.name.clear();
  return true;
}

std::string CaptureFrameSource::describe() const {
  const int width = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
  const int height = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
  const double fps = capture_.get(cv::CAP_PROP_FPS);
  std::string text = std::string(kind_prefix(kind_)) + ":" + spec_ + " " + std::to_string(width) +
                     "x" + std::to_string(height);
  if (fps > 0) {
    char rate[32];
    std::snprintf(rate, sizeof rate, "@%g", fps);
    text += rate;
  }
  if (kind_ == CaptureKind::kV4l2) {
    text += " " + fourcc_text(capture_.get(cv::CAP_PROP_FOURCC)) + ", " + exposure_.text;
  }
  if (kind_ == CaptureKind::kVideoFile) {
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    if (count > 0) text += " (" + std::to_string(static_cast<long long>(count)) + " frames)";
  }
  return text;
}

}  // namespace cubexr::vision

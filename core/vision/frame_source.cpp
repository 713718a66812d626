#include "core/vision/frame_source.hpp"

#include <cctype>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "core/vision/capture_frame_source.hpp"
#include "core/vision/image_folder_source.hpp"

namespace cubexr::vision {
namespace {

bool starts_with_ci(const std::string& text, const std::string& prefix) {
  if (text.size() < prefix.size()) return false;
  for (size_t i = 0; i < prefix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(text[i])) != prefix[i]) return false;
  }
  return true;
}

bool is_device_index(const std::string& spec) {
  if (spec.empty() || spec.size() > 4) return false;
  for (const char c : spec) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

bool is_network_url(const std::string& spec) {
  return starts_with_ci(spec, "http://") || starts_with_ci(spec, "https://") ||
         starts_with_ci(spec, "rtsp://");
}

bool is_v4l2_spec(const std::string& spec) {
  return is_device_index(spec) || starts_with_ci(spec, "/dev/video");
}

}  // namespace

bool is_live_source(const std::string& spec) {
  return is_network_url(spec) || is_v4l2_spec(spec);
}

std::unique_ptr<FrameSource> open_frame_source(const std::string& spec, const CameraOptions& options) {
  if (spec.empty()) throw std::runtime_error("frame source: empty (expected a device, URL, folder or file)");
  if (is_network_url(spec)) {
    return std::make_unique<CaptureFrameSource>(CaptureKind::kNetwork, spec, options);
  }
  if (is_v4l2_spec(spec)) {
    return std::make_unique<CaptureFrameSource>(CaptureKind::kV4l2, spec, options);
  }
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(spec, ec);
  if (std::filesystem::is_directory(status)) return std::make_unique<ImageFolderSource>(spec);
  if (std::filesystem::is_regular_file(status)) {
    return std::make_unique<CaptureFrameSource>(CaptureKind::kVideoFile, spec, options);
  }
  throw std::runtime_error("frame source '" + spec +
                           "': not found (expected /dev/videoN, a camera index, an http/https/rtsp "
                           "URL, an image folder or a video file)");
}

}  // namespace cubexr::vision

// Frames from cv::VideoCapture: V4L2 cameras (CAP_V4L2), network cameras (MJPEG over HTTP,
// RTSP; CAP_FFMPEG) and video files. Live sources are stamped on the host clock when the frame
// is grabbed (before decoding), minus CameraOptions::latency_s; video files are stamped with
// their own media time (CAP_PROP_POS_MSEC) from the host time at which the file was opened, so
// the spacing of the recording is kept.
#pragma once

#include <opencv2/videoio.hpp>
#include <string>

#include "core/vision/exposure_control.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::vision {

enum class CaptureKind { kV4l2, kNetwork, kVideoFile };

class CaptureFrameSource final : public FrameSource {
 public:
  // `spec` is "/dev/videoN" or "N" (kV4l2), a URL (kNetwork) or a file path (kVideoFile).
  // Throws std::runtime_error naming the source when it cannot be opened.
  CaptureFrameSource(CaptureKind kind, const std::string& spec, const CameraOptions& options);

  bool read(Frame& frame) override;
  std::string describe() const override;
  std::string error() const override { return error_; }
  std::string warning() const override { return exposure_.honoured ? std::string() : exposure_.text; }

 private:
  void apply_v4l2_options();

  CaptureKind kind_;
  std::string spec_;
  CameraOptions options_;
  cv::VideoCapture capture_;
  int64_t t_open_ns_ = 0;
  uint64_t next_index_ = 0;
  std::string error_;
  ExposureState exposure_;  // V4L2: what the camera took of the exposure asked
};

}  // namespace cubexr::vision

// Camera frames on the host clock (core/protocol/host_clock.hpp), from anything that gives
// images: V4L2 cameras and network cameras (MJPEG over HTTP, RTSP) through cv::VideoCapture,
// video files, image folders, and synthetic frames (core/sim/cube_renderer). One interface, so
// the tracker's camera thread does not care which.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace cubexr::vision {

struct Frame {
  cv::Mat image;            // BGR (CV_8UC3) or grey (CV_8UC1) as the source delivers
  int64_t t_host_ns = 0;    // exposure time on the host clock (capture time minus latency)
  uint64_t index = 0;       // 0, 1, 2, ... per source
  std::string name;         // file name for image folders, empty otherwise
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Blocks until the next frame (a live camera paces itself). false at the end of a file or
  // folder, or when the device failed (error() says why).
  virtual bool read(Frame& frame) = 0;
  virtual std::string describe() const = 0;  // "v4l2:/dev/video0 1280x720@30 MJPG"
  virtual std::string error() const { return {}; }
  // What the user should know about how the source runs, once it is open ("" if nothing): e.g.
  // a camera that ignores the exposure it was asked for.
  virtual std::string warning() const { return {}; }
};

struct CameraOptions {
  int width = 0, height = 0;  // 0: the device's default
  double fps = 0;             // 0: the device's default
  bool mjpg = true;           // set FOURCC MJPG before size and fps (V4L2)
  // Exposure time (V4L2): < 0 the camera's automatic exposure; > 0 manual, milliseconds. A short
  // exposure (2-4 ms) keeps a moving cube sharp; `gain` brightens it again (exposure_control.hpp).
  double exposure_ms = -1;
  double gain = -1;           // V4L2 gain in the device's units; < 0: as the camera has it
  int buffer_size = 1;        // frames queued in the driver (1-2 cut latency)
  // Capture-to-exposure latency subtracted from the arrival time, seconds.
  double latency_s = 0.0;
  // Network cameras (FFmpeg): how long opening the stream and waiting for a frame may block
  // (CAP_PROP_OPEN_TIMEOUT_MSEC / CAP_PROP_READ_TIMEOUT_MSEC; FFmpeg's own default is 30 s).
  // They bound how long a camera that went away holds the camera thread, and so how long
  // stopping the tracker (the application's exit) can wait for it.
  double open_timeout_s = 2.0;
  double read_timeout_s = 2.0;
};

// A camera (V4L2 device or index, http/https/rtsp URL) rather than a recording (video file, image
// folder): a live source that fails may come back (a restarted IP camera, a replugged USB
// camera), a recording that ends does not.
bool is_live_source(const std::string& spec);

// "/dev/videoN" or "N": V4L2 (CAP_V4L2); "http://..." / "https://..." / "rtsp://...": network
// camera (FFmpeg backend); an existing directory: image folder (*.png, *.jpg, *.jpeg, *.bmp, in
// name order, frames stamped at read time unless a times.csv is present); an existing file:
// video. Throws std::runtime_error naming the source when it cannot be opened.
std::unique_ptr<FrameSource> open_frame_source(const std::string& spec,
                                               const CameraOptions& options = {});

}  // namespace cubexr::vision

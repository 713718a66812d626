// The tracker's camera thread's input: one cube measurement per camera frame, in the camera
// frame C, with the frame's exposure time on the host clock. Either a FrameSource run through a
// CubeDetector (with the tracker's prediction as the detector's tracking-mode prior), or
// measurements injected by a test or a benchmark.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "core/tracker/pose_snapshot.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::tracker {

// One frame's measurement of the cube body B in C.
struct CameraObservation {
  int64_t t_exposure_ns = 0;  // host clock
  int64_t t_arrival_ns = 0;   // host time the measurement was ready
  uint64_t frame_index = 0;
  bool ok = false;  // false: the frame showed no cube (occluded, out of view)
  Eigen::Quaterniond q_C_B = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_C_B = Eigen::Vector3d::Zero();
  // [rotation (rad, left, in C), position (m, in C)] as vision::PoseEstimate; has_covariance
  // false: the fusion uses its configured camera noise.
  bool has_covariance = false;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  bool tracking_mode = false;            // the detector searched the predicted regions only...
  bool fell_back_to_full_frame = false;  // ... or tried them and searched the whole frame
};

// The measurement fields of `out` (ok, pose, covariance, search mode) from a detection; the
// times and the frame index are the caller's.
void set_measurement(const vision::CubeDetection& detection, CameraObservation& out);

// The detector's motion over an exposure of `exposure_s` from the tracker's prediction.
vision::ExposureMotion exposure_motion(const CameraPrediction& prediction, double exposure_s);

// The tracker's prediction of the cube in C at a frame's exposure time (nullopt while the
// position is not valid or the world not aligned). Called from the camera thread; lock-free.
class PosePredictor {
 public:
  virtual ~PosePredictor() = default;
  virtual std::optional<CameraPrediction> predict_in_camera(int64_t t_ns) const = 0;
};

// Sees every frame a DetectorCameraInput measured, with its detection (the studio draws them).
// Called on the camera thread: it must return quickly and must not call back into the input.
class DetectionObserver {
 public:
  virtual ~DetectionObserver() = default;
  virtual void on_detection(const vision::Frame& frame, const vision::CubeDetection& detection) = 0;
};

// Where a camera input stands, for the host's messages and the tests (any thread).
enum class CameraInputState : uint8_t {
  kOpening,    // being opened, or opened and waiting for its first frame
  kStreaming,  // frames come
  kRetrying,   // failed (could not open, or ended): waiting for the next attempt
  kEnded,      // for good: a recording's end, a source that is not retried, interrupt()
};
const char* to_string(CameraInputState state);

struct CameraInputStatus {
  CameraInputState state = CameraInputState::kStreaming;
  uint32_t failures = 0;     // failed opens and ended streams
  uint32_t opens = 0;        // successful opens (the first one included)
  double retry_delay_s = 0;  // kRetrying: the wait before the next attempt
  std::string problem;       // the last failure in words, empty when none
};

class CameraInput {
 public:
  virtual ~CameraInput() = default;
  // Blocks until the next frame has been measured; false when the input has ended (end of a
  // file, a failed camera that is not retried, interrupt()).
  virtual bool next(const PosePredictor& predictor, CameraObservation& out) = 0;
  // Called by the tracker's stop() from another thread: make a blocked next() return soon.
  virtual void interrupt() {}
  virtual std::string describe() const = 0;
  // Any thread (not a hot path: it may take a lock the camera thread holds briefly).
  virtual CameraInputStatus status() const { return {}; }
};

// A camera the camera thread opens itself, so that a camera that is not there yet or goes away
// (a restarted IP camera, an unplugged USB camera, a stream that ends) never keeps the tracker
// from starting, and comes back when it does.
struct FrameSourceOpener {
  std::string name;  // what the log calls it: the configured source ("http://...", "/dev/video0")
  // Throws std::runtime_error naming the source when it cannot be opened.
  std::function<std::unique_ptr<vision::FrameSource>()> open;
  // A camera: opened again after a failure, with backoff. false (a video file, an image folder):
  // its end is the end of the input.
  bool live = true;
};

// The wait before reopening a live camera after its n-th consecutive failure (n >= 1):
// first_s, doubling, at most max_s. Network cameras restart in seconds and USB cameras are
// replugged by hand: the first retry is quick, later ones cost little.
double retry_delay_s(double first_s, double max_s, uint32_t consecutive_failures);

// Frames from a FrameSource, measured by a CubeDetector. A live camera's read() returns at the
// next frame (or after its read timeout), so interrupt() takes effect within a frame period; a
// wait between two attempts to open ends at once.
class DetectorCameraInput final : public CameraInput {
 public:
  struct Params {
    vision::CubeDetectorParams detector;
    // Pass the tracker's prediction to the detector (tracking mode: predicted regions first).
    bool use_prediction = true;
    // The exposure time the detector's blur model smears the predicted motion over (seconds;
    // 0: no blur model). The host gives the camera's manual exposure when one is configured;
    // under automatic exposure the camera does not say, and 10 ms is a webcam's in a lit room
    // (a cube at 1 m/s smears 18 px at 0.5 m, f = 900 px).
    double exposure_s = 0.010;
    // Not owned; must outlive the input. nullptr: nobody watches.
    DetectionObserver* observer = nullptr;
    // A live camera's reopen backoff (retry_delay_s). 1.5 s at most: a camera whose frames are
    // back is reopened within it, and position returns within 2 s of the frames.
    double retry_first_s = 0.25;
    double retry_max_s = 1.5;
  };

  // An open source: its end is the input's end. Throws as CubeDetector (a family without a
  // detector) and std::invalid_argument for a null source.
  DetectorCameraInput(std::unique_ptr<vision::FrameSource> source, vision::CubeModel model,
                      vision::CameraIntrinsics intrinsics, const Params& params);
  // A source opened by next() (on the camera thread), reopened with backoff when it is live.
  // Throws as above, and std::invalid_argument for an opener without a function or bad
  // retry parameters.
  DetectorCameraInput(FrameSourceOpener opener, vision::CubeModel model,
                      vision::CameraIntrinsics intrinsics, const Params& params);

  bool next(const PosePredictor& predictor, CameraObservation& out) override;
  void interrupt() override;
  // The source's own description once open (camera thread only while it may reopen), else the
  // opener's name.
  std::string describe() const override;
  CameraInputStatus status() const override;
  // Why the source ended or could not be opened, empty otherwise.
  std::string error() const;

 private:
  bool ensure_open();  // false when interrupted or ended for good
  bool wait_for_retry();
  void on_failure(const std::string& problem, bool was_open);
  void on_open();
  void on_first_frame();
  void set_state(CameraInputState state);
  bool interrupted() const { return interrupted_.load(std::memory_order_acquire); }

  FrameSourceOpener opener_;
  std::unique_ptr<vision::FrameSource> source_;
  vision::CubeDetector detector_;
  Params params_;
  vision::Frame frame_;
  // Frame indices go on across reopens (a recorder names frames by them).
  uint64_t index_offset_ = 0;
  uint64_t next_index_ = 0;
  // Camera thread: the current outage (it ends with the first frame of a reopened source).
  bool awaiting_first_frame_ = false;
  uint32_t consecutive_failures_ = 0;
  int64_t outage_start_ns_ = 0;
  int64_t next_attempt_ns_ = 0;
  int64_t next_still_down_log_ns_ = 0;

  // status(), error() and the retry wait; the camera thread holds it only to update them.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  CameraInputStatus status_;
  std::atomic<bool> interrupted_{false};
};

// Measurements pushed by a test or a benchmark: next() hands them out in order, asking the
// predictor for each one's exposure time (recorded, so a test can check the prior the tracker
// gave), and returns false once close()d and empty, or after interrupt().
class InjectedCameraInput final : public CameraInput {
 public:
  void push(const CameraObservation& observation);
  void close();

  bool next(const PosePredictor& predictor, CameraObservation& out) override;
  void interrupt() override;
  std::string describe() const override { return "injected"; }

  // The prediction the tracker gave for the last observation handed out, and how many
  // observations had one.
  std::optional<Eigen::Isometry3d> last_prediction() const;
  uint64_t predictions() const;
  uint64_t handed_out() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<CameraObservation> queue_;
  bool closed_ = false;
  bool interrupted_ = false;
  std::optional<Eigen::Isometry3d> last_prediction_;
  uint64_t predictions_ = 0;
  uint64_t handed_out_ = 0;
};

}  // namespace cubexr::tracker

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
#include <memory>
#include <mutex>
#include <optional>
#include <string>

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

// The tracker's prediction of the cube in C at a frame's exposure time (nullopt while the
// position is not valid or the world not aligned). Called from the camera thread; lock-free.
class PosePredictor {
 public:
  virtual ~PosePredictor() = default;
  virtual std::optional<Eigen::Isometry3d> predict_T_C_B(int64_t t_ns) const = 0;
};

// Sees every frame a DetectorCameraInput measured, with its detection (the studio draws them).
// Called on the camera thread: it must return quickly and must not call back into the input.
class DetectionObserver {
 public:
  virtual ~DetectionObserver() = default;
  virtual void on_detection(const vision::Frame& frame, const vision::CubeDetection& detection) = 0;
};

class CameraInput {
 public:
  virtual ~CameraInput() = default;
  // Blocks until the next frame has been measured; false when the input has ended (end of a
  // file, a failed camera, interrupt()).
  virtual bool next(const PosePredictor& predictor, CameraObservation& out) = 0;
  // Called by the tracker's stop() from another thread: make a blocked next() return soon.
  virtual void interrupt() {}
  virtual std::string describe() const = 0;
};

// Frames from a FrameSource, measured by a CubeDetector. A live camera's read() returns at the
// next frame, so interrupt() takes effect within a frame period.
class DetectorCameraInput final : public CameraInput {
 public:
  struct Params {
    vision::CubeDetectorParams detector;
    // Pass the tracker's prediction to the detector (tracking mode: predicted regions first).
    bool use_prediction = true;
    // Not owned; must outlive the input. nullptr: nobody watches.
    DetectionObserver* observer = nullptr;
  };

  // Throws as CubeDetector (a family without a detector) and std::invalid_argument for a null
  // source.
  DetectorCameraInput(std::unique_ptr<vision::FrameSource> source, vision::CubeModel model,
                      vision::CameraIntrinsics intrinsics, const Params& params);

  bool next(const PosePredictor& predictor, CameraObservation& out) override;
  void interrupt() override;
  std::string describe() const override;
  // Why the source ended (FrameSource::error()), empty otherwise.
  std::string error() const { return source_->error(); }

 private:
  std::unique_ptr<vision::FrameSource> source_;
  vision::CubeDetector detector_;
  Params params_;
  vision::Frame frame_;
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

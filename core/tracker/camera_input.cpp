#include "core/tracker/camera_input.hpp"

#include <stdexcept>
#include <utility>

#include "core/protocol/host_clock.hpp"

namespace cubexr::tracker {

DetectorCameraInput::DetectorCameraInput(std::unique_ptr<vision::FrameSource> source,
                                         vision::CubeModel model,
                                         vision::CameraIntrinsics intrinsics, const Params& params)
    : source_(std::move(source)),
      detector_(std::move(model), std::move(intrinsics), params.detector),
      params_(params) {
  if (!source_) throw std::invalid_argument("DetectorCameraInput: no frame source");
}

bool DetectorCameraInput::next(const PosePredictor& predictor, CameraObservation& out) {
  if (interrupted_.load(std::memory_order_acquire)) return false;
  if (!source_->read(frame_)) return false;
  std::optional<Eigen::Isometry3d> predicted;
  if (params_.use_prediction) predicted = predictor.predict_T_C_B(frame_.t_host_ns);
  const vision::CubeDetection& detection = detector_.detect(frame_.image, predicted);
  out.t_exposure_ns = frame_.t_host_ns;
  out.t_arrival_ns = protocol::host_now_ns();
  out.frame_index = frame_.index;
  set_measurement(detection, out);
  if (params_.observer != nullptr) params_.observer->on_detection(frame_, detection);
  return true;
}

void set_measurement(const vision::CubeDetection& detection, CameraObservation& out) {
  out.ok = detection.pose.ok;
  out.q_C_B = detection.pose.q_C_B;
  out.p_C_B = detection.pose.p_C_B;
  out.has_covariance = detection.pose.ok;
  out.covariance = detection.pose.covariance;
  out.tracking_mode = detection.searched_rois;
  out.fell_back_to_full_frame = detection.fell_back_to_full_frame;
}

void DetectorCameraInput::interrupt() {
  interrupted_.store(true, std::memory_order_release);
}

std::string DetectorCameraInput::describe() const {
  return source_->describe();
}

void InjectedCameraInput::push(const CameraObservation& observation) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(observation);
  }
  changed_.notify_all();
}

void InjectedCameraInput::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

void InjectedCameraInput::interrupt() {
  {
    std::lock_guard lock(mutex_);
    interrupted_ = true;
  }
  changed_.notify_all();
}

bool InjectedCameraInput::next(const PosePredictor& predictor, CameraObservation& out) {
  {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return interrupted_ || closed_ || !queue_.empty(); });
    if (interrupted_ || queue_.empty()) return false;
    out = queue_.front();
    queue_.pop_front();
  }
  // Outside the lock: the predictor reads the tracker's snapshot slot.
  const std::optional<Eigen::Isometry3d> prediction = predictor.predict_T_C_B(out.t_exposure_ns);
  std::lock_guard lock(mutex_);
  last_prediction_ = prediction;
  if (prediction) ++predictions_;
  ++handed_out_;
  return true;
}

std::optional<Eigen::Isometry3d> InjectedCameraInput::last_prediction() const {
  std::lock_guard lock(mutex_);
  return last_prediction_;
}

uint64_t InjectedCameraInput::predictions() const {
  std::lock_guard lock(mutex_);
  return predictions_;
}

uint64_t InjectedCameraInput::handed_out() const {
  std::lock_guard lock(mutex_);
  return handed_out_;
}

}  // namespace cubexr::tracker

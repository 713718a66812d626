#include "core/tracker/camera_input.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "core/protocol/core_log.hpp"
#include "core/protocol/host_clock.hpp"

namespace cubexr::tracker {

namespace {

// A failed live camera that stays away is reported again this often (each attempt is debug).
constexpr int64_t kStillDownLogNs = 30'000'000'000;

}  // namespace

const char* to_string(CameraInputState state) {
  switch (state) {
    case CameraInputState::kOpening:
      return "opening";
    case CameraInputState::kStreaming:
      return "streaming";
    case CameraInputState::kRetrying:
      return "retrying";
    case CameraInputState::kEnded:
      return "ended";
  }
  return "unknown";
}

double retry_delay_s(double first_s, double max_s, uint32_t consecutive_failures) {
  double delay = first_s;
  for (uint32_t i = 1; i < consecutive_failures && delay < max_s; ++i) delay *= 2.0;
  return std::min(delay, max_s);
}

DetectorCameraInput::DetectorCameraInput(std::unique_ptr<vision::FrameSource> source,
                                         vision::CubeModel model,
                                         vision::CameraIntrinsics intrinsics, const Params& params)
    : source_(std::move(source)),
      detector_(std::move(model), std::move(intrinsics), params.detector),
      params_(params) {
  if (!source_) throw std::invalid_argument("DetectorCameraInput: no frame source");
  opener_.name = source_->describe();
  opener_.live = false;
  status_.state = CameraInputState::kStreaming;
  status_.opens = 1;
}

DetectorCameraInput::DetectorCameraInput(FrameSourceOpener opener, vision::CubeModel model,
                                         vision::CameraIntrinsics intrinsics, const Params& params)
    : opener_(std::move(opener)),
      detector_(std::move(model), std::move(intrinsics), params.detector),
      params_(params) {
  if (!opener_.open) throw std::invalid_argument("DetectorCameraInput: no frame source opener");
  if (!(params_.retry_first_s > 0.0 && params_.retry_max_s >= params_.retry_first_s)) {
    throw std::invalid_argument(
        "DetectorCameraInput: the retry delays need 0 < retry_first_s <= retry_max_s");
  }
  status_.state = CameraInputState::kOpening;
}

vision::ExposureMotion exposure_motion(const CameraPrediction& prediction, double exposure_s) {
  vision::ExposureMotion motion;
  motion.exposure_s = exposure_s;
  motion.v_C_m_s = prediction.v_C_m_s;
  motion.w_C_rad_s = prediction.w_C_rad_s;
  return motion;
}

bool DetectorCameraInput::next(const PosePredictor& predictor, CameraObservation& out) {
  while (ensure_open()) {
    if (source_->read(frame_)) {
      if (awaiting_first_frame_) on_first_frame();
      frame_.index += index_offset_;
      next_index_ = frame_.index + 1;
      std::optional<Eigen::Isometry3d> predicted;
      std::optional<vision::ExposureMotion> motion;
      if (params_.use_prediction) {
        if (const std::optional<CameraPrediction> p =
                predictor.predict_in_camera(frame_.t_host_ns)) {
          predicted = p->T_C_B;
          if (params_.exposure_s > 0.0) motion = exposure_motion(*p, params_.exposure_s);
        }
      }
      const vision::CubeDetection& detection =
          detector_.detect(frame_.image, predicted, std::nullopt, motion);
      out.t_exposure_ns = frame_.t_host_ns;
      out.t_arrival_ns = protocol::host_now_ns();
      out.frame_index = frame_.index;
      set_measurement(detection, out);
      if (params_.observer != nullptr) params_.observer->on_detection(frame_, detection);
      return true;
    }
    if (interrupted()) break;
    const std::string why = source_->error().empty() ? "end of stream" : source_->error();
    if (!opener_.live) {  // a recording's end: the source is kept (its owner may still read it)
      std::lock_guard lock(mutex_);
      ++status_.failures;
      status_.problem = why;
      break;
    }
    source_.reset();
    on_failure(why, true);
  }
  set_state(CameraInputState::kEnded);
  return false;
}

bool DetectorCameraInput::ensure_open() {
  while (!source_) {
    if (interrupted() || !opener_.open) return false;
    if (consecutive_failures_ > 0 && !wait_for_retry()) return false;
    std::string problem;
    try {
      source_ = opener_.open();
      if (!source_) problem = "the opener returned no source";
    } catch (const std::exception& e) {
      problem = e.what();
    }
    if (source_) {
      on_open();
      return true;
    }
    if (!opener_.live) {  // a recording: the tracker says it ended, and why
      std::lock_guard lock(mutex_);
      ++status_.failures;
      status_.problem = problem;
      return false;
    }
    on_failure(problem, false);
  }
  return !interrupted();
}

bool DetectorCameraInput::wait_for_retry() {
  std::unique_lock lock(mutex_);
  const auto wait = std::chrono::nanoseconds(next_attempt_ns_ - protocol::host_now_ns());
  wake_.wait_for(lock, wait, [this] { return interrupted(); });
  return !interrupted();
}

void DetectorCameraInput::on_failure(const std::string& problem, bool was_open) {
  const int64_t now_ns = protocol::host_now_ns();
  ++consecutive_failures_;
  const double delay_s =
      retry_delay_s(params_.retry_first_s, params_.retry_max_s, consecutive_failures_);
  next_attempt_ns_ = now_ns + protocol::seconds_to_ns(delay_s);
  if (consecutive_failures_ == 1) {
    outage_start_ns_ = now_ns;
    next_still_down_log_ns_ = now_ns + kStillDownLogNs;
    core_log().warn("tracker: camera {}: {} ({}); retrying in {:g} s", opener_.name,
                    was_open ? "ended" : "failed", problem, delay_s);
  } else if (now_ns >= next_still_down_log_ns_) {
    next_still_down_log_ns_ = now_ns + kStillDownLogNs;
    core_log().info(
        "tracker: camera {}: still unavailable after {:.0f} s ({}); retrying every {:g} s",
        opener_.name, static_cast<double>(now_ns - outage_start_ns_) * 1e-9, problem,
        params_.retry_max_s);
  } else {
    core_log().debug("tracker: camera {}: attempt {} failed ({}); retrying in {:g} s", opener_.name,
                     consecutive_failures_, problem, delay_s);
  }
  std::lock_guard lock(mutex_);
  ++status_.failures;
  status_.problem = problem;
  status_.state = CameraInputState::kRetrying;
  status_.retry_delay_s = delay_s;
}

void DetectorCameraInput::on_open() {
  core_log().debug("tracker: camera {}: opened ({})", opener_.name, source_->describe());
  const std::string warning = source_->warning();
  if (!warning.empty()) core_log().warn("tracker: camera {}: {}", opener_.name, warning);
  awaiting_first_frame_ = true;
  index_offset_ = next_index_;
  std::lock_guard lock(mutex_);
  ++status_.opens;
  status_.state = CameraInputState::kOpening;
  status_.retry_delay_s = 0.0;
}

void DetectorCameraInput::on_first_frame() {
  // The outage ends with a frame, not with the open: a stream that opens and ends at once keeps
  // backing off.
  awaiting_first_frame_ = false;
  const std::string description = source_->describe();
  if (consecutive_failures_ > 0) {
    const double outage_s = static_cast<double>(protocol::host_now_ns() - outage_start_ns_) * 1e-9;
    core_log().info("tracker: camera {}: back after {:.1f} s ({} failed attempts): {}",
                    opener_.name, outage_s, consecutive_failures_, description);
  } else {
    core_log().info("tracker: camera {}: streaming: {}", opener_.name, description);
  }
  consecutive_failures_ = 0;
  set_state(CameraInputState::kStreaming);
}

void DetectorCameraInput::set_state(CameraInputState state) {
  std::lock_guard lock(mutex_);
  status_.state = state;
  status_.retry_delay_s = 0.0;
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
  {
    // Under the lock: a retry wait that has just checked the flag cannot miss the wake-up.
    std::lock_guard lock(mutex_);
    interrupted_.store(true, std::memory_order_release);
  }
  wake_.notify_all();
}

std::string DetectorCameraInput::describe() const {
  return source_ ? source_->describe() : opener_.name;
}

CameraInputStatus DetectorCameraInput::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

std::string DetectorCameraInput::error() const {
  std::lock_guard lock(mutex_);
  return status_.problem;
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
  const std::optional<CameraPrediction> predicted = predictor.predict_in_camera(out.t_exposure_ns);
  const std::optional<Eigen::Isometry3d> prediction =
      predicted ? std::optional<Eigen::Isometry3d>(predicted->T_C_B) : std::nullopt;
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

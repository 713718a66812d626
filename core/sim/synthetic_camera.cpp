// Rendered frames of a moving cube as a frame source (synthetic_camera.hpp).
#include "core/sim/synthetic_camera.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <stdexcept>
#include <thread>
#include <utility>

#include "core/protocol/host_clock.hpp"

namespace cubexr::sim {
namespace {

constexpr double kDefaultDistanceM = 0.6;

// The camera kDefaultDistanceM in front of p_W (W: x right, y forward, z up), looking along +y.
Eigen::Isometry3d default_T_C_W(const Eigen::Vector3d& p_W) {
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R_W_C;
  R_W_C.col(0) = Eigen::Vector3d::UnitX();   // camera right
  R_W_C.col(1) = -Eigen::Vector3d::UnitZ();  // camera down
  R_W_C.col(2) = Eigen::Vector3d::UnitY();   // optical axis
  T_W_C.linear() = R_W_C;
  T_W_C.translation() = p_W - kDefaultDistanceM * Eigen::Vector3d::UnitY();
  return T_W_C.inverse();
}

}  // namespace

SyntheticCamera::SyntheticCamera(CubeRenderer renderer, std::shared_ptr<const Motion> motion,
                                 SyntheticCameraParams params)
    : renderer_(std::move(renderer)), motion_(std::move(motion)), params_(std::move(params)) {
  if (!motion_) throw std::invalid_argument("SyntheticCamera: motion is null");
  if (!(params_.fps > 0)) throw std::invalid_argument("SyntheticCamera: fps must be > 0");
  T_C_W_ = params_.T_C_W ? *params_.T_C_W : default_T_C_W(motion_->at(params_.t0_s).p_W_B);
  start_host_ns_ = params_.start_host_ns >= 0 ? params_.start_host_ns : protocol::host_now_ns();
  if (params_.hand) {
    const MotionState rest = motion_->at(0.0);
    const Eigen::Matrix3d R_C_B = T_C_W_.linear() * rest.q_W_B.normalized().toRotationMatrix();
    hand_.emplace(*params_.hand, renderer_.model().edge_m,
                  HandModel::grip_frame_B(R_C_B, params_.hand->thumb_side));
  }
}

RenderParams SyntheticCamera::render_params(uint64_t index) const {
  const double t_s = params_.t0_s + static_cast<double>(index) / params_.fps;
  RenderParams render = params_.render;
  render.seed = params_.render.seed + index;
  if (render.exposure_s > 0 || render.readout_s > 0) {
    // Rigid-body rates in the camera frame: R_C_B w_B and R_C_W v_W.
    const MotionState s = motion_->at(t_s);
    const Eigen::Matrix3d R_C_W = T_C_W_.linear();
    render.w_C_rad_s = R_C_W * (s.q_W_B.normalized() * s.w_B);
    render.v_C_m_s = R_C_W * s.v_W;
  }
  if (hand_) render.hand = hand_->shape(params_.grip_force_n ? params_.grip_force_n(t_s) : 0.0);
  return render;
}

int64_t SyntheticCamera::frame_time_ns(uint64_t index) const {
  return start_host_ns_ + std::llround(static_cast<double>(index) * 1e9 / params_.fps);
}

Eigen::Isometry3d SyntheticCamera::T_C_B(uint64_t index) const {
  const MotionState s = motion_->at(params_.t0_s + static_cast<double>(index) / params_.fps);
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
  T_W_B.linear() = s.q_W_B.normalized().toRotationMatrix();
  T_W_B.translation() = s.p_W_B;
  return T_C_W_ * T_W_B;
}

bool SyntheticCamera::read(vision::Frame& frame) {
  if (params_.frame_count != 0 && next_index_ >= params_.frame_count) return false;
  if (params_.paced && params_.drop_late_frames) {
    // A live camera with one buffer: a reader that fell behind gets the newest exposed frame.
    const int64_t elapsed_ns = protocol::host_now_ns() - start_host_ns_;
    if (elapsed_ns > 0) {
      uint64_t newest = static_cast<uint64_t>(std::floor(static_cast<double>(elapsed_ns) * 1e-9 * params_.fps));
      if (params_.frame_count != 0) newest = std::min(newest, params_.frame_count - 1);
      if (newest > next_index_) {
        skipped_ += newest - next_index_;
        next_index_ = newest;
      }
    }
  }
  const uint64_t index = next_index_++;
  frame.image = renderer_.render(T_C_B(index), render_params(index));
  frame.t_host_ns = frame_time_ns(index);
  frame.index = index;
  frame.name.clear();
  if (params_.paced) {
    const auto wake = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(frame.t_host_ns));
    std::this_thread::sleep_until(wake);
  }
  return true;
}

std::string SyntheticCamera::describe() const {
  const vision::CameraIntrinsics& in = renderer_.intrinsics();
  char fps[32];
  std::snprintf(fps, sizeof fps, "%g", params_.fps);
  return "synthetic:" + std::to_string(in.width) + "x" + std::to_string(in.height) + "@" + fps;
}

}  // namespace cubexr::sim

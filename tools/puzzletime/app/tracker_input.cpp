#include "tools/puzzletime/app/tracker_input.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "core/protocol/host_clock.hpp"

namespace cubexr::puzzletime {

TrackerInput::TrackerInput(TrackerInputParams params)
    : params_(std::move(params)), click_(params_.click) {
  tracker::TrackerSetup setup;
  setup.model = params_.model;
  if (!params_.camera.empty()) {
    if (!params_.intrinsics) throw std::invalid_argument("a camera needs its intrinsics");
    setup.frames = vision::open_frame_source(params_.camera);
    setup.intrinsics = params_.intrinsics;
    has_camera_ = true;
  }
  tracker_ = std::make_unique<tracker::Tracker>(params_.device, std::move(setup), params_.tracker);
  tracker_->start();
}

TrackerInput::~TrackerInput() {
  if (tracker_) tracker_->stop();
}

bool TrackerInput::orientation_usable(const tracker::PoseSnapshot& s) const {
  return s.orientation_valid && (!has_camera_ || s.heading_from_camera);
}

void TrackerInput::poll(double t0_s, std::vector<CubeInput>& fresh) {
  tracker_->latest(last_);
  CubeInput in;
  // The host clock now, not the snapshot's time: the game's timers run while the cube is lost.
  in.t_s = std::max(last_t_s_, static_cast<double>(protocol::host_now_ns()) * 1e-9 - t0_s);
  last_t_s_ = in.t_s;
  in.q_ref_B = last_.q_W_B_quat().normalized();
  in.orientation_valid = orientation_usable(last_);
  in.grip_force_n = last_.grip_force_n;
  in.grip_click = click_.update(last_.force_stale ? 0.0 : last_.grip_force_n);
  fresh.push_back(in);
}

std::string TrackerInput::status() const {
  const tracker::PoseSnapshot& s = last_;
  if (s.sequence == 0) return "waiting for the cube " + params_.device.device;
  if (s.state == tracker::TrackingState::kLost) return "cube lost (no data from the device)";
  if (!s.orientation_valid) return "cube connected, waiting for its IMU";
  if (has_camera_ && !s.heading_from_camera) {
    return "cube connected: show it to the camera, held still";
  }
  char grip[48];
  std::snprintf(grip, sizeof grip, ", grip %.1f N", s.grip_force_n);
  if (!has_camera_) return std::string("cube: IMU only") + grip;
  return std::string("cube ") + tracker::to_string(s.state) + " (camera + IMU)" + grip;
}

bool TrackerInput::ok() const {
  return last_.sequence != 0 && orientation_usable(last_);
}

std::string TrackerInput::describe() const {
  std::string d =
      "tracker on " +
      (params_.device.device.empty() ? std::string("the first free cube") : params_.device.device);
  d += has_camera_ ? " + camera " + params_.camera : std::string(" (IMU only)");
  return d;
}

}  // namespace cubexr::puzzletime

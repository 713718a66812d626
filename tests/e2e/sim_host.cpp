#include "tests/e2e/sim_host.hpp"

#include <algorithm>

#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/sim/cube_renderer.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::e2e {

SimHost::SimHost(const SimHostParams& params) : params_(params) {
  const vision::CubeModel model = vision::load_cube_model(params_.cube_path);
  fwhost::SimulatedDeviceParams device;
  device.device_id = params_.device_id;
  device.port = params_.port;
  device.name = "cubexr-e2e-sim";
  device.cube.motion = params_.motion;
  device.cube.seed = params_.seed;
  device.cube.grip = params_.grip;
  device.cube.start_hold_s = params_.start_hold_s;
  device.cube.T_B_I = model.T_B_I;  // the IMU where the cube model says it is
  device_ = std::make_unique<fwhost::SimulatedDevice>(device);
  device_->start();

  if (!params_.camera) return;
  vision::MjpegServer::Params server;
  server.bind_address = "127.0.0.1";
  server.port = 0;
  server_ = std::make_unique<vision::MjpegServer>(server);
  // As cubexr sim --camera-port renders it, with frame 0 placed exactly on the device's motion
  // time (as cubexr record --simulate does), so that frame k shows truth(t0 + k / fps).
  sim::SyntheticCameraParams p;
  p.fps = params_.camera_fps;
  p.paced = true;
  p.render.blur_px = 0.6;
  p.render.read_noise = 2.0 / 255.0;
  p.start_host_ns = protocol::host_now_ns();
  p.t0_s = sim_time_s(p.start_host_ns);
  // The device owns the motion and outlives the camera (the destructor stops the camera first).
  std::shared_ptr<const sim::Motion> motion(&device_->cube().motion(), [](const sim::Motion*) {});
  const sim::CubeRenderer renderer(model, vision::load_intrinsics(params_.intrinsics_path));
  camera_ = std::make_unique<sim::SyntheticCamera>(renderer, motion, p);
  if (!params_.cube_offset_C.isZero()) {
    p.T_C_W = Eigen::Translation3d(params_.cube_offset_C) * camera_->T_C_W();
    camera_ = std::make_unique<sim::SyntheticCamera>(renderer, motion, p);
  }
  T_C_W_ = camera_->T_C_W();
  camera_thread_ = std::thread([this] { serve_camera(); });
}

SimHost::~SimHost() {
  stop_camera_ = true;
  if (camera_thread_.joinable()) camera_thread_.join();
  server_.reset();
  if (device_) device_->stop();
}

void SimHost::serve_camera() {
  vision::Frame frame;
  while (!stop_camera_ && camera_->read(frame)) server_->publish(frame.image);
}

int64_t SimHost::stop_device() {
  // Taken before the firmware thread ends, so that a time measured from it is never short.
  const int64_t t_ns = protocol::host_now_ns();
  device_->stop();
  return t_ns;
}

std::string SimHost::endpoint() const {
  return protocol::to_string({0x7F000001u, device_->port()});
}

double SimHost::sim_time_s(int64_t t_ns) const {
  return static_cast<double>(t_ns - device_->sim_start_host_ns()) * 1e-9;
}

Eigen::Isometry3d SimHost::T_W_B(int64_t t_ns) const {
  const sim::MotionState m = device_->cube().truth(sim_time_s(t_ns));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = m.q_W_B.normalized().toRotationMatrix();
  T.translation() = m.p_W_B;
  return T;
}

double SimHost::speed_m_s(int64_t t_ns) const {
  return device_->cube().truth(sim_time_s(t_ns)).v_W.norm();
}

double SimHost::rate_rad_s(int64_t t_ns) const {
  return device_->cube().truth(sim_time_s(t_ns)).w_B.norm();
}

double SimHost::grip_force_n(int64_t t_ns) const {
  const double t_s = sim_time_s(t_ns);
  double sum = 0.0;
  for (int c = 0; c < sim::SimulatedCube::kForceChannels; ++c)
    sum += device_->cube().grip_force_n(c, t_s);
  return sum;
}

}  // namespace cubexr::e2e

#include "tools/sim_rig/sim_rig.hpp"

#include "core/protocol/endpoint.hpp"
#include "core/protocol/host_clock.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::tools {

SimRig::SimRig(const SimRigParams& params) {
  const vision::CubeModel model = vision::load_cube_model(params.camera_params.cube_path);
  fwhost::SimulatedDeviceParams device;
  device.device_id = params.device_id;
  device.port = params.port;
  device.name = params.name;
  device.cube.motion = params.motion;
  device.cube.seed = params.seed;
  device.cube.grip = params.grip;
  device.cube.start_hold_s = params.start_hold_s;
  device.cube.T_B_I = model.T_B_I;  // the IMU where the cube model says it is
  device.imu_missing = params.imu_missing;
  device_ = std::make_unique<fwhost::SimulatedDevice>(device);
  device_->start();
  if (!params.camera) return;
  try {
    start_camera(params.camera_params);
  } catch (...) {
    device_->stop();
    throw;
  }
}

SimRig::~SimRig() {
  camera_.reset();
  if (device_) device_->stop();
}

int64_t SimRig::stop_device() {
  // Taken before the firmware thread ends, so that a time measured from it is never short.
  const int64_t t_ns = protocol::host_now_ns();
  device_->stop();
  return t_ns;
}

int64_t SimRig::stop_camera() {
  const int64_t t_ns = protocol::host_now_ns();
  camera_.reset();
  return t_ns;
}

int64_t SimRig::start_camera(SimCameraParams params) {
  if (params.port == 0) params.port = camera_port_;
  camera_.reset();
  const int64_t t_ns = protocol::host_now_ns();
  camera_ = std::make_unique<SimCameraServer>(*device_, params);
  camera_port_ = camera_->port();
  return t_ns;
}

std::string SimRig::endpoint() const {
  return protocol::to_string({0x7F000001u, device_->port()});
}

Eigen::Isometry3d SimRig::T_C_W() const {
  return camera_ ? camera_->T_C_W() : Eigen::Isometry3d::Identity();
}

double SimRig::sim_time_s(int64_t t_ns) const {
  return static_cast<double>(t_ns - device_->sim_start_host_ns()) * 1e-9;
}

Eigen::Isometry3d SimRig::T_W_B(int64_t t_ns) const {
  const sim::MotionState m = device_->cube().truth(sim_time_s(t_ns));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = m.q_W_B.normalized().toRotationMatrix();
  T.translation() = m.p_W_B;
  return T;
}

double SimRig::speed_m_s(int64_t t_ns) const {
  return device_->cube().truth(sim_time_s(t_ns)).v_W.norm();
}

double SimRig::rate_rad_s(int64_t t_ns) const {
  return device_->cube().truth(sim_time_s(t_ns)).w_B.norm();
}

double SimRig::grip_force_n(int64_t t_ns) const {
  double sum = 0.0;
  for (int c = 0; c < sim::SimulatedCube::kForceChannels; ++c) sum += channel_force_n(t_ns, c);
  return sum;
}

double SimRig::channel_force_n(int64_t t_ns, int channel) const {
  return device_->cube().grip_force_n(channel, sim_time_s(t_ns));
}

}  // namespace cubexr::tools

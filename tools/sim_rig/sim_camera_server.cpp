#include "tools/sim_rig/sim_camera_server.hpp"

#include "core/protocol/host_clock.hpp"
#include "core/sim/camera_profile.hpp"
#include "core/sim/cube_renderer.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::tools {

sim::SyntheticCameraParams device_camera_params(const fwhost::SimulatedDevice& device, double fps,
                                                const std::string& profile) {
  sim::SyntheticCameraParams p;
  p.fps = fps;
  p.paced = true;
  sim::apply_camera_profile(sim::camera_profile(profile), device.params().cube.seed, p);
  const sim::SimulatedCube* cube = &device.cube();
  p.grip_force_n = [cube](double t_s) {
    double total = 0.0;
    for (int c = 0; c < sim::SimulatedCube::kForceChannels; ++c) total += cube->grip_force_n(c, t_s);
    return total;
  };
  p.start_host_ns = protocol::host_now_ns();
  p.t0_s = static_cast<double>(p.start_host_ns - device.sim_start_host_ns()) * 1e-9;
  return p;
}

std::shared_ptr<const sim::Motion> device_motion(const fwhost::SimulatedDevice& device) {
  return std::shared_ptr<const sim::Motion>(&device.cube().motion(), [](const sim::Motion*) {});
}

SimCameraServer::SimCameraServer(const fwhost::SimulatedDevice& device,
                                 const SimCameraParams& params) {
  vision::MjpegServer::Params server;
  server.bind_address = params.bind_address;
  server.port = params.port;
  server_ = std::make_unique<vision::MjpegServer>(server);

  sim::SyntheticCameraParams p = device_camera_params(device, params.fps, params.camera_profile);
  const std::shared_ptr<const sim::Motion> motion = device_motion(device);
  const sim::CubeRenderer renderer(vision::load_cube_model(params.cube_path),
                                   vision::load_intrinsics(params.intrinsics_path));
  camera_ = std::make_unique<sim::SyntheticCamera>(renderer, motion, p);
  if (!params.cube_offset_C.isZero()) {
    p.T_C_W = Eigen::Translation3d(params.cube_offset_C) * camera_->T_C_W();
    camera_ = std::make_unique<sim::SyntheticCamera>(renderer, motion, p);
  }
  T_C_W_ = camera_->T_C_W();
  thread_ = std::thread([this] { serve(); });
}

SimCameraServer::~SimCameraServer() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void SimCameraServer::serve() {
  vision::Frame frame;
  while (!stop_ && camera_->read(frame)) server_->publish(frame.image);
}

}  // namespace cubexr::tools

// The simulated cube and its network camera, hosted in the test process so that the ground truth
// is known: fwhost::SimulatedDevice (the firmware core on the simulated board, real UDP) and, as
// `cubexr sim --camera-port` serves it, its rendered view as MJPEG over HTTP
// (vision::MjpegServer), which the layer opens as a network camera.
#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "core/sim/synthetic_camera.hpp"
#include "core/vision/mjpeg_server.hpp"
#include "firmware/host/simulated_device.hpp"

namespace cubexr::e2e {

struct SimHostParams {
  std::string motion = "slow";
  uint64_t seed = 1;
  std::string grip = "squeeze";
  // The cube lies still this long first: the tracker aligns its world with gravity from the
  // camera seeing the cube at rest (0.5-1 s of it), so the probe must start well inside it.
  double start_hold_s = 2.5;
  // 0: the first free simulated-cube port (51730..51745); the re-bind test reuses a port.
  uint16_t port = 0;
  uint64_t device_id = 0x02CBE0E2E001ull;
  bool camera = true;
  double camera_fps = 30.0;
  std::string intrinsics_path;  // the camera rendered (and configured in the layer)
  // The camera moved so that the cube appears shifted by this in C (the cube put down at
  // another place in view); zero: the synthetic camera's default, 0.6 m in front of the cube.
  Eigen::Vector3d cube_offset_C = Eigen::Vector3d::Zero();
  std::string cube_path;
};

class SimHost {
 public:
  // Builds and starts the device, then the camera (if any). Throws on a taken port.
  explicit SimHost(const SimHostParams& params);
  // Stops the camera, then the device.
  ~SimHost();
  SimHost(const SimHost&) = delete;
  SimHost& operator=(const SimHost&) = delete;

  // Stops the device (its socket stays bound until destruction); returns the host time (ns)
  // just before it stopped.
  int64_t stop_device();

  // "127.0.0.1:PORT", the layer's device.id.
  std::string endpoint() const;
  uint16_t port() const { return device_->port(); }
  std::string camera_url() const { return server_ ? server_->url() : std::string(); }
  uint64_t frames_published() const { return server_ ? server_->frames_published() : 0; }

  // The camera's pose in the simulation's world (identity without a camera).
  const Eigen::Isometry3d& T_C_W() const { return T_C_W_; }
  // Ground truth at host time t_ns (CLOCK_MONOTONIC): the cube body B in the sim world W and its
  // linear / angular speed; the grip force (sum of the three FSRs, N).
  Eigen::Isometry3d T_W_B(int64_t t_ns) const;
  double speed_m_s(int64_t t_ns) const;
  double rate_rad_s(int64_t t_ns) const;
  double grip_force_n(int64_t t_ns) const;

 private:
  double sim_time_s(int64_t t_ns) const;
  void serve_camera();

  SimHostParams params_;
  std::unique_ptr<fwhost::SimulatedDevice> device_;
  std::unique_ptr<vision::MjpegServer> server_;
  std::unique_ptr<sim::SyntheticCamera> camera_;
  Eigen::Isometry3d T_C_W_ = Eigen::Isometry3d::Identity();
  std::atomic<bool> stop_camera_{false};
  std::thread camera_thread_;
};

}  // namespace cubexr::e2e

// A simulated cube and its network camera in one process, with the ground truth at hand: the
// firmware core on the simulated board (fwhost::SimulatedDevice, real UDP) and its rendered camera
// (SimCameraServer). `cubexr demo`, the end-to-end tests and the layer benchmark run the driver
// against it and compare what an application sees with the truth.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>

#include "firmware/host/simulated_device.hpp"
#include "tools/sim_rig/sim_camera_server.hpp"

namespace cubexr::tools {

struct SimRigParams {
  std::string motion = "slow";
  uint64_t seed = 1;
  std::string grip = "squeeze";
  // The cube lies still this long first: the tracker aligns its world with gravity from the
  // camera seeing the cube at rest (0.5-1 s of it), so the application must start well inside it.
  double start_hold_s = 2.5;
  // 0: the first free simulated-cube port (51730..51745); a re-bind reuses a port.
  uint16_t port = 0;
  uint64_t device_id = 0x02CBE0E2E001ull;
  std::string name = "cubexr-sim";
  bool camera = true;
  SimCameraParams camera_params;  // its intrinsics_path is required with a camera
  // A cube whose IMU does not answer (its Hello reports the fault; no IMU samples).
  bool imu_missing = false;
};

class SimRig {
 public:
  // Builds and starts the device, then the camera (if any). Throws std::runtime_error on a taken
  // port or a bad camera / cube file.
  explicit SimRig(const SimRigParams& params);
  // Stops the camera, then the device.
  ~SimRig();
  SimRig(const SimRig&) = delete;
  SimRig& operator=(const SimRig&) = delete;

  // Stops the device (its socket stays bound until destruction); returns the host time (ns)
  // just before it stopped.
  int64_t stop_device();
  // The camera server killed (its clients' connections closed, its port free) and started again,
  // as a network camera that restarts: stop_camera returns the host time (ns) just before it
  // stopped, start_camera the time just before it starts serving again (at `params`; port 0
  // there: the port it had), so that no frame comes before either. Throws std::runtime_error as
  // the constructor.
  int64_t stop_camera();
  int64_t start_camera(SimCameraParams params);

  // "127.0.0.1:PORT", what the layer's device.id takes.
  std::string endpoint() const;
  uint16_t port() const { return device_->port(); }
  std::string device_id_string() const { return device_->id_string(); }
  // The device's session state (unbound, bound, streaming...), as its firmware has it.
  wire::SessionState device_state() const { return device_->state(); }
  std::string camera_url() const { return camera_ ? camera_->url() : std::string(); }
  uint16_t camera_port() const { return camera_port_; }
  uint64_t frames_published() const { return camera_ ? camera_->frames_published() : 0; }

  // The camera's pose in the simulation's world (identity without a camera).
  Eigen::Isometry3d T_C_W() const;
  // Ground truth at host time t_ns (CLOCK_MONOTONIC): the cube body B in the sim world W and its
  // linear / angular speed; the grip force (sum of the three FSRs, N).
  Eigen::Isometry3d T_W_B(int64_t t_ns) const;
  double speed_m_s(int64_t t_ns) const;
  double rate_rad_s(int64_t t_ns) const;
  double grip_force_n(int64_t t_ns) const;
  // One sensor's share of it (channel 0..2).
  double channel_force_n(int64_t t_ns, int channel) const;

 private:
  double sim_time_s(int64_t t_ns) const;

  std::unique_ptr<fwhost::SimulatedDevice> device_;
  std::unique_ptr<SimCameraServer> camera_;
  uint16_t camera_port_ = 0;  // the camera's port, kept while it is stopped
};

}  // namespace cubexr::tools

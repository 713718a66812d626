// A simulated cube's network camera: its motion rendered as the camera sees it
// (sim::SyntheticCamera, paced at the frame rate) and served as MJPEG over HTTP
// (vision::MjpegServer), as a phone used as a camera would serve it. Frame k shows the device's
// ground truth at motion time t0 + k / fps, with t0 taken on the device's own motion clock, so a
// tracker reading the stream sees the cube where the IMU stream says it is.
#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "core/sim/synthetic_camera.hpp"
#include "core/vision/mjpeg_server.hpp"
#include "firmware/host/simulated_device.hpp"

namespace cubexr::tools {

struct SimCameraParams {
  double fps = 30.0;
  std::string bind_address = "127.0.0.1";
  uint16_t port = 0;            // 0: an ephemeral port
  std::string intrinsics_path;  // OpenCV YAML of the rendered (and configured) camera
  std::string cube_path;        // the cube model (marker layout); empty: the built-in default
  // The camera moved so that the cube appears shifted by this in C (the cube put down at another
  // place in view); zero: the synthetic camera's default, 0.6 m in front of the cube.
  Eigen::Vector3d cube_offset_C = Eigen::Vector3d::Zero();
  // What the camera renders (sim::camera_profile_names(): ideal, webcam, ...): the image
  // pipeline, the exposure's motion blur, a hand holding the cube (a variant of the device's seed,
  // squeezing with the device's grip force).
  std::string camera_profile = "ideal";
};

// A synthetic camera's parameters for `device`'s motion, as `cubexr sim --camera-port` renders it:
// paced at `fps`, frame 0 now and placed on the device's motion clock (frame k shows the truth
// at t0 + k / fps), rendered as the camera profile `profile` says (sim/camera_profile.hpp; a hand
// of the device's seed squeezing with the device's grip force). Throws std::invalid_argument for
// an unknown profile. `device` must outlive the camera.
sim::SyntheticCameraParams device_camera_params(const fwhost::SimulatedDevice& device, double fps,
                                                const std::string& profile = "ideal");
// The device's motion, for a camera: the device owns it and must outlive the camera.
std::shared_ptr<const sim::Motion> device_motion(const fwhost::SimulatedDevice& device);

class SimCameraServer {
 public:
  // Starts serving at once. Throws std::runtime_error on a taken port or a bad file. `device` owns
  // the motion and must outlive this server.
  SimCameraServer(const fwhost::SimulatedDevice& device, const SimCameraParams& params);
  ~SimCameraServer();
  SimCameraServer(const SimCameraServer&) = delete;
  SimCameraServer& operator=(const SimCameraServer&) = delete;

  std::string url() const { return server_->url(); }
  uint16_t port() const { return server_->port(); }
  uint64_t frames_published() const { return server_->frames_published(); }
  // The camera's pose in the simulation's world.
  const Eigen::Isometry3d& T_C_W() const { return T_C_W_; }

 private:
  void serve();

  std::unique_ptr<vision::MjpegServer> server_;
  std::unique_ptr<sim::SyntheticCamera> camera_;
  Eigen::Isometry3d T_C_W_ = Eigen::Isometry3d::Identity();
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace cubexr::tools

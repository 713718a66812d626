// The cube through core's tracker (core/tracker/tracker.hpp) in this process: a device (id or
// HOST:PORT) and, optionally, a camera. The game gets the snapshot's q_W_B, its grip force, and
// the grip click from the force through GripClickDetector (grip_click.hpp).
//
// With a camera the orientation counts as valid only once its heading comes from the camera:
// before the first camera fix the IMU-only attitude has an arbitrary heading, and the fusion
// replaces it when it starts, which would turn every pose relative to a neutral captured before
// by that jump.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/protocol/device_client.hpp"
#include "core/tracker/tracker.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"
#include "core/vision/frame_source.hpp"
#include "tools/puzzletime/app/cube_input_source.hpp"
#include "tools/puzzletime/logic/grip_click.hpp"

namespace cubexr::puzzletime {

struct TrackerInputParams {
  protocol::DeviceClientParams device;
  // The camera (open_frame_source spec: /dev/videoN, N, URL, file, folder); empty: IMU only.
  std::string camera;
  std::optional<vision::CameraIntrinsics> intrinsics;  // required with a camera
  vision::CubeModel model = vision::CubeModel::default_model();
  tracker::TrackerParams tracker;
  GripClickDetector::Params click;
};

class TrackerInput final : public CubeInputSource {
 public:
  // Opens the camera and starts the tracker. Throws std::runtime_error (camera) or the
  // tracker's exceptions (std::invalid_argument, std::system_error).
  explicit TrackerInput(TrackerInputParams params);
  ~TrackerInput() override;

  void poll(double t0_s, std::vector<CubeInput>& fresh) override;
  std::string status() const override;
  bool ok() const override;
  std::string describe() const override;

  const tracker::PoseSnapshot& last() const { return last_; }

 private:
  bool orientation_usable(const tracker::PoseSnapshot& s) const;

  TrackerInputParams params_;
  bool has_camera_ = false;
  std::unique_ptr<tracker::Tracker> tracker_;
  GripClickDetector click_;
  tracker::PoseSnapshot last_;
  double last_t_s_ = 0.0;
};

}  // namespace cubexr::puzzletime

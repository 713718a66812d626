// A frame source of rendered frames: the cube moving along a Motion (core/sim/motion.hpp), seen
// by a fixed camera through CubeRenderer, as a vision::FrameSource, so the tracker can run on a
// simulated cube exactly as on a real camera.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/sim/cube_renderer.hpp"
#include "core/sim/motion.hpp"
#include "core/vision/frame_source.hpp"

namespace cubexr::sim {

struct SyntheticCameraParams {
  double fps = 30.0;              // frames per second of motion time and of the time stamps
  double t0_s = 0.0;              // motion time of frame 0
  // Host time of frame 0 (ns, steady clock); frame k is stamped start + k / fps.
  // < 0: the host clock when the camera is constructed.
  int64_t start_host_ns = -1;
  bool paced = false;             // true: read() sleeps until the frame's host time
  // Paced: a reader slower than fps gets the newest frame already exposed, the ones in between
  // are lost (skipped()), as from a live camera with one driver buffer; false: every frame, ever
  // later behind its time stamp.
  bool drop_late_frames = true;
  uint64_t frame_count = 0;       // frames before read() returns false; 0: endless
  // Camera pose in the motion's world W; unset: 0.6 m in front of the cube's start position
  // (along W's -y, W +y being forward), looking at it level (camera x = W +x, y = W -z).
  std::optional<Eigen::Isometry3d> T_C_W;
  // Rendering; with exposure_s > 0 the motion's velocities at each frame set the motion blur
  // (w_C_rad_s, v_C_m_s are overwritten). `seed` is offset by the frame index for the noise.
  RenderParams render;
};

class SyntheticCamera : public vision::FrameSource {
 public:
  // Throws std::invalid_argument for fps <= 0 or a null motion.
  SyntheticCamera(CubeRenderer renderer, std::shared_ptr<const Motion> motion,
                  SyntheticCameraParams params = {});

  // Renders the next frame (grey, CV_8UC1); false after frame_count frames.
  bool read(vision::Frame& frame) override;
  std::string describe() const override;  // "synthetic:1280x720@30"

  const Eigen::Isometry3d& T_C_W() const { return T_C_W_; }
  // Ground truth of frame `index`: the cube body in the camera frame.
  Eigen::Isometry3d T_C_B(uint64_t index) const;
  int64_t frame_time_ns(uint64_t index) const;
  // Frames skipped because the reader was late (paced, drop_late_frames).
  uint64_t skipped() const { return skipped_; }
  const CubeRenderer& renderer() const { return renderer_; }

 private:
  CubeRenderer renderer_;
  std::shared_ptr<const Motion> motion_;
  SyntheticCameraParams params_;
  Eigen::Isometry3d T_C_W_;
  int64_t start_host_ns_ = 0;
  uint64_t next_index_ = 0;
  uint64_t skipped_ = 0;
};

}  // namespace cubexr::sim

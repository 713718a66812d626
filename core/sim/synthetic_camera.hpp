// A frame source of rendered frames: the cube moving along a Motion (core/sim/motion.hpp), seen
// by a fixed camera through CubeRenderer, as a vision::FrameSource, so the tracker can run on a
// simulated cube exactly as on a real camera.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/sim/cube_renderer.hpp"
#include "core/sim/hand_model.hpp"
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
  // Rendering; with exposure_s > 0 or readout_s > 0 the motion's velocities at each frame set the
  // motion blur and the rolling shutter's shear (w_C_rad_s, v_C_m_s are overwritten). `seed` is
  // offset by the frame index for the noise. `hand` is overwritten when `hand` below is set.
  RenderParams render;
  // A hand holding the cube: set, each frame draws it at grip_force_n(frame time), in the grip
  // frame HandModel::grip_frame_B puts it for the cube's pose at motion time 0 (so a restarted
  // camera sees the same grip).
  std::optional<HandModel::Params> hand;
  // The total grip force (N, all force sensors) at motion time t_s: the hand that squeezes the
  // sensors is the one the camera sees. Unset: 0 N (a light hold).
  std::function<double(double t_s)> grip_force_n;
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
  // What frame `index` is rendered with (the hand, the blur's velocities, the seed): pass it to
  // renderer().visible_markers for the ground truth the hand leaves visible.
  RenderParams render_params(uint64_t index) const;
  // The hand, if any.
  const std::optional<HandModel>& hand() const { return hand_; }

 private:
  CubeRenderer renderer_;
  std::shared_ptr<const Motion> motion_;
  SyntheticCameraParams params_;
  Eigen::Isometry3d T_C_W_;
  std::optional<HandModel> hand_;
  int64_t start_host_ns_ = 0;
  uint64_t next_index_ = 0;
  uint64_t skipped_ = 0;
};

}  // namespace cubexr::sim

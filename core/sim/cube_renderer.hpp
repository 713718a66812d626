// The synthetic camera: renders the textured cube (core/vision cube model, marker_image) at a
// pose T_C_B through a camera model, so detection and pose can be scored against ground truth
// and a simulated cube can be "seen" by the tracker (cubexr sim --camera-port).
//
// Physically ordered: radiance in linear light (face albedo × lighting, background, occluders),
// each pixel area-integrated by supersampling (exact edges, no aliasing), the lens (distortion
// applied by inverse mapping: each output pixel's undistorted ray is traced), motion blur as the
// mean of sub-frame renders over the exposure (render_radiance), then the camera's image pipeline
// (camera_pipeline.hpp: exposure and gain, sensor noise in linear light, vignetting, the tone
// curve, sharpening, 8-bit quantisation, JPEG). Faces facing away are culled; the nearest face
// along each ray is drawn.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include <optional>

#include "core/sim/camera_pipeline.hpp"
#include "core/sim/hand_model.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::sim {

struct RenderParams {
  int supersample = 4;             // samples per pixel per axis
  // The camera's image pipeline. Unset: a plain camera of the three fields below (a manual,
  // unity-gain exposure whose brightness does not depend on exposure_s; no vignetting,
  // sharpening or JPEG). Set: that pipeline, and the three fields below are ignored; its
  // exposure_s is replaced by this struct's exposure_s (manual: the exposure; auto: its limit).
  std::optional<CameraPipelineParams> camera;
  double gamma = 2.2;              // output = 255 * linear^(1/gamma); 1: linear camera
  double background_linear = 0.2;  // uniform background radiance (0..1), unless clutter
  bool background_clutter = false; // seeded random rectangles and ellipses behind the cube
  double ambient = 0.35;           // face radiance = albedo * (ambient + diffuse * max(0, n·l))
  double diffuse = 0.65;
  Eigen::Vector3d light_dir_C = Eigen::Vector3d(-0.3, -0.5, -1.0).normalized();  // towards the light
  double white_albedo = 0.9, black_albedo = 0.04;
  double read_noise = 2.0 / 255.0;  // std of additive noise, linear units
  double shot_noise = 0.0;          // std = shot_noise * sqrt(linear)
  double blur_px = 0.0;             // extra Gaussian optical blur (sigma, pixels)
  // Motion blur: the pose moves by (w_C, v_C) over the exposure; `motion_samples` sub-frames.
  // With an auto-exposure camera: the exposure's upper limit (a bright scene gets less).
  double exposure_s = 0.0;
  Eigen::Vector3d w_C_rad_s = Eigen::Vector3d::Zero();  // angular velocity, camera frame
  Eigen::Vector3d v_C_m_s = Eigen::Vector3d::Zero();    // linear velocity, camera frame
  int motion_samples = 8;
  // false: every sub-pixel sample traces every sub-frame (the exact mean of motion_samples
  // renders; supersample^2 x motion_samples rays per pixel). true: each sub-pixel sample traces
  // one sub-frame in turn (supersample^2 rays per pixel, the time and the area sampled together,
  // as a distribution ray tracer does): with motion_samples <= supersample^2 every pixel still
  // sees every sub-frame, at a fraction of the cost; the blur's edges are a little noisier.
  bool interleave_motion_samples = false;
  // Occluders: discs in the image (centre, radius in pixels) at this radiance, in front of all.
  struct Occluder {
    cv::Point2d centre_px;
    double radius_px = 0;
    double linear = 0.5;
  };
  std::vector<Occluder> occluders;
  // A hand holding the cube (hand_model.hpp): capsules fixed in B, moving with the cube (motion
  // blur, rolling shutter), drawn with a depth test against the cube's faces. None: no hand.
  HandShape hand;
  // Rolling shutter: the rows are read out over readout_s, top to bottom; T_C_B is the pose at
  // the middle row's (mid-exposure) time, row y's that of (y + 0.5) / height - 0.5 readouts later,
  // under the same (w_C, v_C). The rows are rendered in readout_bands bands of one pose each.
  // 0: a global shutter.
  double readout_s = 0.0;
  int readout_bands = 24;
  uint64_t seed = 1;  // noise and clutter
};

class CubeRenderer {
 public:
  // Marker textures are built once per face (marker_image + the white face around it).
  CubeRenderer(vision::CubeModel model, vision::CameraIntrinsics intrinsics);

  // An 8-bit grey image (CV_8UC1) of intrinsics.width x height: render_radiance through the
  // camera's pipeline (RenderParams::camera, or the plain camera of gamma and noise).
  cv::Mat render(const Eigen::Isometry3d& T_C_B, const RenderParams& params = {}) const;
  // The scene's linear radiance (CV_32FC1) over an exposure of `exposure_s` (motion blur), with
  // the optical blur: what reaches the sensor, before its pipeline.
  cv::Mat render_radiance(const Eigen::Isometry3d& T_C_B, const RenderParams& params,
                          double exposure_s) const;
  // The pipeline render() applies for `params`.
  static CameraPipelineParams pipeline_params(const RenderParams& params);

  // Ground-truth corners of every marker visible at T_C_B (facing the camera, all four corners in
  // front of it and inside the image, not touching a disc occluder, not wholly behind the hand):
  // id and distorted pixels in OpenCV's corner order (with a rolling shutter: where each corner's
  // row saw it). The hand may cover part of a marker: covered_fraction is the part of its area
  // behind the hand (sampled on a 20 x 20 grid at T_C_B), corner_covered which corners are.
  struct VisibleMarker {
    int id = -1;
    std::array<cv::Point2d, 4> corners_px;
    double covered_fraction = 0.0;
    std::array<bool, 4> corner_covered{};
  };
  std::vector<VisibleMarker> visible_markers(const Eigen::Isometry3d& T_C_B,
                                             const RenderParams& params = {}) const;

  const vision::CubeModel& model() const { return model_; }
  const vision::CameraIntrinsics& intrinsics() const { return intrinsics_; }

 private:
  vision::CubeModel model_;
  vision::CameraIntrinsics intrinsics_;
  // Per face: the fraction of white (CV_32F, linear: 1 white, 0 black; RenderParams' albedos
  // are applied at render time), the marker centred on the white face.
  std::vector<cv::Mat> face_textures_;
  // With distortion: the undistorted normalised ray (x/z, y/z) of every pixel corner, (height+1)
  // x (width+1) CV_64FC2, entry (j, i) for the distorted position (i - 0.5, j - 0.5); empty without.
  cv::Mat corner_rays_;
};

}  // namespace cubexr::sim

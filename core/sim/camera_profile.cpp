// The named simulated cameras (camera_profile.hpp). The webcam's figures are a typical 1-2 um
// pixel's: ~6000 e- full well (shot noise 1/sqrt(6000) of full scale at unity gain), a few
// electrons of read noise plus the converter's, a dim room (full scale at unity gain needs 20 ms).
#include "core/sim/camera_profile.hpp"

#include <stdexcept>

namespace cubexr::sim {
namespace {

CameraProfile ideal() {
  CameraProfile p;
  p.name = "ideal";
  p.summary = "clean render: no hand, no motion blur, gamma 2.2, 2 grey levels of noise";
  p.render.blur_px = 0.6;
  p.render.read_noise = 2.0 / 255.0;
  return p;
}

CameraPipelineParams webcam_pipeline() {
  CameraPipelineParams c;
  c.auto_exposure = true;
  c.reference_exposure_s = 0.020;  // a dim room: 10 ms needs a gain of ~2 for the target
  c.target_mean = 0.25;
  c.min_gain = 1.0;
  c.max_gain = 16.0;
  c.read_noise = 0.5 / 255.0;
  c.shot_noise = 0.013;  // 1 / sqrt(6000 e-)
  c.dark_current_per_s = 0.02;
  c.vignetting = 0.25;
  c.tone = ToneCurve::srgb();
  c.sharpen_amount = 0.8;
  c.sharpen_radius_px = 1.5;
  c.jpeg_quality = 80;
  return c;
}

CameraProfile webcam() {
  CameraProfile p;
  p.name = "webcam";
  p.summary = "a held cube on a webcam: hand, 10 ms auto exposure with motion blur, sRGB, "
              "sharpening 0.8/1.5 px, JPEG 80, vignetting, gain noise";
  p.render.camera = webcam_pipeline();
  p.render.exposure_s = 0.010;
  // 3 x 3 samples per pixel, each at one of 9 times of the exposure: a real-time render (the
  // sim serves it at 30 fps) whose edges are still area-integrated to 1/81 of a pixel.
  p.render.supersample = 3;
  p.render.motion_samples = 9;
  p.render.interleave_motion_samples = true;
  p.render.blur_px = 0.7;
  p.hand = true;
  return p;
}

CameraProfile webcam_short() {
  CameraProfile p = webcam();
  p.name = "webcam-short";
  p.summary = "webcam at a 2 ms manual exposure: less smear, ~5x the gain and more noise";
  // Manual exposure, the gain still automatic (as PS Move trackers set their cameras).
  p.render.exposure_s = 0.002;
  return p;
}

CameraProfile webcam_rolling() {
  CameraProfile p = webcam();
  p.name = "webcam-rolling";
  p.summary = "webcam with a rolling shutter read out over 25 ms";
  p.render.readout_s = 0.025;
  return p;
}

CameraProfile linear() {
  CameraProfile p;
  p.name = "linear";
  p.summary = "machine-vision camera: no hand, 10 ms exposure with motion blur, gamma 1, "
              "no sharpening, no JPEG";
  CameraPipelineParams c;
  c.auto_exposure = true;
  c.reference_exposure_s = 0.010;
  c.read_noise = 0.5 / 255.0;
  c.shot_noise = 0.008;  // a larger pixel: ~15000 e-
  c.tone = ToneCurve::linear();
  p.render.camera = c;
  p.render.exposure_s = 0.010;
  p.render.motion_samples = 16;
  p.render.interleave_motion_samples = true;
  p.render.blur_px = 0.5;
  return p;
}

}  // namespace

const std::vector<std::string>& camera_profile_names() {
  static const std::vector<std::string> names = {"ideal", "webcam", "webcam-short",
                                                 "webcam-rolling", "linear"};
  return names;
}

std::string camera_profile_list() {
  std::string list;
  for (const std::string& n : camera_profile_names()) list += (list.empty() ? "" : ", ") + n;
  return list;
}

void apply_camera_profile(const CameraProfile& profile, uint64_t seed,
                          SyntheticCameraParams& params) {
  const uint64_t render_seed = params.render.seed;
  params.render = profile.render;
  params.render.seed = render_seed;
  params.hand.reset();
  if (profile.hand) params.hand = HandModel::variant(seed);
}

CameraProfile camera_profile(std::string_view name) {
  if (name == "ideal") return ideal();
  if (name == "webcam") return webcam();
  if (name == "webcam-short") return webcam_short();
  if (name == "webcam-rolling") return webcam_rolling();
  if (name == "linear") return linear();
  throw std::invalid_argument("camera profile '" + std::string(name) +
                              "': expected one of " + camera_profile_list());
}

}  // namespace cubexr::sim

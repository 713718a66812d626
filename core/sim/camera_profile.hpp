// Named cameras for the simulation (`--camera-profile NAME`): what a synthetic camera renders —
// the image pipeline (camera_pipeline.hpp), the exposure and its motion blur, the readout, the lens
// blur, and whether a hand holds the cube (hand_model.hpp).
//
//   ideal         the clean render the unit tests use: no hand, an instantaneous exposure, gamma
//                 2.2, light optical blur (0.6 px) and 2 grey levels of read noise.
//   webcam        what a user's webcam sees: a hand gripping the cube, a 10 ms exposure with the
//                 true motion blur, auto exposure in a dim room (gain ~2), sRGB, sharpening 0.8 at
//                 1.5 px, JPEG quality 80, vignetting, shot and read noise scaled by the gain.
//   webcam-short  the same webcam asked for a 2 ms manual exposure (issue 14 part 5): a fifth of
//                 the smear, ~5x the gain, so ~2-4x the noise.
//   webcam-rolling  webcam with a rolling shutter read out over 25 ms.
//   linear        a machine-vision camera: no hand, 10 ms exposure with motion blur, gamma 1, no
//                 sharpening, no JPEG, low noise.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/sim/cube_renderer.hpp"
#include "core/sim/synthetic_camera.hpp"

namespace cubexr::sim {

struct CameraProfile {
  std::string name;
  std::string summary;  // one line, for --help and logs
  // The rendering of every frame; exposure_s > 0 means motion blur from the true velocities.
  RenderParams render;
  // A hand grips the cube: HandModel::variant(seed of the simulation).
  bool hand = false;
};

// Throws std::invalid_argument naming `name` and the known profiles.
CameraProfile camera_profile(std::string_view name);
const std::vector<std::string>& camera_profile_names();
// "ideal, webcam, ..." for help texts and errors.
std::string camera_profile_list();

// A synthetic camera's rendering as `profile` has it: params.render (its seed kept) and the hand
// (HandModel::variant(seed) when the profile has one; cleared otherwise). The grip force stays
// the caller's (params.grip_force_n).
void apply_camera_profile(const CameraProfile& profile, uint64_t seed, SyntheticCameraParams& params);

}  // namespace cubexr::sim

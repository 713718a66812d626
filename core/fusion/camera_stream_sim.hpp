// A simulated camera stream from a reference trajectory (`cubexr camsim`): what a marker tracker
// would deliver for a body moving along the reference — frames at a fixed rate, pose noise
// (larger along the camera's depth axis, as a monocular pose is), a latency, random drops,
// occlusion bursts and, with an exposure time, motion-correlated losses: a frame smeared by the
// motion during its exposure beyond what the detector reads is lost, and a smeared frame that is
// read is noisier. Lets real IMU data (BROAD) meet a camera — and lose it exactly when the motion
// is fast, as a real one does.
#pragma once

#include <cstdint>
#include <vector>

#include "core/fusion/camera_csv.hpp"
#include "core/fusion/fusion_metrics.hpp"

namespace cubexr::fusion {

struct CameraStreamParams {
  double rate_hz = 30.0;
  double latency_s = 0.040;                 // arrival = exposure + latency (+ jitter)
  double latency_jitter_s = 0.0;            // uniform in [0, jitter]
  double rotation_sigma_deg = 0.7;          // per axis, a small rotation applied on the left
  double position_sigma_lateral_m = 0.002;  // across the optical axis
  double position_sigma_depth_m = 0.008;    // along it
  // The camera's optical axis in W (normalised): the depth direction of the noise.
  Eigen::Vector3d depth_axis_W = Eigen::Vector3d::UnitY();
  double drop_probability = 0.05;     // each frame independently
  double occlusion_duration_s = 1.2;  // 0: no occlusions
  double occlusion_period_s = 10.0;   // mean time between burst starts (uniform ±25 %); the
                                      // first starts one such interval after t0
  // Motion blur (exposure_s > 0). The smear of a frame is how far, in pixels, a point of the body
  // moves in the image during the exposure [t − exposure/2, t + exposure/2] (t: the frame's
  // time), bounded by its translation and its rotation at the body's extent:
  //   smear = f/Z · (|Δp_⊥| + |Δp_∥| · r/Z + r · |Δθ|)
  // with Δp the reference's displacement over the exposure (⊥ across depth_axis_W, ∥ along it:
  // moving towards the camera scales the image about the body's centre), Δθ its rotation angle,
  // f the focal length, Z the camera's distance and r the body's extent.
  double exposure_s = 0.0;          // 0: no blur (no motion-correlated losses, no extra noise)
  double camera_distance_m = 0.5;   // Z: a cube held half a metre from a webcam
  double focal_px = 900.0;          // f: a 1280×720 webcam (~70° horizontal field of view)
  double body_extent_m = 0.052;     // r: the corners of the 60 mm cube from its centre
  // Frames smeared beyond this are lost: a marker's bit cells (~5 px at 0.5 m) wash out.
  double max_smear_px = 12.0;
  // The pose noise of a frame that is kept grows with its smear: every sigma × (1 + this · smear).
  double noise_growth_per_smear_px = 0.1;  // ×2.2 at the 12 px limit
  uint64_t seed = 1;
};

// The smear (px, see CameraStreamParams) of a frame at t_s, from the reference's poses at the
// ends of the exposure (interpolated; an end without a reference is replaced by the frame's
// time, so a half-seen exposure counts half). 0 when exposure_s is 0 or t_s has no reference.
double exposure_smear_px(const std::vector<ReferenceRow>& reference, double t_s,
                         const CameraStreamParams& params);

// Frames at t0 + k/rate (t0 = first reference time) while the reference lasts, pose interpolated
// (lerp, slerp) between the bracketing rows; no frame where either row lacks a reference, during
// a burst, when dropped or when smeared beyond max_smear_px. Deterministic for a seed. Throws
// std::invalid_argument for a rate, latency or sigma that is not finite and positive (or >= 0
// for latency, sigmas, probability, exposure, growth), for a distance, focal length or smear
// limit that is not finite and positive, and for reference times that are not finite and
// increasing. Noise: q = exp(dθ) q_ref with dθ ~ N(0, σ_rot²) per axis in W; p = p_ref + lateral
// noise across depth_axis_W + depth noise along it, every sigma scaled by
// 1 + noise_growth_per_smear_px · smear. Random numbers are made from std::mt19937_64 here (not
// std::normal_distribution), so a seed gives the same stream with every standard library.
std::vector<CameraCsvRow> simulate_camera_stream(const std::vector<ReferenceRow>& reference,
                                                 const CameraStreamParams& params);

}  // namespace cubexr::fusion

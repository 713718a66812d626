// A simulated camera stream from a reference trajectory (`cubexr camsim`): what a marker tracker
// would deliver for a body moving along the reference — frames at a fixed rate, pose noise
// (larger along the camera's depth axis, as a monocular pose is), a latency, random drops and
// occlusion bursts. Lets real IMU data (BROAD) meet a camera.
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
  uint64_t seed = 1;
};

// Frames at t0 + k/rate (t0 = first reference time) while the reference lasts, pose interpolated
// (lerp, slerp) between the bracketing rows; no frame where either row lacks a reference, during
// a burst or when dropped. Deterministic for a seed. Throws std::invalid_argument for a rate,
// latency or sigma that is not finite and positive (or >= 0 for latency, sigmas, probability),
// and for reference times that are not finite and increasing. Noise: q = exp(dθ) q_ref with dθ ~
// N(0, σ_rot²) per axis in W; p = p_ref + lateral noise across depth_axis_W + depth noise along
// it. Random numbers are made from std::mt19937_64 here (not std::normal_distribution), so a seed
// gives the same stream with every standard library.
std::vector<CameraCsvRow> simulate_camera_stream(const std::vector<ReferenceRow>& reference,
                                                 const CameraStreamParams& params);

}  // namespace cubexr::fusion

#include "core/fusion/camera_stream_sim.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace cubexr::fusion {
namespace {

// The random draws. std::mt19937_64's output is fixed by the standard, the distributions are
// not, so uniform and normal deviates are made here: a stream reads the same with every
// standard library.
class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1), 53 bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Standard normal, Box–Muller (both deviates of a pair are used).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// One independent stream per effect (splitmix64 of seed and a salt), so that e.g. a different
// drop probability leaves the noise of the frames that remain unchanged.
uint64_t stream_seed(uint64_t seed, uint64_t salt) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (salt + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

void check_param(bool ok, const char* name, double value, const char* expected) {
  if (!ok) {
    throw std::invalid_argument(std::string("camera stream: ") + name + " = " +
                                std::to_string(value) + ", expected " + expected);
  }
}

void validate(const CameraStreamParams& p) {
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  check_param(std::isfinite(p.rate_hz) && p.rate_hz > 0.0, "rate_hz", p.rate_hz, "finite and > 0");
  check_param(non_negative(p.latency_s), "latency_s", p.latency_s, "finite and >= 0");
  check_param(non_negative(p.latency_jitter_s), "latency_jitter_s", p.latency_jitter_s,
              "finite and >= 0");
  check_param(non_negative(p.rotation_sigma_deg), "rotation_sigma_deg", p.rotation_sigma_deg,
              "finite and >= 0");
  check_param(non_negative(p.position_sigma_lateral_m), "position_sigma_lateral_m",
              p.position_sigma_lateral_m, "finite and >= 0");
  check_param(non_negative(p.position_sigma_depth_m), "position_sigma_depth_m",
              p.position_sigma_depth_m, "finite and >= 0");
  check_param(non_negative(p.drop_probability) && p.drop_probability <= 1.0, "drop_probability",
              p.drop_probability, "in [0, 1]");
  check_param(non_negative(p.occlusion_duration_s), "occlusion_duration_s", p.occlusion_duration_s,
              "finite and >= 0");
  if (p.occlusion_duration_s > 0.0) {
    check_param(std::isfinite(p.occlusion_period_s) && p.occlusion_period_s > 0.0,
                "occlusion_period_s", p.occlusion_period_s, "finite and > 0");
  }
  check_param(non_negative(p.exposure_s), "exposure_s", p.exposure_s, "finite and >= 0");
  if (p.exposure_s > 0.0) {
    const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    check_param(positive(p.camera_distance_m), "camera_distance_m", p.camera_distance_m,
                "finite and > 0");
    check_param(positive(p.focal_px), "focal_px", p.focal_px, "finite and > 0");
    check_param(non_negative(p.body_extent_m), "body_extent_m", p.body_extent_m,
                "finite and >= 0");
    check_param(positive(p.max_smear_px), "max_smear_px", p.max_smear_px, "finite and > 0");
    check_param(non_negative(p.noise_growth_per_smear_px), "noise_growth_per_smear_px",
                p.noise_growth_per_smear_px, "finite and >= 0");
  }
  const double axis_norm = p.depth_axis_W.norm();
  check_param(std::isfinite(axis_norm) && axis_norm > 1e-9, "|depth_axis_W|", axis_norm,
              "finite and > 0");
}

// The exponential map of a rotation vector (rad).
Eigen::Quaterniond exp_rotation(const Eigen::Vector3d& theta) {
  const double angle = theta.norm();
  if (angle < 1e-12) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, theta / angle));
}

struct ReferencePose {
  Eigen::Vector3d p_W_M;
  Eigen::Quaterniond q_W_M;
};

// The reference at t: lerp and slerp between the bracketing rows, both with a reference (the
// last row alone at its own time); none outside the rows or where a bracketing row lacks one.
std::optional<ReferencePose> reference_at(const std::vector<ReferenceRow>& reference, double t) {
  if (reference.empty() || t < reference.front().t_s || t > reference.back().t_s) {
    return std::nullopt;
  }
  const auto after = std::upper_bound(
      reference.begin(), reference.end(), t,
      [](double time, const ReferenceRow& row) { return time < row.t_s; });
  const ReferenceRow& a = *(after - 1);
  if (!a.has_ref) return std::nullopt;
  if (after == reference.end()) return ReferencePose{a.p_W_M, a.q_W_M.normalized()};
  const ReferenceRow& b = *after;
  if (!b.has_ref) return std::nullopt;
  const double s = (t - a.t_s) / (b.t_s - a.t_s);
  return ReferencePose{(1.0 - s) * a.p_W_M + s * b.p_W_M,
                       a.q_W_M.normalized().slerp(s, b.q_W_M.normalized())};
}

}  // namespace

double exposure_smear_px(const std::vector<ReferenceRow>& reference, double t_s,
                         const CameraStreamParams& params) {
  if (!(params.exposure_s > 0.0)) return 0.0;
  const std::optional<ReferencePose> centre = reference_at(reference, t_s);
  if (!centre) return 0.0;
  const double half = 0.5 * params.exposure_s;
  const ReferencePose start = reference_at(reference, t_s - half).value_or(*centre);
  const ReferencePose end = reference_at(reference, t_s + half).value_or(*centre);
  const Eigen::Vector3d depth = params.depth_axis_W.normalized();
  const Eigen::Vector3d dp = end.p_W_M - start.p_W_M;
  const double along = std::abs(dp.dot(depth));
  const double across = (dp - dp.dot(depth) * depth).norm();
  const double angle = start.q_W_M.angularDistance(end.q_W_M);
  const double Z = params.camera_distance_m;
  const double r = params.body_extent_m;
  return params.focal_px / Z * (across + along * r / Z + r * angle);
}

std::vector<CameraCsvRow> simulate_camera_stream(const std::vector<ReferenceRow>& reference,
                                                 const CameraStreamParams& params) {
  validate(params);
  for (size_t i = 0; i < reference.size(); ++i) {
    if (!std::isfinite(reference[i].t_s) || (i > 0 && !(reference[i].t_s > reference[i - 1].t_s))) {
      throw std::invalid_argument("camera stream: reference row " + std::to_string(i) +
                                  ": t_s not finite or not after the previous row");
    }
  }
  std::vector<CameraCsvRow> frames;
  if (reference.empty()) return frames;

  Random noise(stream_seed(params.seed, 0));
  Random drops(stream_seed(params.seed, 1));
  Random bursts(stream_seed(params.seed, 2));
  Random jitter(stream_seed(params.seed, 3));

  // Noise axes: the depth axis and two lateral axes across it.
  const Eigen::Vector3d depth = params.depth_axis_W.normalized();
  const Eigen::Vector3d lateral1 = depth.unitOrthogonal();
  const Eigen::Vector3d lateral2 = depth.cross(lateral1);
  const double rotation_sigma_rad = params.rotation_sigma_deg * std::numbers::pi / 180.0;

  const double t0 = reference.front().t_s;
  const double t_end = reference.back().t_s;
  const bool occlusions = params.occlusion_duration_s > 0.0;
  // Bursts start a period (uniform ±25 %) after the previous start; the first one a period after
  // the stream's start, so that the fusion can initialise.
  const auto next_interval = [&] {
    return params.occlusion_period_s * (0.75 + 0.5 * bursts.uniform());
  };
  double burst_start = occlusions ? t0 + next_interval() : std::numeric_limits<double>::infinity();

  size_t row = 0;  // reference[row].t_s <= t < reference[row + 1].t_s
  for (uint64_t k = 0;; ++k) {
    const double t = t0 + static_cast<double>(k) / params.rate_hz;
    if (t > t_end) break;
    // Every frame slot draws the same numbers, used or not: the stream stays aligned.
    const Eigen::Vector3d d_theta(noise.normal(), noise.normal(), noise.normal());
    const Eigen::Vector3d d_pos(noise.normal(), noise.normal(), noise.normal());
    const double drop_draw = drops.uniform();
    const double jitter_draw = jitter.uniform();

    while (occlusions && t >= burst_start + params.occlusion_duration_s) {
      burst_start += next_interval();
    }
    if (occlusions && t >= burst_start) continue;
    if (drop_draw < params.drop_probability) continue;

    while (row + 1 < reference.size() && reference[row + 1].t_s <= t) ++row;
    const ReferenceRow& a = reference[row];
    Eigen::Vector3d p = a.p_W_M;
    Eigen::Quaterniond q = a.q_W_M.normalized();
    if (!a.has_ref) continue;
    if (row + 1 < reference.size()) {
      const ReferenceRow& b = reference[row + 1];
      if (!b.has_ref) continue;
      const double s = (t - a.t_s) / (b.t_s - a.t_s);
      p = (1.0 - s) * a.p_W_M + s * b.p_W_M;
      q = q.slerp(s, b.q_W_M.normalized());
    }

    const double smear_px = exposure_smear_px(reference, t, params);
    if (smear_px > params.max_smear_px) continue;
    const double noise_scale = 1.0 + params.noise_growth_per_smear_px * smear_px;

    CameraCsvRow frame;
    frame.t_s = t;
    frame.arrival_s = t + params.latency_s + params.latency_jitter_s * jitter_draw;
    frame.q_W_M = (exp_rotation(noise_scale * rotation_sigma_rad * d_theta) * q).normalized();
    frame.p_W_M = p +
                  noise_scale * params.position_sigma_lateral_m *
                      (d_pos.x() * lateral1 + d_pos.y() * lateral2) +
                  noise_scale * params.position_sigma_depth_m * d_pos.z() * depth;
    frames.push_back(frame);
  }
  return frames;
}

}  // namespace cubexr::fusion

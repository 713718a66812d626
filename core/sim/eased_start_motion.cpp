#include "core/sim/eased_start_motion.hpp"

#include <algorithm>
#include <stdexcept>

namespace cubexr::sim {

EasedStartMotion::EasedStartMotion(std::unique_ptr<Motion> inner, const Params& params)
    : inner_(std::move(inner)), params_(params) {
  if (!inner_) throw std::invalid_argument("EasedStartMotion: no inner motion");
  if (!(params_.hold_s >= 0.0)) throw std::invalid_argument("EasedStartMotion: hold_s must be >= 0");
  if (!(params_.ramp_s > 0.0)) throw std::invalid_argument("EasedStartMotion: ramp_s must be > 0");
}

MotionState EasedStartMotion::at(double t_s) const {
  const double T = params_.ramp_s;
  const double u = std::clamp((t_s - params_.hold_s) / T, 0.0, 1.0);
  // s' = 3u² - 2u³ (smoothstep), s = ∫ s' dt = T (u³ - u⁴/2) during the ramp, s'' = 6u(1-u)/T.
  double s = 0.0, sp = 0.0, spp = 0.0;
  if (t_s <= params_.hold_s) {
    s = 0.0;
  } else if (u < 1.0) {
    s = T * (u * u * u - 0.5 * u * u * u * u);
    sp = u * u * (3.0 - 2.0 * u);
    spp = 6.0 * u * (1.0 - u) / T;
  } else {
    s = 0.5 * T + (t_s - params_.hold_s - T);
    sp = 1.0;
  }
  return warped(*inner_, s, sp, spp, t_s);
}

}  // namespace cubexr::sim

#include "core/sim/pausing_motion.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cubexr::sim {

PausingMotion::PausingMotion(std::unique_ptr<Motion> inner, const Params& params)
    : inner_(std::move(inner)), params_(params) {
  if (!inner_) throw std::invalid_argument("PausingMotion: no inner motion");
  // The negated comparisons also reject NaN.
  if (!(params_.move_s > 0.0) || !std::isfinite(params_.move_s)) {
    throw std::invalid_argument("PausingMotion: move_s must be > 0 and finite");
  }
  if (!(params_.hold_s >= 0.0) || !std::isfinite(params_.hold_s)) {
    throw std::invalid_argument("PausingMotion: hold_s must be >= 0 and finite");
  }
  if (!(params_.ramp_s > 0.0)) throw std::invalid_argument("PausingMotion: ramp_s must be > 0");
  if (!(2.0 * params_.ramp_s <= params_.move_s)) {
    throw std::invalid_argument("PausingMotion: ramp_s must be <= move_s / 2 (move_s " +
                                std::to_string(params_.move_s) + ", ramp_s " +
                                std::to_string(params_.ramp_s) + ")");
  }
}

bool PausingMotion::in_hold(double t_s) const {
  if (params_.hold_s <= 0.0) return false;
  const double P = period_s();
  const double tau = t_s - std::floor(t_s / P) * P;
  // tau == 0 is the end of the previous period's hold.
  return tau >= params_.move_s || tau == 0.0;
}

MotionState PausingMotion::at(double t_s) const {
  if (params_.hold_s <= 0.0) return inner_->at(t_s);
  const double P = period_s();
  const double M = params_.move_s;
  const double T = params_.ramp_s;
  const double D = M - T;  // inner time per move segment: two half-weight ramps and the cruise
  const double k = std::floor(t_s / P);
  const double tau = t_s - k * P;
  // s' = 3x² - 2x³ (smoothstep), ∫ s' dt = T (x³ - x⁴/2), s'' = ±6x(1-x)/T on the ramps.
  double s = 0.0, sp = 0.0, spp = 0.0;
  if (tau < T) {
    const double x = tau / T;
    s = T * (x * x * x - 0.5 * x * x * x * x);
    sp = x * x * (3.0 - 2.0 * x);
    spp = 6.0 * x * (1.0 - x) / T;
  } else if (tau <= M - T) {
    s = 0.5 * T + (tau - T);
    sp = 1.0;
  } else if (tau < M) {
    const double y = (M - tau) / T;
    s = D - T * (y * y * y - 0.5 * y * y * y * y);
    sp = y * y * (3.0 - 2.0 * y);
    spp = -6.0 * y * (1.0 - y) / T;
  } else {
    s = D;
  }
  return warped(*inner_, k * D + s, sp, spp, t_s);
}

}  // namespace cubexr::sim

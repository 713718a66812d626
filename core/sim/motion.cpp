#include "core/sim/motion.hpp"

#include <stdexcept>
#include <string>

#include "core/sim/named_motions.hpp"

namespace cubexr::sim {

MotionState warped(const Motion& inner, double s, double s_dot, double s_ddot, double t_s) {
  MotionState m = inner.at(s);
  m.a_W = m.a_W * s_dot * s_dot + m.v_W * s_ddot;
  m.v_W *= s_dot;
  m.alpha_B = m.alpha_B * s_dot * s_dot + m.w_B * s_ddot;
  m.w_B *= s_dot;
  m.t_s = t_s;
  return m;
}

const std::vector<std::string_view>& motion_names() {
  static const std::vector<std::string_view> kNames = {"rest", "slow", "fast", "figure8"};
  return kNames;
}

std::unique_ptr<Motion> make_motion(std::string_view name, uint64_t seed) {
  if (name == "rest") return std::make_unique<RestMotion>(RestMotion::Params{});
  if (name == "slow") return std::make_unique<SlowMotion>(SlowMotion::Params{}, seed);
  if (name == "fast") return std::make_unique<FastMotion>(FastMotion::Params{}, seed);
  if (name == "figure8") return std::make_unique<Figure8Motion>(Figure8Motion::Params{}, seed);
  std::string valid;
  for (std::string_view n : motion_names()) {
    if (!valid.empty()) valid += ", ";
    valid += n;
  }
  throw std::invalid_argument("unknown motion '" + std::string(name) + "' (valid: " + valid + ")");
}

}  // namespace cubexr::sim

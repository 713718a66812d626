#include "core/sim/motion.hpp"

#include <stdexcept>
#include <string>

#include "core/sim/named_motions.hpp"
#include "core/sim/scripted_motion.hpp"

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

namespace {

std::string valid_motion_names() {
  std::string valid;
  for (std::string_view n : motion_names()) {
    if (!valid.empty()) valid += ", ";
    valid += n;
  }
  return valid + ", or " + std::string(kScriptMotionPrefix) + "FILE.csv";
}

std::string script_path(std::string_view name) {
  return std::string(name.substr(kScriptMotionPrefix.size()));
}

}  // namespace

bool is_script_motion(std::string_view name) {
  return name.starts_with(kScriptMotionPrefix);
}

std::unique_ptr<Motion> make_motion(std::string_view name, uint64_t seed) {
  if (name == "rest") return std::make_unique<RestMotion>(RestMotion::Params{});
  if (name == "slow") return std::make_unique<SlowMotion>(SlowMotion::Params{}, seed);
  if (name == "fast") return std::make_unique<FastMotion>(FastMotion::Params{}, seed);
  if (name == "figure8") return std::make_unique<Figure8Motion>(Figure8Motion::Params{}, seed);
  if (is_script_motion(name) && name.size() > kScriptMotionPrefix.size()) {
    return std::make_unique<ScriptedMotion>(read_motion_script(script_path(name)).poses);
  }
  throw std::invalid_argument("unknown motion '" + std::string(name) +
                              "' (valid: " + valid_motion_names() + ")");
}

std::string motion_name_error(std::string_view name) {
  for (std::string_view n : motion_names()) {
    if (name == n) return {};
  }
  if (is_script_motion(name) && name.size() > kScriptMotionPrefix.size()) {
    try {
      read_motion_script(script_path(name));
      return {};
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
  }
  return "unknown motion '" + std::string(name) + "' (valid: " + valid_motion_names() + ")";
}

}  // namespace cubexr::sim

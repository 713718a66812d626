#include "tools/puzzletime/logic/level_script.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "tools/puzzletime/logic/pose_match.hpp"

namespace cubexr::puzzletime {
namespace {

// Builds the rows in time order; the pose and the grip persist between calls.
class ScriptBuilder {
 public:
  ScriptBuilder(const Eigen::Vector3d& p_W, const Eigen::Quaterniond& q_W, double grip_n)
      : p_W_(p_W), q_W_(q_W.normalized()), grip_n_(grip_n) {}

  void key(double t_s) {
    // Rows at the same instant would break the script's strictly increasing times: the later one
    // wins (it is the state from then on).
    if (!rows_.empty() && t_s <= rows_.back().t_s + 1e-9) rows_.pop_back();
    rows_.push_back({t_s, p_W_, q_W_, grip_n_});
  }
  // Holds the current state to t_s.
  void hold_until(double t_s) {
    if (rows_.empty() || t_s > rows_.back().t_s + 1e-9) key(t_s);
  }
  // Turns from the current attitude to q_W starting at t_s over duration_s, in steps of at most
  // max_step_deg (each the shortest rotation, so < 180 deg: unambiguous).
  void turn(double t_s, const Eigen::Quaterniond& q_W, double duration_s, double max_step_deg) {
    hold_until(t_s);
    const Eigen::Quaterniond from = q_W_;
    const Eigen::AngleAxisd delta(from.conjugate() * q_W.normalized());
    const double angle_deg = angle_between_deg(from, q_W);
    const int steps = std::max(1, static_cast<int>(std::ceil(angle_deg / max_step_deg - 1e-9)));
    // AngleAxis of the relative rotation may pick the long way (angle > 180): take the short one.
    double angle = delta.angle();
    Eigen::Vector3d axis = delta.axis();
    if (angle > std::numbers::pi) {
      angle = 2.0 * std::numbers::pi - angle;
      axis = -axis;
    }
    for (int k = 1; k <= steps; ++k) {
      const double f = static_cast<double>(k) / steps;
      q_W_ = (from * Eigen::Quaterniond(Eigen::AngleAxisd(f * angle, axis))).normalized();
      if (k == steps) q_W_ = q_W.normalized();
      key(t_s + f * duration_s);
    }
  }
  // A grip starting at t_s; returns when the force reaches press_n (the click).
  double grip(double t_s, const ScriptTiming& timing) {
    hold_until(t_s);
    const double rest = grip_n_;
    grip_n_ = timing.press_n;
    key(t_s + timing.press_rise_s);
    key(t_s + timing.press_rise_s + timing.press_hold_s);
    grip_n_ = rest;
    key(t_s + timing.press_rise_s + timing.press_hold_s + timing.press_release_s);
    return t_s + timing.press_rise_s;
  }
  const Eigen::Quaterniond& attitude() const { return q_W_; }
  double now() const { return rows_.empty() ? 0.0 : rows_.back().t_s; }
  std::vector<ScriptRow> take() { return std::move(rows_); }

 private:
  Eigen::Vector3d p_W_;
  Eigen::Quaterniond q_W_;
  double grip_n_;
  std::vector<ScriptRow> rows_;
};

}  // namespace

std::vector<ScriptRow> script_for_level(const Level& level, const Eigen::Quaterniond& q_neutral_W,
                                        const Eigen::Vector3d& p_W, const ScriptTiming& timing) {
  const ScriptTiming& s = timing;
  const bool non_negative = s.lead_in_s >= 0.0 && s.react_s >= 0.0 && s.min_turn_s > 0.0 &&
                            s.settle_s >= 0.0 && s.rest_n >= 0.0 && s.press_rise_s > 0.0 &&
                            s.press_hold_s >= 0.0 && s.press_release_s > 0.0 && s.tail_s >= 0.0 &&
                            s.game.placing_s >= 0.0;
  if (!non_negative || !(s.turn_rate_deg_s > 0.0) || !(s.max_step_deg > 0.0) ||
      !(s.max_step_deg < 180.0) || !(s.rest_n < s.press_n) || !(level.speed_tiles_s > 0.0)) {
    throw std::invalid_argument(
        "script_for_level: inconsistent timing (durations >= 0, ramps and turns > 0, "
        "0 < max_step_deg < 180, rest_n < press_n)");
  }
  const Eigen::Quaterniond q_neutral = q_neutral_W.normalized();
  ScriptBuilder b(p_W, q_neutral, s.rest_n);
  b.key(0.0);
  // The neutral grip: the level starts when the force reaches press_n.
  double clock = b.grip(std::max(s.lead_in_s, 1e-3), s);
  double x = 0.5;
  for (const Bridge& bridge : level.bridges) {
    // The character runs from x to the obstacle's edge: then the bridge becomes current.
    const double stop = bridge.tile - 0.5;
    const double due = clock + (stop - x) / level.speed_tiles_s;
    x = stop;
    const Eigen::Quaterniond q_target_W = (q_neutral * bridge.q_target).normalized();
    const double turn_start = std::max(due + s.react_s, b.now());
    const double turn_s =
        std::max(s.min_turn_s, angle_between_deg(b.attitude(), q_target_W) / s.turn_rate_deg_s);
    b.turn(turn_start, q_target_W, turn_s, s.max_step_deg);
    const double click = b.grip(turn_start + turn_s + s.settle_s, s);
    clock = click + s.game.placing_s;  // the tile settles, the character runs on
  }
  const double complete =
      clock + (static_cast<double>(level.tiles.size()) - 0.5 - x) / level.speed_tiles_s;
  b.hold_until(std::max(complete, b.now()) + s.tail_s);
  return b.take();
}

void write_script_csv(std::ostream& out, const std::vector<ScriptRow>& rows) {
  out << "t_s,x_m,y_m,z_m,qw,qx,qy,qz,grip_n\n";
  char buf[256];
  for (const ScriptRow& r : rows) {
    std::snprintf(buf, sizeof buf, "%.6f,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%.3f\n", r.t_s,
                  r.p_W.x(), r.p_W.y(), r.p_W.z(), r.q_W.w(), r.q_W.x(), r.q_W.y(), r.q_W.z(),
                  r.grip_n);
    out << buf;
  }
}

void save_script_csv(const std::string& path, const std::vector<ScriptRow>& rows) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot write the motion script");
  write_script_csv(out, rows);
  out.flush();
  if (!out) throw std::runtime_error(path + ": writing the motion script failed");
}

}  // namespace cubexr::puzzletime

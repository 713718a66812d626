// The grip force on each of the cube's force sensors over time (newtons, >= 0).
//
// Profiles: "none" (not held, 0 N), "constant" (a steady hold), "squeeze" (repeated grasp/release
// cycles), and a scripted one (GripProfile::scripted: the total grip force of a motion script,
// scripted_motion.hpp, spread evenly over the channels). A grasp closes the whole hand around the
// cube, so the three sensors share a cycle's timing; each gets its own random peak. Time is cut
// into slots of slot_s; slot k holds one cycle whose start, rise, hold and release times and peaks
// are drawn from a hash of (seed, k), so the force is a pure function of t (any order of queries,
// any thread) and C^1 (raised-cosine ramps).
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace cubexr::sim {

// The total grip force (all sensors together) at one instant of a script.
struct GripKey {
  double t_s = 0.0;
  double total_n = 0.0;
};

class GripProfile {
 public:
  enum class Kind { kNone, kConstant, kSqueeze, kScripted };

  struct Params {
    int channels = 3;
    double constant_force_n = 5.0;  // "constant": a relaxed one-hand hold
    // "squeeze": a deliberate squeeze of a hand-held object is ~2-15 N per contact.
    double peak_min_n = 2.0;
    double peak_max_n = 15.0;
    double slot_s = 4.0;  // one cycle per slot; the rest of the slot is released (0 N)
    double rise_min_s = 0.15;
    double rise_max_s = 0.5;
    double hold_min_s = 0.3;
    double hold_max_s = 1.5;
    double release_min_s = 0.15;
    double release_max_s = 0.5;
  };

  // Throws std::invalid_argument on inconsistent Params (a cycle longer than a slot, min > max),
  // and for kScripted (which needs its keys: use scripted()).
  GripProfile(Kind kind, const Params& params, uint64_t seed);
  // The total force of `keys` (strictly increasing finite times, finite forces >= 0; at least one)
  // shared evenly by the params.channels sensors. Between consecutive keys the force follows a
  // raised cosine (C^1: a press or release eases in and out, as a hand does); before the first
  // and after the last key it holds that key's force. Throws std::invalid_argument otherwise.
  static GripProfile scripted(std::vector<GripKey> keys, const Params& params);
  // By name ("none", "constant", "squeeze"); throws std::invalid_argument naming the bad name and
  // the valid ones.
  static GripProfile from_name(std::string_view name, const Params& params, uint64_t seed);
  static const std::vector<std::string_view>& names();

  // Force on sensor `channel` (0..channels-1, std::out_of_range otherwise) at t_s.
  double force_n(int channel, double t_s) const;

  Kind kind() const { return kind_; }
  const Params& params() const { return params_; }

 private:
  double scripted_total_n(double t_s) const;

  Kind kind_;
  Params params_;
  uint64_t seed_;
  std::vector<GripKey> keys_;  // kScripted only
};

}  // namespace cubexr::sim

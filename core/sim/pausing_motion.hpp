// A motion that comes to rest now and then: the cube moves for move_s, lies still for hold_s,
// moves again, and so on. What a real user does (puts the cube down from time to time), and what
// lets a tracker that starts late align its world with gravity, since it does so only during a
// rest (tracker.hpp). The inner motion runs on a warped time s(t) that repeats every
// period P = move_s + hold_s; with x = τ / ramp_s (τ the time into the period) and the
// smoothstep S(x) = 3x² - 2x³:
//   ramp up    τ in [0, ramp_s):                 s' = S(x),      s = k D + ramp_s (x³ - x⁴/2)
//   cruise     τ in [ramp_s, move_s - ramp_s]:   s' = 1
//   ramp down  τ in (move_s - ramp_s, move_s):   s' = S((move_s - τ) / ramp_s), the mirror image
//   hold       τ in [move_s, P):                 s' = 0,         s = (k + 1) D
// where k is the period's index and D = move_s - ramp_s the inner time one move segment covers,
// so the cube holds where the inner motion was and resumes from there. Velocity, acceleration
// and body rate go to zero and stay continuous (s' and s'' are continuous), as in
// eased_start_motion.hpp:
//   v = v(s) s',  a = a(s) s'² + v(s) s'',  w = w(s) s',  alpha = alpha(s) s'² + w(s) s''.
// The pattern starts at t = 0 with a ramp up (at rest at t = 0 exactly); put an EasedStartMotion
// around it for a longer rest at the start (simulated_cube.cpp does).
#pragma once

#include <memory>

#include "core/sim/motion.hpp"

namespace cubexr::sim {

class PausingMotion final : public Motion {
 public:
  struct Params {
    double move_s = 10.0;  // each move segment, ramps included; >= 2 ramp_s
    // Each rest; the tracker's rest detector needs 0.5 s, its alignment a few frames more.
    // 0: no pauses, at(t) is the inner motion at t.
    double hold_s = 2.5;
    double ramp_s = 1.0;  // each ease out of and into a rest: a hand's pace
  };

  // Throws std::invalid_argument for a null motion, move_s <= 0, hold_s < 0, ramp_s <= 0 or
  // 2 ramp_s > move_s, naming the bad parameter.
  PausingMotion(std::unique_ptr<Motion> inner, const Params& params);
  MotionState at(double t_s) const override;

  const Params& params() const { return params_; }
  double period_s() const { return params_.move_s + params_.hold_s; }
  // True if t_s lies in a hold (the closed window [k P + move_s, (k + 1) P]).
  bool in_hold(double t_s) const;

 private:
  std::unique_ptr<Motion> inner_;
  Params params_;
};

}  // namespace cubexr::sim

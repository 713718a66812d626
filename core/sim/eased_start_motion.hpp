// A motion that starts at rest: the cube lies still at the inner motion's start pose for
// hold_s, then eases into the inner motion over ramp_s. What a user does when a session starts
// (puts the cube down in view, then picks it up), and what the tracker needs to align its world
// with gravity (tracker.hpp). The inner motion runs on a warped time s(t):
//   s = 0 for t <= hold_s; s' = smoothstep((t - hold_s) / ramp_s) during the ramp; s' = 1 after,
// so that velocity and acceleration start from zero and stay continuous:
//   v = v(s) s',  a = a(s) s'² + v(s) s'',  w = w(s) s',  alpha = alpha(s) s'² + w(s) s''.
#pragma once

#include <memory>

#include "core/sim/motion.hpp"

namespace cubexr::sim {

class EasedStartMotion final : public Motion {
 public:
  struct Params {
    double hold_s = 1.5;  // the tracker's rest detector needs 0.5 s, its alignment a few frames
    double ramp_s = 1.0;
  };

  // Throws std::invalid_argument for a null motion, hold_s < 0 or ramp_s <= 0.
  EasedStartMotion(std::unique_ptr<Motion> inner, const Params& params);
  MotionState at(double t_s) const override;

 private:
  std::unique_ptr<Motion> inner_;
  Params params_;
};

}  // namespace cubexr::sim

// Pose matching: the cube's attitude relative to the neutral pose, its angle to a target, and
// whether it is inside the target's tolerance.
//
// The neutral pose is the attitude the player holds the cube in when the level starts ("as
// shown", then one grip: game.hpp). Every later attitude q (in any fixed reference frame: the
// tracker's W or the XR space, the same frame as the neutral) is taken relative to it, in the
// neutral body frame: q_rel = q_neutral^-1 * q, so a target "yaw +90" means "turned 90 deg about
// the cube's own up axis", wherever the camera is. The cube's faces are all different (each has
// its own marker), so there is no symmetry: the error is the full rotation angle between q_rel and
// the target, in [0, 180] deg.
#pragma once

#include <Eigen/Geometry>

namespace cubexr::puzzletime {

// q_neutral^-1 * q (both unit), normalised.
Eigen::Quaterniond relative_to_neutral(const Eigen::Quaterniond& q_neutral,
                                       const Eigen::Quaterniond& q);

// The angle of the rotation from a to b (unit quaternions; q and -q are the same attitude), in
// degrees, [0, 180].
double angle_between_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// Inside-the-tolerance with hysteresis, for one target at a time: a pose enters at error <=
// tolerance and leaves only beyond tolerance + hysteresis_deg, because squeezing the cube to grip
// it jolts it by a few degrees, and a player who was on target should not be thrown out by that.
class PoseMatcher {
 public:
  struct Params {
    double hysteresis_deg = 3.0;  // a firm squeeze of a hand-held cube turns it by ~1-3 deg
  };

  explicit PoseMatcher(const Params& params) : params_(params) {}
  PoseMatcher() : PoseMatcher(Params{}) {}

  // Forget the state (a new target, or the orientation was lost).
  void reset() { inside_ = false; }
  // The new state for a pose `error_deg` from a target of `tolerance_deg`.
  bool update(double error_deg, double tolerance_deg);
  bool inside() const { return inside_; }
  const Params& params() const { return params_; }

 private:
  Params params_;
  bool inside_ = false;
};

}  // namespace cubexr::puzzletime

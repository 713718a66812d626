// A hand gripping the cube, for the synthetic camera: the thumb, two to four fingers and the palm
// as capsules (capsule.hpp) fixed in the cube's body frame B, so they move with the cube. It is
// the hand that squeezes the force sensors: the same grip force (the sum over the FSRs,
// grip_profile.hpp) presses the pads flatter and wider, spreads the fingers and slides them
// further over the faces, so a squeeze covers more of the markers.
//
// The grip, in its own frame G (axes along the cube's): the palm under the -Gz face (not touching
// it until a firm squeeze), the thumb up the +Gx face from below, the fingers side by side up
// the -Gx face, their tips past its middle (a 5-6 cm cube held between thumb and fingers). The
// +Gz face and the two Gy faces stay free. grip_frame_B puts G where a user holds it: the palm
// down, the thumb to the camera's right, left, towards or away from it.
//
// A variant (a seed) draws finger widths (15-20 mm), the number of fingers on the face, the skin's
// albedo and jittered positions, so that nothing is tuned to one hand.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "core/sim/capsule.hpp"

namespace cubexr::sim {

// What the renderer draws: capsules in B and their skin.
struct HandShape {
  std::vector<Capsule> capsules_B;
  double skin_albedo = 0.4;   // linear, 0..1
  double skin_texture = 0.1;  // relative albedo variation of the skin's texture (creases, pores)
  uint64_t texture_seed = 1;
};

class HandModel {
 public:
  // Where the thumb is, seen from the camera, with the palm below the cube.
  enum class ThumbSide { kRight, kLeft, kTowardsCamera, kAwayFromCamera };

  struct Params {
    double finger_width_m = 0.017;  // finger diameter
    double thumb_width_m = 0.021;
    int fingers = 3;                // on the -Gx face, 1..4
    double jitter_m = 0.002;        // std of each finger's and the thumb's placement
    // The grip force (N, all sensors) at which the squeeze is half way (s = F / (F + half)).
    double force_half_n = 10.0;
    double skin_albedo = 0.4;
    double skin_texture = 0.1;
    ThumbSide thumb_side = ThumbSide::kRight;
    uint64_t seed = 1;  // the placement jitter and the skin's texture
  };

  // A hand drawn from `seed`: finger width uniform in 15-20 mm (the thumb 1.15-1.3 times that),
  // 2-4 fingers on the face, skin albedo 0.15-0.5, the thumb to the right or left (80 %), towards
  // or away from the camera (20 %: the fingers or the thumb over the face the camera sees first).
  static Params variant(uint64_t seed);

  // The cube's rotation group element nearest to putting G as a ThumbSide says, for the cube at
  // rotation R_C_B in the camera frame (camera: x right, y down, z forward): Gz up (-y_C), Gx
  // to the thumb's side. A signed permutation matrix (det +1).
  static Eigen::Matrix3d grip_frame_B(const Eigen::Matrix3d& R_C_B, ThumbSide side);

  // Throws std::invalid_argument naming the bad parameter (widths outside 5-40 mm, fingers
  // outside 1..4, a non-orthonormal R_B_G, edge_m <= 0).
  HandModel(const Params& params, double edge_m, const Eigen::Matrix3d& R_B_G);

  // The squeeze s in [0, 1) of a total grip force (negative counts as 0).
  double squeeze(double grip_force_n) const;
  // The hand at this total grip force.
  HandShape shape(double grip_force_n) const;

  const Params& params() const { return params_; }

 private:
  Params params_;
  double half_edge_m_;
  Eigen::Matrix3d R_B_G_;
  std::vector<Eigen::Vector3d> finger_jitter_G_;  // per finger; then the thumb's
};

std::string to_string(HandModel::ThumbSide side);

}  // namespace cubexr::sim

// The rotation axes a PuzzleTime target is built from, in the cube's own frame at the neutral pose.
//
// The player holds the cube "as shown" (upright, the way the start screen draws it) and grips once:
// that attitude is the neutral pose (pose_match.hpp), and every target is a rotation of the cube
// away from it, about the cube's body axes at neutral (B of CONVENTIONS.md):
//   yaw   about +z (up: turning the cube like a steering wheel lying flat),
//   pitch about +x (tipping its top towards or away from the player),
//   roll  about +y (tilting it sideways),
// applied in that order as intrinsic rotations: q_target = Rz(yaw) * Rx(pitch) * Ry(roll), each
// right-handed (a positive angle turns counter-clockwise seen from the axis' tip).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cubexr::puzzletime {

enum class Axis { kYaw, kPitch, kRoll };

// "yaw", "pitch", "roll".
std::string_view axis_name(Axis axis);
// By name; nullopt for anything else.
std::optional<Axis> axis_from_name(std::string_view name);
const std::vector<Axis>& all_axes();
// The body axis a rotation named `axis` turns about (unit vector in B).
Eigen::Vector3d body_axis(Axis axis);

// Rz(yaw) * Rx(pitch) * Ry(roll), angles in degrees.
Eigen::Quaterniond rotation_from_angles(double yaw_deg, double pitch_deg, double roll_deg);

}  // namespace cubexr::puzzletime

#include "tools/puzzletime/logic/rotation_axes.hpp"

#include <numbers>

namespace cubexr::puzzletime {

std::string_view axis_name(Axis axis) {
  switch (axis) {
    case Axis::kYaw:
      return "yaw";
    case Axis::kPitch:
      return "pitch";
    case Axis::kRoll:
      return "roll";
  }
  return "?";
}

std::optional<Axis> axis_from_name(std::string_view name) {
  for (Axis a : all_axes()) {
    if (axis_name(a) == name) return a;
  }
  return std::nullopt;
}

const std::vector<Axis>& all_axes() {
  static const std::vector<Axis> kAxes = {Axis::kYaw, Axis::kPitch, Axis::kRoll};
  return kAxes;
}

Eigen::Vector3d body_axis(Axis axis) {
  switch (axis) {
    case Axis::kYaw:
      return Eigen::Vector3d::UnitZ();
    case Axis::kPitch:
      return Eigen::Vector3d::UnitX();
    case Axis::kRoll:
      return Eigen::Vector3d::UnitY();
  }
  return Eigen::Vector3d::UnitZ();
}

Eigen::Quaterniond rotation_from_angles(double yaw_deg, double pitch_deg, double roll_deg) {
  constexpr double kRad = std::numbers::pi / 180.0;
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * kRad, body_axis(Axis::kYaw))) *
      Eigen::Quaterniond(Eigen::AngleAxisd(pitch_deg * kRad, body_axis(Axis::kPitch))) *
      Eigen::Quaterniond(Eigen::AngleAxisd(roll_deg * kRad, body_axis(Axis::kRoll)));
  return q.normalized();
}

}  // namespace cubexr::puzzletime

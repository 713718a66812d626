// Physical constants and unit factors shared by the libraries (SI inside, CONVENTIONS.md).
#pragma once

#include <numbers>

namespace cubexr::util {

inline constexpr double kStandardGravity = 9.80665;  // m/s² per g; also |g_W| of the simulation
inline constexpr double kDegToRad = std::numbers::pi / 180.0;

}  // namespace cubexr::util

// Angle constants of the tests (one definition, so that test files can share a unity build).
#pragma once

#include <numbers>

namespace cubexr::test {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDeg = kPi / 180.0;  // radians per degree

}  // namespace cubexr::test

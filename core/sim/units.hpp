// Unit constants of the simulator (SI inside, CONVENTIONS.md).
#pragma once

#include "core/util/units.hpp"

namespace cubexr::sim {

using util::kDegToRad;
using util::kStandardGravity;

}  // namespace cubexr::sim

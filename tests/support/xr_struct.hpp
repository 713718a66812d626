// A zeroed OpenXR structure with its type tag set: every input and output structure of the
// OpenXR API must carry its XrStructureType.
#pragma once

#include <openxr/openxr.h>

namespace cubexr::test {

template <typename T>
T xr_struct(XrStructureType type) {
  T value{};
  value.type = type;
  return value;
}

}  // namespace cubexr::test

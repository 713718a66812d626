// A zeroed OpenXR structure with its type tag set (brace-initialising only the tag trips
// -Wmissing-field-initializers).
#pragma once

#include <openxr/openxr.h>

namespace cubexr::tools::probe {

template <typename T>
T xr_struct(XrStructureType type, const void* next = nullptr) {
  T s{};
  s.type = type;
  s.next = const_cast<void*>(next);  // output structures have a non-const next
  return s;
}

}  // namespace cubexr::tools::probe

// Small OpenXR helpers for applications (the probe, the layer benchmark): a zeroed structure with
// its type tag set (brace-initialising only the tag trips -Wmissing-field-initializers), and a
// name copied into a fixed-size field.
#pragma once

#include <openxr/openxr.h>

#include <cstddef>
#include <cstring>

namespace cubexr::tools::probe {

template <typename T>
T xr_struct(XrStructureType type, const void* next = nullptr) {
  T s{};
  s.type = type;
  s.next = const_cast<void*>(next);  // output structures have a non-const next
  return s;
}

// Copies `src` into the field `dst` of `size` bytes, truncated and always terminated.
inline void copy_name(char* dst, std::size_t size, const char* src) {
  std::strncpy(dst, src, size - 1);
  dst[size - 1] = '\0';
}

}  // namespace cubexr::tools::probe

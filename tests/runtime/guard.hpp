// Helpers every entry point uses: no exception crosses the ABI, structure types are checked, and
// the specification's two-call idiom for arrays and strings.
#pragma once

#include <openxr/openxr.h>

#include <cstdint>
#include <cstring>
#include <new>
#include <string>
#include <vector>

namespace cubexr::test_runtime {

// Runs an entry point's body; a C++ exception becomes an XrResult, because it must never unwind
// into the loader or the application.
template <typename Body>
XrResult guarded(Body&& body) noexcept {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return XR_ERROR_OUT_OF_MEMORY;
  } catch (...) {
    return XR_ERROR_RUNTIME_FAILURE;
  }
}

// True when an input or output structure is present and carries the expected type tag.
template <typename T>
bool has_type(const T* s, XrStructureType expected) {
  return s != nullptr && s->type == expected;
}

// Walks a structure's next chain for a given type (unknown structures are skipped, as the
// specification requires).
template <typename Out, typename T>
Out* find_in_chain(T* s, XrStructureType type) {
  for (auto* p =
           static_cast<XrBaseOutStructure*>(const_cast<void*>(static_cast<const void*>(s->next)));
       p != nullptr; p = p->next) {
    if (p->type == type) return reinterpret_cast<Out*>(p);
  }
  return nullptr;
}

// Two-call idiom: capacity 0 asks for the count; a too small capacity is
// XR_ERROR_SIZE_INSUFFICIENT.
template <typename T>
XrResult write_array(const std::vector<T>& items, uint32_t capacity, uint32_t* count_out, T* out) {
  if (count_out == nullptr) return XR_ERROR_VALIDATION_FAILURE;
  *count_out = static_cast<uint32_t>(items.size());
  if (capacity == 0) return XR_SUCCESS;
  if (out == nullptr) return XR_ERROR_VALIDATION_FAILURE;
  if (capacity < items.size()) return XR_ERROR_SIZE_INSUFFICIENT;
  for (size_t i = 0; i < items.size(); ++i) out[i] = items[i];
  return XR_SUCCESS;
}

// The same for a string; the count includes the terminating null.
inline XrResult write_string(const std::string& text, uint32_t capacity, uint32_t* count_out,
                             char* out) {
  if (count_out == nullptr) return XR_ERROR_VALIDATION_FAILURE;
  const uint32_t needed = static_cast<uint32_t>(text.size() + 1);
  *count_out = needed;
  if (capacity == 0) return XR_SUCCESS;
  if (out == nullptr) return XR_ERROR_VALIDATION_FAILURE;
  if (capacity < needed) return XR_ERROR_SIZE_INSUFFICIENT;
  std::memcpy(out, text.c_str(), needed);
  return XR_SUCCESS;
}

// Copies into a fixed-size char array of an XR structure, always terminated.
template <size_t N>
void copy_name(char (&dst)[N], const std::string& src) {
  const size_t n = src.size() < N - 1 ? src.size() : N - 1;
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

}  // namespace cubexr::test_runtime

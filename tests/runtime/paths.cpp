// xrStringToPath and xrPathToString live here too: they are thin wrappers around the table.
#include "tests/runtime/paths.hpp"

#include <algorithm>
#include <cstring>

#include "tests/runtime/api.hpp"
#include "tests/runtime/guard.hpp"
#include "tests/runtime/handles.hpp"

namespace cubexr::test_runtime {

bool is_well_formed_name(std::string_view name) {
  if (name.empty()) return false;
  bool only_periods = true;
  for (const char c : name) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.';
    if (!ok) return false;
    if (c != '.') only_periods = false;
  }
  return !only_periods;
}

bool is_well_formed_path(std::string_view path) {
  if (path.size() < 2 || path.size() >= XR_MAX_PATH_LENGTH || path.front() != '/') return false;
  size_t start = 1;
  while (start <= path.size()) {
    const size_t slash = path.find('/', start);
    const size_t end = slash == std::string_view::npos ? path.size() : slash;
    if (!is_well_formed_name(path.substr(start, end - start)))
      return false;  // also rejects "//" and "/" at the end
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return true;
}

bool is_top_level_user_path(std::string_view path) {
  static constexpr std::string_view kPaths[] = {"/user/hand/left", "/user/hand/right", "/user/head",
                                                "/user/gamepad", "/user/treadmill"};
  return std::find(std::begin(kPaths), std::end(kPaths), path) != std::end(kPaths);
}

XrPath PathTable::intern(std::string_view path) {
  if (!is_well_formed_path(path)) return XR_NULL_PATH;
  const std::string key(path);
  const auto it = atoms_.find(key);
  if (it != atoms_.end()) return it->second;
  strings_.push_back(key);
  const XrPath atom = strings_.size();
  atoms_.emplace(key, atom);
  return atom;
}

XrPath PathTable::find(std::string_view path) const {
  const auto it = atoms_.find(std::string(path));
  return it == atoms_.end() ? XR_NULL_PATH : it->second;
}

const std::string* PathTable::lookup(XrPath path) const {
  if (path == XR_NULL_PATH || path > strings_.size()) return nullptr;
  return &strings_[path - 1];
}

XRAPI_ATTR XrResult XRAPI_CALL string_to_path(XrInstance instance, const char* pathString,
                                              XrPath* path) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    InstanceObj* inst = registry().instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (pathString == nullptr || path == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    const size_t length = ::strnlen(pathString, XR_MAX_PATH_LENGTH);
    if (length >= XR_MAX_PATH_LENGTH) return XR_ERROR_PATH_FORMAT_INVALID;
    const XrPath atom = inst->paths.intern(std::string_view(pathString, length));
    if (atom == XR_NULL_PATH) return XR_ERROR_PATH_FORMAT_INVALID;
    *path = atom;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL path_to_string(XrInstance instance, XrPath path,
                                              uint32_t bufferCapacityInput,
                                              uint32_t* bufferCountOutput, char* buffer) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    InstanceObj* inst = registry().instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (bufferCountOutput == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    const std::string* text = inst->paths.lookup(path);
    if (text == nullptr) return XR_ERROR_PATH_INVALID;
    return write_string(*text, bufferCapacityInput, bufferCountOutput, buffer);
  });
}

}  // namespace cubexr::test_runtime

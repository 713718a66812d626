#include "tools/probe/xr_error.hpp"

#include <openxr/openxr_reflection.h>

namespace cubexr::tools::probe {
namespace {

const char* reflected_name(XrResult result) {
  switch (result) {
#define CUBEXR_PROBE_RESULT_CASE(name, value) \
  case name:                                  \
    return #name;
    XR_LIST_ENUM_XrResult(CUBEXR_PROBE_RESULT_CASE)
#undef CUBEXR_PROBE_RESULT_CASE
        default : return nullptr;
  }
}

}  // namespace

std::string result_name(XrInstance instance, XrResult result) {
  if (instance != XR_NULL_HANDLE) {
    char buffer[XR_MAX_RESULT_STRING_SIZE] = {};
    if (XR_SUCCEEDED(xrResultToString(instance, result, buffer))) return buffer;
  }
  if (const char* name = reflected_name(result)) return name;
  return "XrResult(" + std::to_string(static_cast<int>(result)) + ")";
}

void check_xr(XrInstance instance, XrResult result, const char* call, int exit_code) {
  if (XR_SUCCEEDED(result)) return;
  throw ProbeError(std::string(call) + " failed: " + result_name(instance, result), exit_code);
}

}  // namespace cubexr::tools::probe

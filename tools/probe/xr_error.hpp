// OpenXR failures as exceptions inside the probe (never across an OpenXR call), each carrying the
// exit code it ends the probe with, and XrResult names for the messages.
#pragma once

#include <openxr/openxr.h>

#include <stdexcept>
#include <string>

namespace cubexr::tools::probe {

class ProbeError : public std::runtime_error {
 public:
  ProbeError(const std::string& what, int exit_code)
      : std::runtime_error(what), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

// The name of `result` ("XR_ERROR_RUNTIME_UNAVAILABLE"). Asks the runtime (xrResultToString)
// when there is an instance; the loader cannot answer without one, so then (or if the runtime
// fails) the name comes from the SDK's reflection table; an unknown code gives "XrResult(<n>)".
std::string result_name(XrInstance instance, XrResult result);

// Throws ProbeError("<call> failed: <name>", exit_code) when `result` is a failure.
void check_xr(XrInstance instance, XrResult result, const char* call, int exit_code);

}  // namespace cubexr::tools::probe

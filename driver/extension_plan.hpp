// Which extensions the layer enables on the instance it creates below the application: the
// application's own list, plus XR_KHR_convert_timespec_time when the runtime offers it and the
// application did not ask for it (the layer needs it to map XrTime to the host clock; the
// application never sees the difference: the layer hides the extension's functions from it).
//
// When the chain below does not say what it offers (a layer below that answers nothing without
// an instance), the layer adds the extension anyway and, if the instance is then refused,
// creates it again with the application's own list.
#pragma once

#include <openxr/openxr.h>

#include <optional>
#include <string>
#include <vector>

#include "driver/loader_interfaces.hpp"

namespace cubexr::driver {

struct ExtensionPlan {
  // The list to pass down (pointers to the application's strings and to static ones); only
  // meaningful when `added`.
  std::vector<const char*> names;
  bool app_enabled_time_extension = false;
  bool added_time_extension = false;
  // Added without knowing whether the runtime offers it (the chain below did not answer).
  bool speculative = false;
};

// The instance extensions the chain below offers (xrEnumerateInstanceExtensionProperties with no
// layer name, through the next xrGetInstanceProcAddr with a null instance). nullopt when the
// next layer does not answer that.
std::optional<std::vector<std::string>> offered_instance_extensions(
    PFN_xrGetInstanceProcAddr next_gipa);

// The application's enabled extensions as strings (an unreadable list is empty).
std::vector<std::string> app_extensions(const XrInstanceCreateInfo& info);

ExtensionPlan plan_extensions(const XrInstanceCreateInfo& info,
                              const std::optional<std::vector<std::string>>& offered);

}  // namespace cubexr::driver

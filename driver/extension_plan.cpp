#include "driver/extension_plan.hpp"

#include <algorithm>
#include <cstring>

#include "driver/layer_identity.hpp"

namespace cubexr::driver {

std::optional<std::vector<std::string>> offered_instance_extensions(
    PFN_xrGetInstanceProcAddr next_gipa) {
  if (next_gipa == nullptr) return std::nullopt;
  PFN_xrVoidFunction function = nullptr;
  if (XR_FAILED(next_gipa(XR_NULL_HANDLE, "xrEnumerateInstanceExtensionProperties", &function)) ||
      function == nullptr) {
    return std::nullopt;
  }
  const auto enumerate = reinterpret_cast<PFN_xrEnumerateInstanceExtensionProperties>(function);
  std::vector<std::string> out;
  uint32_t count = 0;
  if (XR_FAILED(enumerate(nullptr, 0, &count, nullptr))) return std::nullopt;
  if (count == 0) return out;
  XrExtensionProperties blank{};
  blank.type = XR_TYPE_EXTENSION_PROPERTIES;
  std::vector<XrExtensionProperties> properties(count, blank);
  if (XR_FAILED(enumerate(nullptr, count, &count, properties.data()))) return std::nullopt;
  properties.resize(std::min<size_t>(count, properties.size()));
  out.reserve(properties.size());
  for (const XrExtensionProperties& p : properties) {
    out.emplace_back(p.extensionName, strnlen(p.extensionName, XR_MAX_EXTENSION_NAME_SIZE));
  }
  return out;
}

std::vector<std::string> app_extensions(const XrInstanceCreateInfo& info) {
  std::vector<std::string> out;
  if (info.enabledExtensionCount == 0 || info.enabledExtensionNames == nullptr) return out;
  out.reserve(info.enabledExtensionCount);
  for (uint32_t i = 0; i < info.enabledExtensionCount; ++i) {
    if (info.enabledExtensionNames[i] != nullptr) out.emplace_back(info.enabledExtensionNames[i]);
  }
  return out;
}

ExtensionPlan plan_extensions(const XrInstanceCreateInfo& info,
                              const std::optional<std::vector<std::string>>& offered) {
  ExtensionPlan plan;
  const std::vector<std::string> requested = app_extensions(info);
  plan.app_enabled_time_extension =
      std::find(requested.begin(), requested.end(), kTimeExtension) != requested.end();
  const bool offered_time =
      !offered || std::find(offered->begin(), offered->end(), kTimeExtension) != offered->end();
  if (plan.app_enabled_time_extension || !offered_time) return plan;
  // An unreadable list (count without names) is the runtime's to reject, unchanged.
  if (info.enabledExtensionCount > 0 && info.enabledExtensionNames == nullptr) return plan;
  plan.names.assign(info.enabledExtensionNames,
                    info.enabledExtensionNames + info.enabledExtensionCount);
  plan.names.push_back(kTimeExtension);
  plan.added_time_extension = true;
  plan.speculative = !offered;
  return plan;
}

}  // namespace cubexr::driver

// Instance, system, view configurations, enum-to-string and XR_KHR_convert_timespec_time.
#include <openxr/openxr_reflection.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tests/runtime/api.hpp"
#include "tests/runtime/guard.hpp"
#include "tests/runtime/handles.hpp"
#include "tests/runtime/host_clock.hpp"

namespace cubexr::test_runtime {
namespace {

constexpr XrViewConfigurationType kViewConfiguration = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
constexpr uint32_t kViewSize = 1024;  // a recommended eye image size; nothing is ever rendered

std::vector<XrExtensionProperties> extensions() {
  std::vector<XrExtensionProperties> out(
      2, XrExtensionProperties{XR_TYPE_EXTENSION_PROPERTIES, nullptr, {}, 0});
  copy_name(out[0].extensionName, XR_MND_HEADLESS_EXTENSION_NAME);
  out[0].extensionVersion = XR_MND_headless_SPEC_VERSION;
  copy_name(out[1].extensionName, XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME);
  out[1].extensionVersion = XR_KHR_convert_timespec_time_SPEC_VERSION;
  return out;
}

bool is_view_configuration(XrViewConfigurationType t) {
  return t == XR_VIEW_CONFIGURATION_TYPE_PRIMARY_MONO ||
         t == XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO ||
         t == XR_VIEW_CONFIGURATION_TYPE_PRIMARY_QUAD_VARJO ||
         t == XR_VIEW_CONFIGURATION_TYPE_SECONDARY_MONO_FIRST_PERSON_OBSERVER_MSFT;
}

// Instance and system checks shared by the system-level queries.
XrResult check_system(XrInstance instance, XrSystemId system) {
  if (registry().instance(instance) == nullptr) return XR_ERROR_HANDLE_INVALID;
  if (system != kSystemId) return XR_ERROR_SYSTEM_INVALID;
  return XR_SUCCESS;
}

}  // namespace

XRAPI_ATTR XrResult XRAPI_CALL enumerate_instance_extension_properties(
    const char* layerName, uint32_t propertyCapacityInput, uint32_t* propertyCountOutput,
    XrExtensionProperties* properties) {
  return guarded([&]() -> XrResult {
    if (layerName != nullptr) return XR_ERROR_API_LAYER_NOT_PRESENT;  // a runtime has no layers
    if (propertyCountOutput == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    const auto ext = extensions();
    *propertyCountOutput = static_cast<uint32_t>(ext.size());
    if (propertyCapacityInput == 0) return XR_SUCCESS;
    if (properties == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    if (propertyCapacityInput < ext.size()) return XR_ERROR_SIZE_INSUFFICIENT;
    for (size_t i = 0; i < ext.size(); ++i) {
      if (properties[i].type != XR_TYPE_EXTENSION_PROPERTIES) return XR_ERROR_VALIDATION_FAILURE;
    }
    for (size_t i = 0; i < ext.size(); ++i) {
      std::memcpy(properties[i].extensionName, ext[i].extensionName, sizeof(ext[i].extensionName));
      properties[i].extensionVersion = ext[i].extensionVersion;
    }
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL create_instance(const XrInstanceCreateInfo* createInfo,
                                               XrInstance* instance) {
  return guarded([&]() -> XrResult {
    if (!has_type(createInfo, XR_TYPE_INSTANCE_CREATE_INFO) || instance == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (createInfo->createFlags != 0) return XR_ERROR_VALIDATION_FAILURE;
    const XrApplicationInfo& app = createInfo->applicationInfo;
    if (::strnlen(app.applicationName, XR_MAX_APPLICATION_NAME_SIZE) == 0)
      return XR_ERROR_NAME_INVALID;
    if (::strnlen(app.applicationName, XR_MAX_APPLICATION_NAME_SIZE) ==
            XR_MAX_APPLICATION_NAME_SIZE ||
        ::strnlen(app.engineName, XR_MAX_ENGINE_NAME_SIZE) == XR_MAX_ENGINE_NAME_SIZE) {
      return XR_ERROR_VALIDATION_FAILURE;  // not terminated
    }
    if (XR_VERSION_MAJOR(app.apiVersion) != 1 || XR_VERSION_MINOR(app.apiVersion) != 0) {
      return XR_ERROR_API_VERSION_UNSUPPORTED;
    }
    if (createInfo->enabledExtensionCount > 0 && createInfo->enabledExtensionNames == nullptr) {
      return XR_ERROR_VALIDATION_FAILURE;
    }
    bool headless = false;
    bool timespec = false;
    for (uint32_t i = 0; i < createInfo->enabledExtensionCount; ++i) {
      const char* name = createInfo->enabledExtensionNames[i];
      if (name == nullptr) return XR_ERROR_VALIDATION_FAILURE;
      if (std::strcmp(name, XR_MND_HEADLESS_EXTENSION_NAME) == 0) {
        headless = true;
      } else if (std::strcmp(name, XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME) == 0) {
        timespec = true;
      } else {
        return XR_ERROR_EXTENSION_NOT_PRESENT;
      }
    }
    // API layers are the loader's business: the runtime sees their names and ignores them.
    const Params params = params_from_environment();
    std::lock_guard lock(registry().mutex);
    InstanceObj& inst = registry().add_instance();
    inst.params = params;
    inst.headless_enabled = headless;
    inst.timespec_enabled = timespec;
    inst.created_ns = monotonic_ns();
    *instance = inst.handle;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL destroy_instance(XrInstance instance) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().instance(instance) == nullptr) return XR_ERROR_HANDLE_INVALID;
    registry().destroy_instance(instance);
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL get_instance_properties(XrInstance instance,
                                                       XrInstanceProperties* instanceProperties) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().instance(instance) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(instanceProperties, XR_TYPE_INSTANCE_PROPERTIES))
      return XR_ERROR_VALIDATION_FAILURE;
    instanceProperties->runtimeVersion = XR_MAKE_VERSION(0, 1, 0);
    copy_name(instanceProperties->runtimeName, "cubexr headless test runtime");
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL result_to_string(XrInstance instance, XrResult value,
                                                char buffer[XR_MAX_RESULT_STRING_SIZE]) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().instance(instance) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (buffer == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    const char* name = nullptr;
    switch (value) {
#define CUBEXR_RESULT_CASE(n, v) \
  case n:                        \
    name = #n;                   \
    break;
      XR_LIST_ENUM_XrResult(CUBEXR_RESULT_CASE)
#undef CUBEXR_RESULT_CASE
    }
    if (name != nullptr) {
      std::snprintf(buffer, XR_MAX_RESULT_STRING_SIZE, "%s", name);
    } else {
      std::snprintf(buffer, XR_MAX_RESULT_STRING_SIZE, "XR_UNKNOWN_%s_%d",
                    XR_SUCCEEDED(value) ? "SUCCESS" : "FAILURE", static_cast<int>(value));
    }
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL structure_type_to_string(XrInstance instance, XrStructureType value,
                                                        char buffer[XR_MAX_STRUCTURE_NAME_SIZE]) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().instance(instance) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (buffer == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    const char* name = nullptr;
    switch (value) {
#define CUBEXR_TYPE_CASE(n, v) \
  case n:                      \
    name = #n;                 \
    break;
      XR_LIST_ENUM_XrStructureType(CUBEXR_TYPE_CASE)
#undef CUBEXR_TYPE_CASE
    }
    if (name != nullptr) {
      std::snprintf(buffer, XR_MAX_STRUCTURE_NAME_SIZE, "%s", name);
    } else {
      std::snprintf(buffer, XR_MAX_STRUCTURE_NAME_SIZE, "XR_UNKNOWN_STRUCTURE_TYPE_%d",
                    static_cast<int>(value));
    }
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL get_system(XrInstance instance, const XrSystemGetInfo* getInfo,
                                          XrSystemId* systemId) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().instance(instance) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(getInfo, XR_TYPE_SYSTEM_GET_INFO) || systemId == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (getInfo->formFactor == XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY) {
      *systemId = kSystemId;
      return XR_SUCCESS;
    }
    if (getInfo->formFactor == XR_FORM_FACTOR_HANDHELD_DISPLAY)
      return XR_ERROR_FORM_FACTOR_UNSUPPORTED;
    return XR_ERROR_VALIDATION_FAILURE;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL get_system_properties(XrInstance instance, XrSystemId systemId,
                                                     XrSystemProperties* properties) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (const XrResult r = check_system(instance, systemId); r != XR_SUCCESS) return r;
    if (!has_type(properties, XR_TYPE_SYSTEM_PROPERTIES)) return XR_ERROR_VALIDATION_FAILURE;
    properties->systemId = kSystemId;
    properties->vendorId = 0xC0BE;
    copy_name(properties->systemName, "cubexr headless test system");
    properties->graphicsProperties.maxSwapchainImageWidth = kViewSize;
    properties->graphicsProperties.maxSwapchainImageHeight = kViewSize;
    properties->graphicsProperties.maxLayerCount = XR_MIN_COMPOSITION_LAYERS_SUPPORTED;
    properties->trackingProperties.orientationTracking = XR_TRUE;
    properties->trackingProperties.positionTracking = XR_TRUE;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL enumerate_environment_blend_modes(
    XrInstance instance, XrSystemId systemId, XrViewConfigurationType viewConfigurationType,
    uint32_t environmentBlendModeCapacityInput, uint32_t* environmentBlendModeCountOutput,
    XrEnvironmentBlendMode* environmentBlendModes) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (const XrResult r = check_system(instance, systemId); r != XR_SUCCESS) return r;
    if (!is_view_configuration(viewConfigurationType)) return XR_ERROR_VALIDATION_FAILURE;
    if (viewConfigurationType != kViewConfiguration)
      return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    return write_array(std::vector<XrEnvironmentBlendMode>{XR_ENVIRONMENT_BLEND_MODE_OPAQUE},
                       environmentBlendModeCapacityInput, environmentBlendModeCountOutput,
                       environmentBlendModes);
  });
}

XRAPI_ATTR XrResult XRAPI_CALL enumerate_view_configurations(
    XrInstance instance, XrSystemId systemId, uint32_t viewConfigurationTypeCapacityInput,
    uint32_t* viewConfigurationTypeCountOutput, XrViewConfigurationType* viewConfigurationTypes) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (const XrResult r = check_system(instance, systemId); r != XR_SUCCESS) return r;
    return write_array(std::vector<XrViewConfigurationType>{kViewConfiguration},
                       viewConfigurationTypeCapacityInput, viewConfigurationTypeCountOutput,
                       viewConfigurationTypes);
  });
}

XRAPI_ATTR XrResult XRAPI_CALL get_view_configuration_properties(
    XrInstance instance, XrSystemId systemId, XrViewConfigurationType viewConfigurationType,
    XrViewConfigurationProperties* configurationProperties) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (const XrResult r = check_system(instance, systemId); r != XR_SUCCESS) return r;
    if (!has_type(configurationProperties, XR_TYPE_VIEW_CONFIGURATION_PROPERTIES))
      return XR_ERROR_VALIDATION_FAILURE;
    if (!is_view_configuration(viewConfigurationType)) return XR_ERROR_VALIDATION_FAILURE;
    if (viewConfigurationType != kViewConfiguration)
      return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    configurationProperties->viewConfigurationType = kViewConfiguration;
    configurationProperties->fovMutable = XR_FALSE;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL enumerate_view_configuration_views(
    XrInstance instance, XrSystemId systemId, XrViewConfigurationType viewConfigurationType,
    uint32_t viewCapacityInput, uint32_t* viewCountOutput, XrViewConfigurationView* views) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (const XrResult r = check_system(instance, systemId); r != XR_SUCCESS) return r;
    if (!is_view_configuration(viewConfigurationType)) return XR_ERROR_VALIDATION_FAILURE;
    if (viewConfigurationType != kViewConfiguration)
      return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    if (viewCountOutput == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    *viewCountOutput = 2;
    if (viewCapacityInput == 0) return XR_SUCCESS;
    if (views == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    if (viewCapacityInput < 2) return XR_ERROR_SIZE_INSUFFICIENT;
    for (uint32_t i = 0; i < 2; ++i) {
      if (views[i].type != XR_TYPE_VIEW_CONFIGURATION_VIEW) return XR_ERROR_VALIDATION_FAILURE;
    }
    for (uint32_t i = 0; i < 2; ++i) {
      views[i].recommendedImageRectWidth = kViewSize;
      views[i].maxImageRectWidth = kViewSize;
      views[i].recommendedImageRectHeight = kViewSize;
      views[i].maxImageRectHeight = kViewSize;
      views[i].recommendedSwapchainSampleCount = 1;
      views[i].maxSwapchainSampleCount = 1;
    }
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL convert_timespec_time_to_time(XrInstance instance,
                                                             const struct timespec* timespecTime,
                                                             XrTime* time) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const InstanceObj* inst = registry().instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!inst->timespec_enabled) return XR_ERROR_FUNCTION_UNSUPPORTED;
    if (timespecTime == nullptr || time == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    if (timespecTime->tv_nsec < 0 || timespecTime->tv_nsec >= 1'000'000'000)
      return XR_ERROR_TIME_INVALID;
    const XrTime t = to_xr_time(*timespecTime, inst->params.time_offset_ns);
    if (t <= 0) return XR_ERROR_TIME_INVALID;
    *time = t;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL convert_time_to_timespec_time(XrInstance instance, XrTime time,
                                                             struct timespec* timespecTime) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    const InstanceObj* inst = registry().instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!inst->timespec_enabled) return XR_ERROR_FUNCTION_UNSUPPORTED;
    if (timespecTime == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    if (time <= 0) return XR_ERROR_TIME_INVALID;
    *timespecTime = to_timespec(time, inst->params.time_offset_ns);
    return XR_SUCCESS;
  });
}

}  // namespace cubexr::test_runtime

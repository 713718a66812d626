// The library's only exported symbol, xrNegotiateLoaderRuntimeInterface, and the
// xrGetInstanceProcAddr it hands to the loader: a table from every entry point the runtime
// implements to its function.
#include <cstring>
#include <string_view>

#include "tests/runtime/api.hpp"
#include "tests/runtime/guard.hpp"
#include "tests/runtime/handles.hpp"
#include "driver/loader_interfaces.hpp"

namespace cubexr::test_runtime {
namespace {

enum class Needs { kNothing, kTimespecExtension };

struct ProcEntry {
  std::string_view name;
  PFN_xrVoidFunction function;
  Needs needs;
  bool without_instance;  // may be asked for with XR_NULL_HANDLE
};

template <typename F>
PFN_xrVoidFunction fn(F f) {
  return reinterpret_cast<PFN_xrVoidFunction>(f);
}

XRAPI_ATTR XrResult XRAPI_CALL get_instance_proc_addr(XrInstance instance, const char* name,
                                                      PFN_xrVoidFunction* function);

const ProcEntry kProcs[] = {
    {"xrGetInstanceProcAddr", fn(&get_instance_proc_addr), Needs::kNothing, false},
    {"xrEnumerateInstanceExtensionProperties", fn(&enumerate_instance_extension_properties),
     Needs::kNothing, true},
    {"xrCreateInstance", fn(&create_instance), Needs::kNothing, true},
    {"xrDestroyInstance", fn(&destroy_instance), Needs::kNothing, false},
    {"xrGetInstanceProperties", fn(&get_instance_properties), Needs::kNothing, false},
    {"xrPollEvent", fn(&poll_event), Needs::kNothing, false},
    {"xrResultToString", fn(&result_to_string), Needs::kNothing, false},
    {"xrStructureTypeToString", fn(&structure_type_to_string), Needs::kNothing, false},
    {"xrGetSystem", fn(&get_system), Needs::kNothing, false},
    {"xrGetSystemProperties", fn(&get_system_properties), Needs::kNothing, false},
    {"xrEnumerateEnvironmentBlendModes", fn(&enumerate_environment_blend_modes), Needs::kNothing,
     false},
    {"xrCreateSession", fn(&create_session), Needs::kNothing, false},
    {"xrDestroySession", fn(&destroy_session), Needs::kNothing, false},
    {"xrEnumerateReferenceSpaces", fn(&enumerate_reference_spaces), Needs::kNothing, false},
    {"xrCreateReferenceSpace", fn(&create_reference_space), Needs::kNothing, false},
    {"xrGetReferenceSpaceBoundsRect", fn(&get_reference_space_bounds_rect), Needs::kNothing, false},
    {"xrCreateActionSpace", fn(&create_action_space), Needs::kNothing, false},
    {"xrLocateSpace", fn(&locate_space), Needs::kNothing, false},
    {"xrDestroySpace", fn(&destroy_space), Needs::kNothing, false},
    {"xrEnumerateViewConfigurations", fn(&enumerate_view_configurations), Needs::kNothing, false},
    {"xrGetViewConfigurationProperties", fn(&get_view_configuration_properties), Needs::kNothing,
     false},
    {"xrEnumerateViewConfigurationViews", fn(&enumerate_view_configuration_views), Needs::kNothing,
     false},
    {"xrEnumerateSwapchainFormats", fn(&enumerate_swapchain_formats), Needs::kNothing, false},
    {"xrCreateSwapchain", fn(&create_swapchain), Needs::kNothing, false},
    {"xrDestroySwapchain", fn(&destroy_swapchain), Needs::kNothing, false},
    {"xrEnumerateSwapchainImages", fn(&enumerate_swapchain_images), Needs::kNothing, false},
    {"xrAcquireSwapchainImage", fn(&acquire_swapchain_image), Needs::kNothing, false},
    {"xrWaitSwapchainImage", fn(&wait_swapchain_image), Needs::kNothing, false},
    {"xrReleaseSwapchainImage", fn(&release_swapchain_image), Needs::kNothing, false},
    {"xrBeginSession", fn(&begin_session), Needs::kNothing, false},
    {"xrEndSession", fn(&end_session), Needs::kNothing, false},
    {"xrRequestExitSession", fn(&request_exit_session), Needs::kNothing, false},
    {"xrWaitFrame", fn(&wait_frame), Needs::kNothing, false},
    {"xrBeginFrame", fn(&begin_frame), Needs::kNothing, false},
    {"xrEndFrame", fn(&end_frame), Needs::kNothing, false},
    {"xrLocateViews", fn(&locate_views), Needs::kNothing, false},
    {"xrStringToPath", fn(&string_to_path), Needs::kNothing, false},
    {"xrPathToString", fn(&path_to_string), Needs::kNothing, false},
    {"xrCreateActionSet", fn(&create_action_set), Needs::kNothing, false},
    {"xrDestroyActionSet", fn(&destroy_action_set), Needs::kNothing, false},
    {"xrCreateAction", fn(&create_action), Needs::kNothing, false},
    {"xrDestroyAction", fn(&destroy_action), Needs::kNothing, false},
    {"xrSuggestInteractionProfileBindings", fn(&suggest_interaction_profile_bindings),
     Needs::kNothing, false},
    {"xrAttachSessionActionSets", fn(&attach_session_action_sets), Needs::kNothing, false},
    {"xrGetCurrentInteractionProfile", fn(&get_current_interaction_profile), Needs::kNothing,
     false},
    {"xrGetActionStateBoolean", fn(&get_action_state_boolean), Needs::kNothing, false},
    {"xrGetActionStateFloat", fn(&get_action_state_float), Needs::kNothing, false},
    {"xrGetActionStateVector2f", fn(&get_action_state_vector2f), Needs::kNothing, false},
    {"xrGetActionStatePose", fn(&get_action_state_pose), Needs::kNothing, false},
    {"xrSyncActions", fn(&sync_actions), Needs::kNothing, false},
    {"xrEnumerateBoundSourcesForAction", fn(&enumerate_bound_sources_for_action), Needs::kNothing,
     false},
    {"xrGetInputSourceLocalizedName", fn(&get_input_source_localized_name), Needs::kNothing, false},
    {"xrApplyHapticFeedback", fn(&apply_haptic_feedback), Needs::kNothing, false},
    {"xrStopHapticFeedback", fn(&stop_haptic_feedback), Needs::kNothing, false},
    {"xrConvertTimespecTimeToTimeKHR", fn(&convert_timespec_time_to_time),
     Needs::kTimespecExtension, false},
    {"xrConvertTimeToTimespecTimeKHR", fn(&convert_time_to_timespec_time),
     Needs::kTimespecExtension, false},
};

XRAPI_ATTR XrResult XRAPI_CALL get_instance_proc_addr(XrInstance instance, const char* name,
                                                      PFN_xrVoidFunction* function) {
  return guarded([&]() -> XrResult {
    if (function == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    *function = nullptr;
    if (name == nullptr) return XR_ERROR_VALIDATION_FAILURE;
    const std::string_view wanted(name);
    const ProcEntry* entry = nullptr;
    for (const ProcEntry& e : kProcs) {
      if (e.name == wanted) {
        entry = &e;
        break;
      }
    }
    if (instance == XR_NULL_HANDLE) {
      // Only the pre-instance functions may be asked for without an instance.
      if (entry != nullptr && entry->without_instance) {
        *function = entry->function;
        return XR_SUCCESS;
      }
      return entry == nullptr ? XR_ERROR_FUNCTION_UNSUPPORTED : XR_ERROR_HANDLE_INVALID;
    }
    std::lock_guard lock(registry().mutex);
    const InstanceObj* inst = registry().instance(instance);
    if (inst == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (entry == nullptr) return XR_ERROR_FUNCTION_UNSUPPORTED;
    // An extension's functions exist only on instances that enabled it.
    if (entry->needs == Needs::kTimespecExtension && !inst->timespec_enabled)
      return XR_ERROR_FUNCTION_UNSUPPORTED;
    *function = entry->function;
    return XR_SUCCESS;
  });
}

// The loader/runtime interface version and the API version range this runtime speaks.
constexpr uint32_t kInterfaceVersion = 1;
constexpr XrVersion kApiVersion = XR_CURRENT_API_VERSION;  // 1.0.x

bool api_major_minor_in(XrVersion v, XrVersion lo, XrVersion hi) {
  const auto key = [](XrVersion x) {
    return (x >> 32);  // major.minor, patch ignored
  };
  return key(lo) <= key(v) && key(v) <= key(hi);
}

}  // namespace
}  // namespace cubexr::test_runtime

extern "C" __attribute__((visibility("default"))) XRAPI_ATTR XrResult XRAPI_CALL
xrNegotiateLoaderRuntimeInterface(const XrNegotiateLoaderInfo* loaderInfo,
                                  XrNegotiateRuntimeRequest* runtimeRequest) {
  using namespace cubexr::test_runtime;
  if (loaderInfo == nullptr || runtimeRequest == nullptr) return XR_ERROR_INITIALIZATION_FAILED;
  if (loaderInfo->structType != XR_LOADER_INTERFACE_STRUCT_LOADER_INFO ||
      loaderInfo->structVersion != XR_LOADER_INFO_STRUCT_VERSION ||
      loaderInfo->structSize != sizeof(XrNegotiateLoaderInfo)) {
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  if (runtimeRequest->structType != XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST ||
      runtimeRequest->structVersion != XR_RUNTIME_INFO_STRUCT_VERSION ||
      runtimeRequest->structSize != sizeof(XrNegotiateRuntimeRequest)) {
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  if (loaderInfo->minInterfaceVersion > kInterfaceVersion ||
      loaderInfo->maxInterfaceVersion < kInterfaceVersion ||
      !api_major_minor_in(kApiVersion, loaderInfo->minApiVersion, loaderInfo->maxApiVersion)) {
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  runtimeRequest->runtimeInterfaceVersion = kInterfaceVersion;
  runtimeRequest->runtimeApiVersion = kApiVersion;
  runtimeRequest->getInstanceProcAddr = &get_instance_proc_addr;
  return XR_SUCCESS;
}

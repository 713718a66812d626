// The layer's boundary with the Khronos loader: negotiation (the one exported symbol), instance
// creation through the chain, and xrGetInstanceProcAddr. Everything else in the library is
// hidden (-fvisibility=hidden and a version script): in particular the layer does not export
// xrGetInstanceProcAddr, which would interpose the loader's own in an application linked
// against it.
#include <atomic>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "driver/cube_layer.hpp"
#include "driver/dispatch.hpp"
#include "driver/extension_plan.hpp"
#include "driver/guard.hpp"
#include "driver/hooks_factory.hpp"
#include "driver/intercepts.hpp"
#include "driver/layer_activation.hpp"
#include "driver/layer_identity.hpp"
#include "driver/layer_log.hpp"
#include "driver/loader_interfaces.hpp"

namespace cubexr::driver {

namespace {

// The next xrGetInstanceProcAddr of the last instance created through the layer. Used for an
// instance the layer could not record (out of memory while recording it): the layer then
// forwards every look-up for it, which is pass-through. The chain below is the same for every
// instance of a process.
std::atomic<PFN_xrGetInstanceProcAddr> g_fallback_next_gipa{nullptr};

XrResult XRAPI_CALL layer_get_instance_proc_addr(XrInstance instance, const char* name,
                                                 PFN_xrVoidFunction* function) noexcept;

bool is_time_extension_function(const char* name) {
  return std::strcmp(name, "xrConvertTimespecTimeToTimeKHR") == 0 ||
         std::strcmp(name, "xrConvertTimeToTimespecTimeKHR") == 0;
}

XrResult XRAPI_CALL layer_get_instance_proc_addr(XrInstance instance, const char* name,
                                                 PFN_xrVoidFunction* function) noexcept {
  if (function == nullptr || name == nullptr) return XR_ERROR_VALIDATION_FAILURE;
  *function = nullptr;
  if (std::strcmp(name, "xrGetInstanceProcAddr") == 0) {
    *function = reinterpret_cast<PFN_xrVoidFunction>(&layer_get_instance_proc_addr);
    return XR_SUCCESS;
  }
  InstanceRecord* record = Registry::get().instance(instance);
  if (record == nullptr) {
    // Not an instance the layer knows: the global functions are the loader's, and an instance
    // the layer failed to record is passed through.
    PFN_xrGetInstanceProcAddr fallback = g_fallback_next_gipa.load(std::memory_order_acquire);
    if (instance != XR_NULL_HANDLE && fallback != nullptr) {
      return fallback(instance, name, function);
    }
    return XR_ERROR_HANDLE_INVALID;
  }
  // The layer enabled the time extension for itself: the application, which did not, must get
  // what the runtime would have answered without it.
  if (record->timespec_added_by_layer && is_time_extension_function(name)) {
    return XR_ERROR_FUNCTION_UNSUPPORTED;
  }
  if (PFN_xrVoidFunction own = find_intercept(name, record->next)) {
    *function = own;
    return XR_SUCCESS;
  }
  return record->next.xrGetInstanceProcAddr(instance, name, function);
}

bool valid_next_info(const XrApiLayerNextInfo* next) {
  return next != nullptr && next->structType == XR_LOADER_INTERFACE_STRUCT_API_LAYER_NEXT_INFO &&
         next->structVersion >= XR_API_LAYER_NEXT_INFO_STRUCT_VERSION &&
         next->structSize >= sizeof(XrApiLayerNextInfo) &&
         next->nextGetInstanceProcAddr != nullptr && next->nextCreateApiLayerInstance != nullptr;
}

// Records the new instance: dispatch table, behaviour object, registry. False (logged) when it
// could not: the instance then runs without the layer.
bool record_instance(XrInstance instance, const XrInstanceCreateInfo& info,
                     PFN_xrGetInstanceProcAddr next_gipa, const ExtensionPlan& plan) {
  return guarded("xrCreateApiLayerInstance (record)", [&] {
    auto record = std::make_unique<InstanceRecord>();
    record->instance = instance;
    record->app_extensions = app_extensions(info);
    record->timespec_added_by_layer = plan.added_time_extension;
    record->timespec_enabled_below = plan.added_time_extension || plan.app_enabled_time_extension;
    if (XR_FAILED(fill_dispatch_table(next_gipa, instance, record->timespec_enabled_below,
                                      record->next))) {
      throw std::runtime_error("the next layer lacks xrDestroyInstance");
    }
    // The behaviour plugs in here through LayerHooks: the cube's with a readable
    // configuration, pass-through otherwise (hooks_factory.hpp).
    HooksChoice choice = make_layer_hooks(resolve_activation());
    InstanceRecord& raw = *record;
    record->layer = std::make_unique<CubeLayer>(raw, Registry::get(), std::move(choice.hooks));
    Registry::get().add_instance(std::move(record));
    spdlog::logger& log = layer_log();
    log.info("instance {}: {} (time conversion {})", static_cast<const void*>(instance),
             choice.description,
             raw.timespec_enabled_below
                 ? (raw.timespec_added_by_layer
                        ? (plan.speculative ? "enabled by the layer, unasked runtime"
                                            : "enabled by the layer")
                        : "enabled by the app")
                 : "unavailable");
  });
}

XrResult XRAPI_CALL layer_create_api_layer_instance(const XrInstanceCreateInfo* info,
                                                    const XrApiLayerCreateInfo* layer_info,
                                                    XrInstance* instance) noexcept {
  if (layer_info == nullptr ||
      layer_info->structType != XR_LOADER_INTERFACE_STRUCT_API_LAYER_CREATE_INFO ||
      !valid_next_info(layer_info->nextInfo)) {
    // Without a next link there is nothing to pass through to.
    guarded("xrCreateApiLayerInstance", [] {
      layer_log().error("xrCreateApiLayerInstance: the loader's create info is malformed");
    });
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  const XrApiLayerNextInfo& next = *layer_info->nextInfo;
  if (std::strncmp(next.layerName, kLayerName, XR_MAX_API_LAYER_NAME_SIZE) != 0) {
    guarded("xrCreateApiLayerInstance", [&] {
      layer_log().warn(
          "the loader's next info is meant for '{}', not for {}",
          std::string(next.layerName, strnlen(next.layerName, XR_MAX_API_LAYER_NAME_SIZE)),
          kLayerName);
    });
  }
  // The create info for the rest of the chain: ours, advanced by one link.
  XrApiLayerCreateInfo down = *layer_info;
  down.nextInfo = next.next;

  // The layer's change to what goes down; any failure of its own keeps the application's info.
  ExtensionPlan plan;
  XrInstanceCreateInfo modified{};
  const bool readable = info != nullptr && info->type == XR_TYPE_INSTANCE_CREATE_INFO;
  if (readable) {
    guarded("xrCreateApiLayerInstance (extensions)", [&] {
      // Ask the end of the chain (the loader's terminator, in front of the runtime): what the
      // runtime offers is what matters, and layers in between may not answer (or complain about)
      // a look-up without an instance.
      const XrApiLayerNextInfo* last = &next;
      for (int depth = 0; last->next != nullptr && valid_next_info(last->next) && depth < 64;
           ++depth) {
        last = last->next;
      }
      plan = plan_extensions(*info, offered_instance_extensions(last->nextGetInstanceProcAddr));
    });
  }
  if (plan.added_time_extension) {
    modified = *info;
    modified.enabledExtensionCount = static_cast<uint32_t>(plan.names.size());
    modified.enabledExtensionNames = plan.names.data();
  }
  XrResult result = next.nextCreateApiLayerInstance(plan.added_time_extension ? &modified : info,
                                                    &down, instance);
  if (XR_FAILED(result) && plan.added_time_extension) {
    // The runtime refused the instance with the layer's addition: give it the application's own.
    guarded("xrCreateApiLayerInstance", [&] {
      layer_log().log(plan.speculative ? spdlog::level::info : spdlog::level::warn,
                      "instance creation with {} failed ({}); retrying without it", kTimeExtension,
                      static_cast<int>(result));
    });
    plan = ExtensionPlan{};
    result = next.nextCreateApiLayerInstance(info, &down, instance);
  }
  if (XR_FAILED(result) || info == nullptr) return result;

  g_fallback_next_gipa.store(next.nextGetInstanceProcAddr, std::memory_order_release);
  record_instance(*instance, *info, next.nextGetInstanceProcAddr, plan);
  return result;
}

bool api_version_in_range(XrVersion min_version, XrVersion max_version) {
  // Patch is ignored: compare major.minor.
  const auto major_minor = [](XrVersion v) { return v >> 32; };
  return major_minor(min_version) <= major_minor(kLayerApiVersion) &&
         major_minor(kLayerApiVersion) <= major_minor(max_version);
}

}  // namespace

}  // namespace cubexr::driver

extern "C" __attribute__((visibility("default"))) XrResult XRAPI_CALL
xrNegotiateLoaderApiLayerInterface(const XrNegotiateLoaderInfo* loader_info, const char* layer_name,
                                   XrNegotiateApiLayerRequest* request) {
  using namespace cubexr::driver;
  if (loader_info == nullptr || request == nullptr ||
      loader_info->structType != XR_LOADER_INTERFACE_STRUCT_LOADER_INFO ||
      loader_info->structVersion != XR_LOADER_INFO_STRUCT_VERSION ||
      loader_info->structSize != sizeof(XrNegotiateLoaderInfo) ||
      request->structType != XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST ||
      request->structVersion != XR_API_LAYER_INFO_STRUCT_VERSION ||
      request->structSize != sizeof(XrNegotiateApiLayerRequest)) {
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  if (layer_name != nullptr && std::strcmp(layer_name, kLayerName) != 0) {
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  if (loader_info->minInterfaceVersion > XR_CURRENT_LOADER_API_LAYER_VERSION ||
      loader_info->maxInterfaceVersion < XR_CURRENT_LOADER_API_LAYER_VERSION ||
      !api_version_in_range(loader_info->minApiVersion, loader_info->maxApiVersion)) {
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  request->layerInterfaceVersion = XR_CURRENT_LOADER_API_LAYER_VERSION;
  request->layerApiVersion = kLayerApiVersion;
  request->getInstanceProcAddr = &layer_get_instance_proc_addr;
  request->createApiLayerInstance = &layer_create_api_layer_instance;
  return XR_SUCCESS;
}

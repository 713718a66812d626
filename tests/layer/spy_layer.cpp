// XR_APILAYER_CUBEXR_test_spy: a test-only explicit API layer that sits below the cubexr layer
// and records what reaches the runtime through it: the extensions of the instance created below
// the cubexr layer, and how many calls of a few functions went down. The test reads them back
// through two exported C functions (dlopen with RTLD_NOLOAD on the loaded library).
//
// One instance at a time (the tests create them one after the other).
#include <openxr/openxr.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <string>

#include "driver/loader_interfaces.hpp"

namespace {

constexpr const char* kSpyName = "XR_APILAYER_CUBEXR_test_spy";

std::mutex g_mutex;
std::string g_extensions;  // comma-separated, as the spy received them
PFN_xrGetInstanceProcAddr g_next_gipa = nullptr;
PFN_xrSyncActions g_next_sync = nullptr;
PFN_xrLocateSpace g_next_locate = nullptr;
std::atomic<uint64_t> g_sync_calls{0};
std::atomic<uint64_t> g_locate_calls{0};

XrResult XRAPI_CALL spy_sync_actions(XrSession session, const XrActionsSyncInfo* info) {
  g_sync_calls.fetch_add(1);
  return g_next_sync(session, info);
}

XrResult XRAPI_CALL spy_locate_space(XrSpace space, XrSpace base, XrTime time,
                                     XrSpaceLocation* location) {
  g_locate_calls.fetch_add(1);
  return g_next_locate(space, base, time, location);
}

XrResult XRAPI_CALL spy_get_instance_proc_addr(XrInstance instance, const char* name,
                                               PFN_xrVoidFunction* function) {
  if (std::strcmp(name, "xrGetInstanceProcAddr") == 0) {
    *function = reinterpret_cast<PFN_xrVoidFunction>(&spy_get_instance_proc_addr);
    return XR_SUCCESS;
  }
  // Like many layers, the spy answers nothing without an instance (the cubexr layer must cope
  // with that when it asks the chain below for its extensions).
  if (instance == XR_NULL_HANDLE || g_next_gipa == nullptr) return XR_ERROR_HANDLE_INVALID;
  const XrResult result = g_next_gipa(instance, name, function);
  if (XR_FAILED(result)) return result;
  if (std::strcmp(name, "xrSyncActions") == 0) {
    g_next_sync = reinterpret_cast<PFN_xrSyncActions>(*function);
    *function = reinterpret_cast<PFN_xrVoidFunction>(&spy_sync_actions);
  } else if (std::strcmp(name, "xrLocateSpace") == 0) {
    g_next_locate = reinterpret_cast<PFN_xrLocateSpace>(*function);
    *function = reinterpret_cast<PFN_xrVoidFunction>(&spy_locate_space);
  }
  return result;
}

XrResult XRAPI_CALL spy_create_api_layer_instance(const XrInstanceCreateInfo* info,
                                                  const XrApiLayerCreateInfo* layer_info,
                                                  XrInstance* instance) {
  if (layer_info == nullptr || layer_info->nextInfo == nullptr)
    return XR_ERROR_INITIALIZATION_FAILED;
  {
    std::lock_guard lock(g_mutex);
    g_extensions.clear();
    for (uint32_t i = 0; i < info->enabledExtensionCount; ++i) {
      if (i > 0) g_extensions += ",";
      g_extensions += info->enabledExtensionNames[i];
    }
    g_next_gipa = layer_info->nextInfo->nextGetInstanceProcAddr;
  }
  g_sync_calls = 0;
  g_locate_calls = 0;
  XrApiLayerCreateInfo down = *layer_info;
  down.nextInfo = layer_info->nextInfo->next;
  return layer_info->nextInfo->nextCreateApiLayerInstance(info, &down, instance);
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) XrResult XRAPI_CALL
xrNegotiateLoaderApiLayerInterface(const XrNegotiateLoaderInfo* loader_info, const char* layer_name,
                                   XrNegotiateApiLayerRequest* request) {
  if (loader_info == nullptr || request == nullptr ||
      loader_info->structType != XR_LOADER_INTERFACE_STRUCT_LOADER_INFO ||
      request->structType != XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST ||
      (layer_name != nullptr && std::strcmp(layer_name, kSpyName) != 0)) {
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  request->layerInterfaceVersion = XR_CURRENT_LOADER_API_LAYER_VERSION;
  request->layerApiVersion = XR_MAKE_VERSION(1, 0, 0);
  request->getInstanceProcAddr = &spy_get_instance_proc_addr;
  request->createApiLayerInstance = &spy_create_api_layer_instance;
  return XR_SUCCESS;
}

// The extensions of the last instance created through the spy, comma-separated. The pointer is
// valid until the next instance is created.
__attribute__((visibility("default"))) const char* cubexr_spy_enabled_extensions() {
  std::lock_guard lock(g_mutex);
  return g_extensions.c_str();
}

// Calls that went down through the spy since the last instance was created: "xrSyncActions" or
// "xrLocateSpace".
__attribute__((visibility("default"))) uint64_t cubexr_spy_call_count(const char* name) {
  if (std::strcmp(name, "xrSyncActions") == 0) return g_sync_calls.load();
  if (std::strcmp(name, "xrLocateSpace") == 0) return g_locate_calls.load();
  return 0;
}

}  // extern "C"

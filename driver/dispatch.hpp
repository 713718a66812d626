// Dispatch: how a call that enters the layer finds the next layer's implementation.
//
//  * DispatchTable: the next layer's function pointers for one instance, filled once through the
//    next xrGetInstanceProcAddr right after the instance is created below the layer: every
//    OpenXR 1.0 core function and the extension functions the layer itself uses.
//  * Registry: which instance a handle belongs to, for XrInstance, XrSession, XrSpace,
//    XrActionSet and XrAction (several instances, several sessions each). Lookups are lock-free
//    (HandleMap); creating and destroying handles is serialised by one lifecycle mutex, held
//    across the call down and the bookkeeping, so that a handle value the runtime frees and hands
//    out again on another thread can never be registered to the wrong owner. A handle the layer
//    does not know goes down unchanged (latest_instance()).
//
// Nothing here knows what the layer does with the calls: that is CubeLayer (cube_layer.hpp).
#pragma once

// struct timespec must be declared before openxr_platform.h uses it.
// clang-format off
#ifndef XR_USE_TIMESPEC
#define XR_USE_TIMESPEC 1
#endif
#include <time.h>
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
// clang-format on

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "driver/handle_map.hpp"

// Every OpenXR 1.0 core function that takes an instance or a child of one (the global
// functions xrCreateInstance, xrEnumerateApiLayerProperties and
// xrEnumerateInstanceExtensionProperties are the loader's business).
#define CUBEXR_XR_CORE_FUNCTIONS(X)      \
  X(xrGetInstanceProcAddr)               \
  X(xrDestroyInstance)                   \
  X(xrGetInstanceProperties)             \
  X(xrPollEvent)                         \
  X(xrResultToString)                    \
  X(xrStructureTypeToString)             \
  X(xrGetSystem)                         \
  X(xrGetSystemProperties)               \
  X(xrEnumerateEnvironmentBlendModes)    \
  X(xrCreateSession)                     \
  X(xrDestroySession)                    \
  X(xrEnumerateReferenceSpaces)          \
  X(xrCreateReferenceSpace)              \
  X(xrGetReferenceSpaceBoundsRect)       \
  X(xrCreateActionSpace)                 \
  X(xrLocateSpace)                       \
  X(xrDestroySpace)                      \
  X(xrEnumerateViewConfigurations)       \
  X(xrGetViewConfigurationProperties)    \
  X(xrEnumerateViewConfigurationViews)   \
  X(xrEnumerateSwapchainFormats)         \
  X(xrCreateSwapchain)                   \
  X(xrDestroySwapchain)                  \
  X(xrEnumerateSwapchainImages)          \
  X(xrAcquireSwapchainImage)             \
  X(xrWaitSwapchainImage)                \
  X(xrReleaseSwapchainImage)             \
  X(xrBeginSession)                      \
  X(xrEndSession)                        \
  X(xrRequestExitSession)                \
  X(xrWaitFrame)                         \
  X(xrBeginFrame)                        \
  X(xrEndFrame)                          \
  X(xrLocateViews)                       \
  X(xrStringToPath)                      \
  X(xrPathToString)                      \
  X(xrCreateActionSet)                   \
  X(xrDestroyActionSet)                  \
  X(xrCreateAction)                      \
  X(xrDestroyAction)                     \
  X(xrSuggestInteractionProfileBindings) \
  X(xrAttachSessionActionSets)           \
  X(xrGetCurrentInteractionProfile)      \
  X(xrGetActionStateBoolean)             \
  X(xrGetActionStateFloat)               \
  X(xrGetActionStateVector2f)            \
  X(xrGetActionStatePose)                \
  X(xrSyncActions)                       \
  X(xrEnumerateBoundSourcesForAction)    \
  X(xrGetInputSourceLocalizedName)       \
  X(xrApplyHapticFeedback)               \
  X(xrStopHapticFeedback)

// Extension functions the layer calls itself (filled only when the extension is enabled below).
#define CUBEXR_XR_LAYER_EXTENSION_FUNCTIONS(X) \
  X(xrConvertTimespecTimeToTimeKHR)            \
  X(xrConvertTimeToTimespecTimeKHR)

namespace cubexr::driver {

class CubeLayer;

struct DispatchTable {
#define CUBEXR_DECLARE_PFN(name) PFN_##name name = nullptr;
  CUBEXR_XR_CORE_FUNCTIONS(CUBEXR_DECLARE_PFN)
  CUBEXR_XR_LAYER_EXTENSION_FUNCTIONS(CUBEXR_DECLARE_PFN)
#undef CUBEXR_DECLARE_PFN
};

// Fills `table` through `next_gipa` for `instance`. The extension functions are looked up only
// when `timespec_enabled` (the instance below has XR_KHR_convert_timespec_time). A function the
// next layer does not provide stays null. Fails (XR_ERROR_INITIALIZATION_FAILED) only when the
// next layer has no xrGetInstanceProcAddr or no xrDestroyInstance: without those the layer
// could not even step out of the way.
XrResult fill_dispatch_table(PFN_xrGetInstanceProcAddr next_gipa, XrInstance instance,
                             bool timespec_enabled, DispatchTable& table) noexcept;

// Everything the layer holds for one instance.
struct InstanceRecord {
  XrInstance instance = XR_NULL_HANDLE;
  DispatchTable next;
  // The extensions the application enabled (what it may see), and whether the layer added
  // XR_KHR_convert_timespec_time below it on its own.
  std::vector<std::string> app_extensions;
  bool timespec_enabled_below = false;
  bool timespec_added_by_layer = false;
  std::unique_ptr<CubeLayer> layer;

  InstanceRecord();
  ~InstanceRecord();
  InstanceRecord(const InstanceRecord&) = delete;
  InstanceRecord& operator=(const InstanceRecord&) = delete;
};

class Registry {
 public:
  // The process-wide registry of the layer library.
  static Registry& get();

  // Lock-free, allocation-free: the owner of a handle, nullptr if it is not ours.
  InstanceRecord* instance(XrInstance handle) const noexcept { return instances_.find(handle); }
  InstanceRecord* owner(XrSession handle) const noexcept { return sessions_.find(handle); }
  InstanceRecord* owner(XrSpace handle) const noexcept { return spaces_.find(handle); }
  InstanceRecord* owner(XrActionSet handle) const noexcept { return action_sets_.find(handle); }
  InstanceRecord* owner(XrAction handle) const noexcept { return actions_.find(handle); }

  // The most recently created live instance (nullptr when none): a call with a handle the layer
  // does not know (an application's mistake, e.g. a null or stale handle) goes down through that
  // instance's chain, so that the layers below (a validation layer) and the runtime judge it,
  // exactly as without the layer. The chain below is the same for every instance of a process.
  InstanceRecord* latest_instance() const noexcept {
    return latest_.load(std::memory_order_acquire);
  }

  // Held by every intercept that creates or destroys a handle, across the call down and the
  // registration (see the top of this file).
  std::mutex& lifecycle_mutex() { return lifecycle_mutex_; }

  // Takes ownership. May throw std::bad_alloc.
  InstanceRecord* add_instance(std::unique_ptr<InstanceRecord> record);
  // Drops the instance and every child handle registered to it; returns the record.
  std::unique_ptr<InstanceRecord> remove_instance(XrInstance handle) noexcept;

  void add(XrSession handle, InstanceRecord* owner) { sessions_.insert(handle, owner); }
  void add(XrSpace handle, InstanceRecord* owner) { spaces_.insert(handle, owner); }
  void add(XrActionSet handle, InstanceRecord* owner) { action_sets_.insert(handle, owner); }
  void add(XrAction handle, InstanceRecord* owner) { actions_.insert(handle, owner); }
  void remove(XrSession handle) noexcept { sessions_.erase(handle); }
  void remove(XrSpace handle) noexcept { spaces_.erase(handle); }
  void remove(XrActionSet handle) noexcept { action_sets_.erase(handle); }
  void remove(XrAction handle) noexcept { actions_.erase(handle); }

 private:
  Registry() = default;

  HandleMap<XrInstance, InstanceRecord> instances_;
  HandleMap<XrSession, InstanceRecord> sessions_;
  HandleMap<XrSpace, InstanceRecord> spaces_;
  HandleMap<XrActionSet, InstanceRecord> action_sets_;
  HandleMap<XrAction, InstanceRecord> actions_;
  std::atomic<InstanceRecord*> latest_{nullptr};
  std::mutex lifecycle_mutex_;
  std::mutex records_mutex_;
  std::vector<std::unique_ptr<InstanceRecord>> records_;
};

}  // namespace cubexr::driver

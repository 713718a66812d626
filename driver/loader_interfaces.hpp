// The loader's negotiation interfaces of the OpenXR loader specification ("API Layer
// Interaction" and "Runtime Interface Negotiation", loader interface version 1). Debian's OpenXR
// SDK 1.0.20 installs openxr.h but no loader-negotiation header, so the types are declared here
// once, from the specification's definitions, for the layer (driver/) and the headless test
// runtime (tests/runtime). They are the C ABI the Khronos loader calls through: plain C layouts,
// no C++ types, in the global namespace like the rest of the OpenXR API.
//
// API layers: the loader hands an API layer an
// XrNegotiateLoaderInfo and an XrNegotiateApiLayerRequest to fill, then calls the layer's
// xrCreateApiLayerInstance with an XrApiLayerCreateInfo whose nextInfo chain lists the layers
// below it, outermost first, down to the loader's terminator.
#pragma once

#include <openxr/openxr.h>

#include <cstddef>
#include <cstdint>

#ifdef __cplusplus
extern "C" {
#endif

// The current (and only) loader/API layer interface version.
#define XR_CURRENT_LOADER_API_LAYER_VERSION 1

// Versions of the negotiation structures the loader fills in.
#define XR_LOADER_INFO_STRUCT_VERSION 1
#define XR_API_LAYER_INFO_STRUCT_VERSION 1
#define XR_API_LAYER_CREATE_INFO_STRUCT_VERSION 1
#define XR_API_LAYER_NEXT_INFO_STRUCT_VERSION 1

// Size of XrApiLayerCreateInfo::settings_file_location (currently unused by the loader).
#define XR_API_LAYER_MAX_SETTINGS_PATH_SIZE 512

// The structure types of the loader interface; plays the role XrStructureType plays in the
// application-facing API. The misspelled first name is the specification's own.
typedef enum XrLoaderInterfaceStructs {
  XR_LOADER_INTERFACE_STRUCT_UNINTIALIZED = 0,
  XR_LOADER_INTERFACE_STRUCT_LOADER_INFO = 1,
  XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST = 2,
  XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST = 3,
  XR_LOADER_INTERFACE_STRUCT_API_LAYER_CREATE_INFO = 4,
  XR_LOADER_INTERFACE_STRUCT_API_LAYER_NEXT_INFO = 5,
  XR_LOADER_INTERFACE_STRUCTS_MAX_ENUM = 0x7FFFFFFF
} XrLoaderInterfaceStructs;

typedef struct XrApiLayerCreateInfo XrApiLayerCreateInfo;

// A layer's xrCreateApiLayerInstance: used instead of xrCreateInstance, which an API layer must
// not implement.
typedef XrResult(XRAPI_PTR* PFN_xrCreateApiLayerInstance)(const XrInstanceCreateInfo* info,
                                                          const XrApiLayerCreateInfo* apiLayerInfo,
                                                          XrInstance* instance);

// Input from the loader: the interface and API version ranges it supports.
typedef struct XrNegotiateLoaderInfo {
  XrLoaderInterfaceStructs structType;  // XR_LOADER_INTERFACE_STRUCT_LOADER_INFO
  uint32_t structVersion;               // XR_LOADER_INFO_STRUCT_VERSION
  size_t structSize;                    // sizeof(XrNegotiateLoaderInfo)
  uint32_t minInterfaceVersion;
  uint32_t maxInterfaceVersion;
  XrVersion minApiVersion;  // XR_MAKE_VERSION, patch ignored
  XrVersion maxApiVersion;
} XrNegotiateLoaderInfo;

// Output of the layer: the loader initialises the first three members, the layer the rest.
typedef struct XrNegotiateApiLayerRequest {
  XrLoaderInterfaceStructs structType;  // XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST
  uint32_t structVersion;               // XR_API_LAYER_INFO_STRUCT_VERSION
  size_t structSize;                    // sizeof(XrNegotiateApiLayerRequest)
  uint32_t layerInterfaceVersion;       // within the loader's [min, max] interface versions
  XrVersion layerApiVersion;            // the OpenXR version the layer runs under
  PFN_xrGetInstanceProcAddr getInstanceProcAddr;
  PFN_xrCreateApiLayerInstance createApiLayerInstance;
} XrNegotiateApiLayerRequest;

// One link of the chain of layers below the one being created.
typedef struct XrApiLayerNextInfo {
  XrLoaderInterfaceStructs structType;         // XR_LOADER_INTERFACE_STRUCT_API_LAYER_NEXT_INFO
  uint32_t structVersion;                      // XR_API_LAYER_NEXT_INFO_STRUCT_VERSION
  size_t structSize;                           // sizeof(XrApiLayerNextInfo)
  char layerName[XR_MAX_API_LAYER_NAME_SIZE];  // the layer this link is meant for
  PFN_xrGetInstanceProcAddr nextGetInstanceProcAddr;
  PFN_xrCreateApiLayerInstance nextCreateApiLayerInstance;
  struct XrApiLayerNextInfo* next;  // the link for the layer after that; NULL for the last layer
} XrApiLayerNextInfo;

// What the loader passes to xrCreateApiLayerInstance. A layer copies it, advances nextInfo by
// one link and calls nextInfo->nextCreateApiLayerInstance with its copy.
struct XrApiLayerCreateInfo {
  XrLoaderInterfaceStructs structType;  // XR_LOADER_INTERFACE_STRUCT_API_LAYER_CREATE_INFO
  uint32_t structVersion;               // XR_API_LAYER_CREATE_INFO_STRUCT_VERSION
  size_t structSize;                    // sizeof(XrApiLayerCreateInfo)
  void* loaderInstance;                 // deprecated: must be ignored
  char settings_file_location[XR_API_LAYER_MAX_SETTINGS_PATH_SIZE];
  XrApiLayerNextInfo* nextInfo;
};

// Exported by every API layer library (the only symbol the loader looks up with dlsym).
typedef XrResult(XRAPI_PTR* PFN_xrNegotiateLoaderApiLayerInterface)(
    const XrNegotiateLoaderInfo* loaderInfo, const char* layerName,
    XrNegotiateApiLayerRequest* apiLayerRequest);

// ---- runtimes ----------------------------------------------------------------------------
// The loader hands a runtime the same XrNegotiateLoaderInfo and an XrNegotiateRuntimeRequest to
// fill with its xrGetInstanceProcAddr.
#define XR_RUNTIME_INFO_STRUCT_VERSION 1
#define XR_CURRENT_LOADER_RUNTIME_VERSION 1

typedef struct XrNegotiateRuntimeRequest {
  XrLoaderInterfaceStructs structType;  // XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST
  uint32_t structVersion;               // XR_RUNTIME_INFO_STRUCT_VERSION
  size_t structSize;                    // sizeof(XrNegotiateRuntimeRequest)
  uint32_t runtimeInterfaceVersion;
  XrVersion runtimeApiVersion;
  PFN_xrGetInstanceProcAddr getInstanceProcAddr;
} XrNegotiateRuntimeRequest;

// Exported by every runtime library.
typedef XrResult(XRAPI_PTR* PFN_xrNegotiateLoaderRuntimeInterface)(
    const XrNegotiateLoaderInfo* loaderInfo, XrNegotiateRuntimeRequest* runtimeRequest);

#ifdef __cplusplus
}  // extern "C"
#endif

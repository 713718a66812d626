// The XrNegotiateLoaderInfo the Khronos loader hands a layer or a runtime, for tests that play
// the loader (driver/loader_interfaces.hpp).
#pragma once

#include "driver/loader_interfaces.hpp"

namespace cubexr::test {

// Interface versions 1..max_interface_version, any OpenXR 1.x.
inline XrNegotiateLoaderInfo loader_info(uint32_t max_interface_version) {
  XrNegotiateLoaderInfo info{};
  info.structType = XR_LOADER_INTERFACE_STRUCT_LOADER_INFO;
  info.structVersion = XR_LOADER_INFO_STRUCT_VERSION;
  info.structSize = sizeof(XrNegotiateLoaderInfo);
  info.minInterfaceVersion = 1;
  info.maxInterfaceVersion = max_interface_version;
  info.minApiVersion = XR_MAKE_VERSION(1, 0, 0);
  info.maxApiVersion = XR_MAKE_VERSION(1, 0x3ff, 0xfff);
  return info;
}

}  // namespace cubexr::test

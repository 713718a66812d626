// Who the layer is: the names the manifest, the loader and the tests agree on.
#pragma once

#include <openxr/openxr.h>

namespace cubexr::driver {

inline constexpr const char* kLayerName = "XR_APILAYER_CUBEXR_instrumented_cube";
// The OpenXR version the layer is written against (the manifest's api_version).
inline constexpr XrVersion kLayerApiVersion = XR_MAKE_VERSION(1, 0, 0);
// The extension the layer enables below the application to map XrTime to the host clock.
inline constexpr const char* kTimeExtension = "XR_KHR_convert_timespec_time";

}  // namespace cubexr::driver

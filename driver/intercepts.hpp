// The C-ABI entry points of the functions the layer wraps: each finds the owning instance of
// its handle in the Registry (lock-free) and calls that instance's CubeLayer. The loader and the
// application reach them only through the layer's xrGetInstanceProcAddr.
#pragma once

#include <openxr/openxr.h>

#include "driver/dispatch.hpp"

namespace cubexr::driver {

// The layer's own function for `name` when it wraps it and the next layer provides it (so that
// a function the runtime lacks stays unsupported); nullptr otherwise.
PFN_xrVoidFunction find_intercept(const char* name, const DispatchTable& next) noexcept;

// Whether the layer wraps `name` (whatever the next layer provides).
bool is_intercepted(const char* name) noexcept;

}  // namespace cubexr::driver

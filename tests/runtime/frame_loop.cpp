// The frame loop of a headless session: xrWaitFrame paces to Params::frame_period_ns on the host
// clock; xrBeginFrame/xrEndFrame check call order. A headless session has no graphics API, so
// there are no swapchain formats and no swapchain can exist.
#include <chrono>
#include <thread>

#include "tests/runtime/api.hpp"
#include "tests/runtime/guard.hpp"
#include "tests/runtime/handles.hpp"
#include "tests/runtime/host_clock.hpp"

namespace cubexr::test_runtime {

XRAPI_ATTR XrResult XRAPI_CALL wait_frame(XrSession session, const XrFrameWaitInfo* frameWaitInfo,
                                          XrFrameState* frameState) {
  return guarded([&]() -> XrResult {
    int64_t wake_ns = 0;
    {
      std::lock_guard lock(registry().mutex);
      SessionObj* s = registry().session(session);
      if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
      if (frameWaitInfo != nullptr && frameWaitInfo->type != XR_TYPE_FRAME_WAIT_INFO)
        return XR_ERROR_VALIDATION_FAILURE;
      if (!has_type(frameState, XR_TYPE_FRAME_STATE)) return XR_ERROR_VALIDATION_FAILURE;
      if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
      const InstanceObj& inst = *registry().instance(s->instance);
      const int64_t period = inst.params.frame_period_ns;
      const XrTime now = xr_now(inst.params.time_offset_ns);
      // Frame n is displayed one period after it starts; a frame whose start has already passed
      // is skipped rather than replayed, as a compositor would, so the start is never in the past.
      XrTime display = s->next_display_time == 0 ? now + period : s->next_display_time + period;
      while (display - period < now) display += period;
      s->next_display_time = display;
      wake_ns = display - period - inst.params.time_offset_ns;
      // The runtime does not block a second xrWaitFrame until xrBeginFrame: a client that never
      // begins frames (see Params::headless_zero_time) must still be paced, not deadlocked.
      s->waited_frames = 1;
      frameState->predictedDisplayTime =
          inst.params.headless_zero_time && s->headless ? 0 : display;
      frameState->predictedDisplayPeriod = period;
      // Nothing can be rendered in a headless session.
      frameState->shouldRender = s->headless ? XR_FALSE : XR_TRUE;
    }
    // Sleep outside the lock, so other threads (and sessions) keep working meanwhile.
    const int64_t wait = wake_ns - monotonic_ns();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL begin_frame(XrSession session,
                                           const XrFrameBeginInfo* frameBeginInfo) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (frameBeginInfo != nullptr && frameBeginInfo->type != XR_TYPE_FRAME_BEGIN_INFO)
      return XR_ERROR_VALIDATION_FAILURE;
    if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
    const InstanceObj& inst = *registry().instance(s->instance);
    // Emulates runtimes that have no frame loop for headless sessions.
    if (inst.params.headless_zero_time && s->headless) return XR_ERROR_RUNTIME_FAILURE;
    if (s->waited_frames == 0) return XR_ERROR_CALL_ORDER_INVALID;
    s->waited_frames = 0;
    if (s->frame_begun)
      return XR_FRAME_DISCARDED;  // the previous begun frame is dropped, this one is begun
    s->frame_begun = true;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL end_frame(XrSession session, const XrFrameEndInfo* frameEndInfo) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    SessionObj* s = registry().session(session);
    if (s == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(frameEndInfo, XR_TYPE_FRAME_END_INFO)) return XR_ERROR_VALIDATION_FAILURE;
    if (frameEndInfo->layerCount > 0 && frameEndInfo->layers == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
    if (!s->frame_begun) return XR_ERROR_CALL_ORDER_INVALID;
    if (frameEndInfo->displayTime <= 0) return XR_ERROR_TIME_INVALID;
    if (frameEndInfo->environmentBlendMode != XR_ENVIRONMENT_BLEND_MODE_OPAQUE) {
      const auto mode = frameEndInfo->environmentBlendMode;
      const bool known = mode == XR_ENVIRONMENT_BLEND_MODE_ADDITIVE ||
                         mode == XR_ENVIRONMENT_BLEND_MODE_ALPHA_BLEND;
      return known ? XR_ERROR_ENVIRONMENT_BLEND_MODE_UNSUPPORTED : XR_ERROR_VALIDATION_FAILURE;
    }
    if (frameEndInfo->layerCount > XR_MIN_COMPOSITION_LAYERS_SUPPORTED)
      return XR_ERROR_LAYER_LIMIT_EXCEEDED;
    // Every composition layer names a swapchain, and a headless session has none.
    if (frameEndInfo->layerCount > 0) return XR_ERROR_LAYER_INVALID;
    s->frame_begun = false;
    return XR_SUCCESS;
  });
}

XRAPI_ATTR XrResult XRAPI_CALL enumerate_swapchain_formats(XrSession session,
                                                           uint32_t formatCapacityInput,
                                                           uint32_t* formatCountOutput,
                                                           int64_t* formats) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().session(session) == nullptr) return XR_ERROR_HANDLE_INVALID;
    return write_array(std::vector<int64_t>{}, formatCapacityInput, formatCountOutput, formats);
  });
}

XRAPI_ATTR XrResult XRAPI_CALL create_swapchain(XrSession session,
                                                const XrSwapchainCreateInfo* createInfo,
                                                XrSwapchain* swapchain) {
  return guarded([&]() -> XrResult {
    std::lock_guard lock(registry().mutex);
    if (registry().session(session) == nullptr) return XR_ERROR_HANDLE_INVALID;
    if (!has_type(createInfo, XR_TYPE_SWAPCHAIN_CREATE_INFO) || swapchain == nullptr)
      return XR_ERROR_VALIDATION_FAILURE;
    return XR_ERROR_SWAPCHAIN_FORMAT_UNSUPPORTED;  // the format list is empty
  });
}

// No swapchain can be created, so every swapchain handle is invalid.
XRAPI_ATTR XrResult XRAPI_CALL destroy_swapchain(XrSwapchain) {
  return XR_ERROR_HANDLE_INVALID;
}
XRAPI_ATTR XrResult XRAPI_CALL enumerate_swapchain_images(XrSwapchain, uint32_t, uint32_t*,
                                                          XrSwapchainImageBaseHeader*) {
  return XR_ERROR_HANDLE_INVALID;
}
XRAPI_ATTR XrResult XRAPI_CALL acquire_swapchain_image(XrSwapchain,
                                                       const XrSwapchainImageAcquireInfo*,
                                                       uint32_t*) {
  return XR_ERROR_HANDLE_INVALID;
}
XRAPI_ATTR XrResult XRAPI_CALL wait_swapchain_image(XrSwapchain, const XrSwapchainImageWaitInfo*) {
  return XR_ERROR_HANDLE_INVALID;
}
XRAPI_ATTR XrResult XRAPI_CALL release_swapchain_image(XrSwapchain,
                                                       const XrSwapchainImageReleaseInfo*) {
  return XR_ERROR_HANDLE_INVALID;
}

}  // namespace cubexr::test_runtime

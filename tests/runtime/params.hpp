// The test runtime's knobs, read from the environment when an instance is created (so a test can
// change them between instances). Every variable is optional; README.md lists them.
#pragma once

#include <openxr/openxr.h>

#include <cstdint>

namespace cubexr::test_runtime {

struct Params {
  // CUBEXR_TEST_RUNTIME_HEADLESS_ZERO_TIME=1: emulate a runtime without a frame clock for headless
  // sessions: xrWaitFrame reports predictedDisplayTime 0 and xrBeginFrame fails with
  // XR_ERROR_RUNTIME_FAILURE. Default off.
  bool headless_zero_time = false;
  // CUBEXR_TEST_RUNTIME_FRAME_PERIOD_NS: the display period xrWaitFrame paces to. Default 90 Hz.
  int64_t frame_period_ns = 11'111'111;
  // CUBEXR_TEST_RUNTIME_TIME_OFFSET_NS: XrTime = CLOCK_MONOTONIC ns + offset. Default 0; a non-zero
  // value checks that a client converts times with XR_KHR_convert_timespec_time instead of
  // assuming the two clocks agree.
  int64_t time_offset_ns = 0;
  // CUBEXR_TEST_RUNTIME_SELECT_TOGGLE_MS: the simple controller's select button toggles with this
  // half-period (pressed during odd periods since the instance was created). Default 0: never
  // pressed.
  int64_t select_toggle_ms = 0;
  // CUBEXR_TEST_RUNTIME_RIGHT_GRIP_POSE="px py pz qw qx qy qz": the right controller's grip pose in
  // STAGE. Default 0.2 m right, 1.2 m up, 0.3 m forward (-z), identity orientation.
  XrPosef right_grip_in_stage{{0.0f, 0.0f, 0.0f, 1.0f}, {0.2f, 1.2f, -0.3f}};
};

// Reads the variables above; a malformed value is ignored (the default stays) and reported on
// stderr, because a test runtime that refuses to start is harder to diagnose than one that says
// why.
Params params_from_environment();

}  // namespace cubexr::test_runtime

// A fake next layer (the runtime below CubeLayer) and a fixture that builds a CubeLayer over it:
// the layer's bookkeeping and its hooks are tested without a loader or a runtime.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "driver/cube_layer.hpp"
#include "driver/dispatch.hpp"
#include "tests/support/xr_struct.hpp"

namespace cubexr::driver::test {

struct Fake {
  uint64_t next_handle = 0x7f0000010000ULL;
  XrResult suggest_result = XR_SUCCESS;
  int suggest_calls = 0;
  int sync_calls = 0;
  int destroy_instance_calls = 0;
  int destroy_space_calls = 0;
  std::map<XrPath, std::string> paths;
  XrPath next_path = 5000;
  // What xrLocateSpace answers for every pair of spaces.
  XrPosef located_pose{{0.0f, 0.0f, 0.0f, 1.0f}, {1.0f, 2.0f, 3.0f}};
  XrSpaceLocationFlags located_flags = XR_SPACE_LOCATION_ORIENTATION_VALID_BIT;
  // The runtime's own action states (the real controller) for every action.
  bool runtime_active = false;
  float runtime_value = 0.25f;
  XrPath runtime_profile = XR_NULL_PATH;
  XrReferenceSpaceType last_reference_space = XR_REFERENCE_SPACE_TYPE_VIEW;

  template <typename H>
  H make() {
    next_handle += 0x40;
    return reinterpret_cast<H>(static_cast<uintptr_t>(next_handle));
  }
};
extern Fake g_fake;

// Every function CubeLayer and the hooks call; time conversion is the identity (XrTime = host ns).
DispatchTable fake_table();

class LayerFixture : public ::testing::Test {
 protected:
  static constexpr XrPath kSimple = 100, kCube = 200, kGripRight = 10, kSelectRight = 11;

  void make(std::unique_ptr<LayerHooks> hooks);
  void TearDown() override;
  CubeLayer& layer() { return *record_->layer; }

  XrSession create_session();
  XrActionSet create_set();
  XrAction create_action(XrActionSet set, const char* name, XrActionType type,
                         std::vector<XrPath> subaction_paths = {});
  XrResult suggest(XrPath profile, std::vector<XrActionSuggestedBinding> bindings);
  // The fake's path for `text` (created on first use, as xrStringToPath).
  XrPath path(const std::string& text);

  static inline uint64_t counter_ = 0;
  XrInstance instance_ = XR_NULL_HANDLE;
  InstanceRecord* record_ = nullptr;
};

}  // namespace cubexr::driver::test

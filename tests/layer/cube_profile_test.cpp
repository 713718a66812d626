// The tables of the cube's profile and of the emulated ones.
#include "driver/cube_profile.hpp"

#include <gtest/gtest.h>

namespace cubexr::driver {
namespace {

constexpr const char* kRight = "/user/hand/right";
constexpr const char* kIndex = "/interaction_profiles/valve/index_controller";
constexpr const char* kSimple = "/interaction_profiles/khr/simple_controller";

TEST(CubeProfile, OwnProfileInputsByActionType) {
  EXPECT_EQ(cube_input_for(kCubeProfilePath, "/user/hand/right/input/grip/pose", kRight,
                           ActionKind::kPose),
            CubeInput::kGripPose);
  EXPECT_EQ(cube_input_for(kCubeProfilePath, "/user/hand/right/input/squeeze/value", kRight,
                           ActionKind::kFloat),
            CubeInput::kSqueezeValue);
  // A boolean action on a value reads the click (with its hysteresis).
  EXPECT_EQ(cube_input_for(kCubeProfilePath, "/user/hand/right/input/squeeze/value", kRight,
                           ActionKind::kBoolean),
            CubeInput::kSqueezeClick);
  EXPECT_EQ(cube_input_for(kCubeProfilePath, "/user/hand/right/input/squeeze", kRight,
                           ActionKind::kFloat),
            CubeInput::kSqueezeValue);
  EXPECT_EQ(cube_input_for(kCubeProfilePath, "/user/hand/right/input/fsr_2/value", kRight,
                           ActionKind::kFloat),
            CubeInput::kFsr2);
  // A pose action cannot read a value; a vector action nothing.
  EXPECT_FALSE(cube_input_for(kCubeProfilePath, "/user/hand/right/input/squeeze/value", kRight,
                              ActionKind::kPose));
  EXPECT_FALSE(cube_input_for(kCubeProfilePath, "/user/hand/right/input/grip/pose", kRight,
                              ActionKind::kOther));
}

TEST(CubeProfile, OnlyTheCubesHandAndKnownComponents) {
  EXPECT_FALSE(cube_input_for(kCubeProfilePath, "/user/hand/left/input/grip/pose", kRight,
                              ActionKind::kPose));
  EXPECT_FALSE(cube_input_for(kCubeProfilePath, "/user/hand/right/input/grip/poses", kRight,
                              ActionKind::kPose));
  EXPECT_FALSE(cube_input_for(kSimple, "/user/hand/right/input/menu/click", kRight,
                              ActionKind::kBoolean));
  EXPECT_FALSE(cube_input_for("/interaction_profiles/htc/vive_controller",
                              "/user/hand/right/input/grip/pose", kRight, ActionKind::kPose));
}

TEST(CubeProfile, EmulatedProfiles) {
  EXPECT_EQ(cube_input_for(kSimple, "/user/hand/right/input/select/click", kRight,
                           ActionKind::kBoolean),
            CubeInput::kSqueezeClick);
  EXPECT_EQ(cube_input_for(kIndex, "/user/hand/right/input/squeeze/force", kRight,
                           ActionKind::kFloat),
            CubeInput::kSqueezeForce);
  EXPECT_EQ(cube_input_for(kIndex, "/user/hand/right/input/trigger/value", kRight,
                           ActionKind::kFloat),
            CubeInput::kSqueezeValue);
  EXPECT_EQ(cube_input_for("/interaction_profiles/oculus/touch_controller",
                           "/user/hand/right/input/aim/pose", kRight, ActionKind::kPose),
            CubeInput::kAimPose);
  EXPECT_EQ(emulatable_profiles().size(), 3u);
}

TEST(CubeProfile, BindingPathsAndNames) {
  EXPECT_EQ(cube_binding_path(kRight, CubeInput::kSqueezeForce),
            "/user/hand/right/input/squeeze/force");
  EXPECT_EQ(cube_binding_path(kRight, CubeInput::kSqueezeClick),
            "/user/hand/right/input/squeeze/click");
  EXPECT_EQ(cube_binding_path(kRight, CubeInput::kFsr1), "/user/hand/right/input/fsr_1/value");
  EXPECT_STREQ(localized_name(CubeInput::kSqueezeValue), "Grip force");
}

}  // namespace
}  // namespace cubexr::driver

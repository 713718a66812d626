// BindingTable: the application's suggested bindings per interaction profile.
#include "driver/binding_table.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace cubexr::driver {
namespace {

XrAction action_handle(uint64_t n) {
  return reinterpret_cast<XrAction>(static_cast<uintptr_t>(0x1000 + n * 16));
}

ProfileBindings simple(std::vector<SuggestedBinding> bindings) {
  ProfileBindings p;
  p.profile = 100;
  p.profile_path = "/interaction_profiles/khr/simple_controller";
  p.bindings = std::move(bindings);
  return p;
}

TEST(BindingTable, LaterSuggestionReplacesEarlier) {
  BindingTable table;
  table.suggest(simple({{action_handle(1), 10, "/user/hand/right/input/grip/pose"},
                        {action_handle(2), 11, "/user/hand/right/input/select/click"}}));
  ASSERT_NE(table.find(XrPath{100}), nullptr);
  EXPECT_EQ(table.find(XrPath{100})->bindings.size(), 2u);
  table.suggest(simple({{action_handle(3), 12, "/user/hand/left/input/grip/pose"}}));
  ASSERT_EQ(table.profiles().size(), 1u);
  EXPECT_TRUE(table.bindings_for(100, action_handle(1)).empty());
  EXPECT_EQ(table.bindings_for(100, action_handle(3)), std::vector<XrPath>{12});
}

TEST(BindingTable, LooksUpByPathAndBinding) {
  BindingTable table;
  table.suggest(simple({{action_handle(1), 10, "/user/hand/right/input/grip/pose"},
                        {action_handle(1), 13, "/user/hand/left/input/grip/pose"},
                        {action_handle(2), 10, "/user/hand/right/input/grip/pose"}}));
  ProfileBindings cube;
  cube.profile = 200;
  cube.profile_path = "/interaction_profiles/cubexr/instrumented_cube";
  cube.kept_from_runtime = true;
  cube.bindings = {{action_handle(1), 20, "/user/hand/right/input/grip/pose"}};
  table.suggest(cube);

  ASSERT_NE(table.find("/interaction_profiles/cubexr/instrumented_cube"), nullptr);
  EXPECT_TRUE(table.find("/interaction_profiles/cubexr/instrumented_cube")->kept_from_runtime);
  EXPECT_EQ(table.find("/interaction_profiles/none"), nullptr);
  EXPECT_EQ(table.bindings_for(100, action_handle(1)), (std::vector<XrPath>{10, 13}));
  EXPECT_EQ(table.actions_bound_to(100, "/user/hand/right/input/grip/pose"),
            (std::vector<XrAction>{action_handle(1), action_handle(2)}));
  EXPECT_TRUE(table.actions_bound_to(300, "/user/hand/right/input/grip/pose").empty());
}

TEST(BindingTable, ErasingAnActionKeepsTheOthers) {
  BindingTable table;
  table.suggest(simple({{action_handle(1), 10, "/a"}, {action_handle(2), 11, "/b"}}));
  table.erase_action(action_handle(1));
  EXPECT_TRUE(table.bindings_for(100, action_handle(1)).empty());
  EXPECT_EQ(table.bindings_for(100, action_handle(2)), std::vector<XrPath>{11});
}

}  // namespace
}  // namespace cubexr::driver

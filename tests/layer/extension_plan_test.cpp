// Which extensions the layer enables below the application.
#include "driver/extension_plan.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace cubexr::driver {
namespace {

XrInstanceCreateInfo create_info(const std::vector<const char*>& names) {
  XrInstanceCreateInfo info{};
  info.type = XR_TYPE_INSTANCE_CREATE_INFO;
  info.enabledExtensionCount = static_cast<uint32_t>(names.size());
  info.enabledExtensionNames = names.empty() ? nullptr : names.data();
  return info;
}

const std::optional<std::vector<std::string>> kOffered =
    std::vector<std::string>{"XR_MND_headless", "XR_KHR_convert_timespec_time"};

TEST(ExtensionPlan, AddsTheTimeExtensionWhenOfferedAndNotRequested) {
  const std::vector<const char*> names = {"XR_MND_headless"};
  const ExtensionPlan plan = plan_extensions(create_info(names), kOffered);
  EXPECT_TRUE(plan.added_time_extension);
  EXPECT_FALSE(plan.app_enabled_time_extension);
  ASSERT_EQ(plan.names.size(), 2u);
  // The application's own names first, the very same strings.
  EXPECT_EQ(plan.names[0], names[0]);
  EXPECT_STREQ(plan.names[1], "XR_KHR_convert_timespec_time");
}

TEST(ExtensionPlan, AddsToAnEmptyList) {
  const ExtensionPlan plan = plan_extensions(create_info({}), kOffered);
  EXPECT_TRUE(plan.added_time_extension);
  ASSERT_EQ(plan.names.size(), 1u);
}

TEST(ExtensionPlan, LeavesTheAppsListWhenItAskedItself) {
  const std::vector<const char*> names = {"XR_KHR_convert_timespec_time"};
  const ExtensionPlan plan = plan_extensions(create_info(names), kOffered);
  EXPECT_FALSE(plan.added_time_extension);
  EXPECT_TRUE(plan.app_enabled_time_extension);
}

TEST(ExtensionPlan, LeavesTheAppsListWhenNotOffered) {
  const std::vector<const char*> names = {"XR_MND_headless"};
  const ExtensionPlan plan =
      plan_extensions(create_info(names), std::vector<std::string>{"XR_MND_headless"});
  EXPECT_FALSE(plan.added_time_extension);
  EXPECT_FALSE(plan.app_enabled_time_extension);
}

TEST(ExtensionPlan, AddsSpeculativelyWhenTheChainDoesNotSay) {
  const std::vector<const char*> names = {"XR_MND_headless"};
  const ExtensionPlan plan = plan_extensions(create_info(names), std::nullopt);
  EXPECT_TRUE(plan.added_time_extension);
  EXPECT_TRUE(plan.speculative);
  const ExtensionPlan known = plan_extensions(create_info(names), kOffered);
  EXPECT_FALSE(known.speculative);
}

TEST(ExtensionPlan, LeavesAnUnreadableListToTheRuntime) {
  XrInstanceCreateInfo info = create_info({});
  info.enabledExtensionCount = 2;  // and no names
  EXPECT_FALSE(plan_extensions(info, kOffered).added_time_extension);
}

}  // namespace
}  // namespace cubexr::driver

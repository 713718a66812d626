// Nice tick steps, values and labels.
#include "core/plot/nice_ticks.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace cubexr::plot {
namespace {

TEST(NiceTicks, StepIsOneTwoOrFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(nice_step(10.0, 5), 2.0);
  EXPECT_DOUBLE_EQ(nice_step(10.0, 4), 5.0);
  EXPECT_DOUBLE_EQ(nice_step(1.0, 4), 0.5);
  EXPECT_DOUBLE_EQ(nice_step(0.37, 5), 0.1);
  EXPECT_DOUBLE_EQ(nice_step(120.0, 12), 10.0);  // exactly on a nice step: kept, not doubled
  EXPECT_DOUBLE_EQ(nice_step(0.0, 5), 1.0);
  EXPECT_DOUBLE_EQ(nice_step(-3.0, 5), 1.0);
}

TEST(NiceTicks, NextStep) {
  EXPECT_DOUBLE_EQ(next_nice_step(1.0), 2.0);
  EXPECT_DOUBLE_EQ(next_nice_step(2.0), 5.0);
  EXPECT_DOUBLE_EQ(next_nice_step(5.0), 10.0);
  EXPECT_NEAR(next_nice_step(0.1), 0.2, 1e-15);
  EXPECT_NEAR(next_nice_step(0.05), 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(next_nice_step(200.0), 500.0);
}

TEST(NiceTicks, ValuesAreTheMultiplesInsideTheRange) {
  const std::vector<double> v = tick_values(-0.05, 1.05, 0.2);
  ASSERT_EQ(v.size(), 6u);
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(v[i], 0.2 * static_cast<double>(i), 1e-12);
  EXPECT_EQ(std::signbit(v[0]), false);  // no "-0"
  // Limits that land on a multiple up to rounding keep it.
  EXPECT_EQ(tick_values(0.1 + 0.2, 0.9, 0.3).size(), 3u);
  EXPECT_TRUE(tick_values(1.0, 0.0, 0.1).empty());
  EXPECT_LE(tick_values(0.0, 1e9, 1.0).size(), 1000u);
}

TEST(NiceTicks, LabelsHaveTheDecimalsOfTheStep) {
  EXPECT_EQ(format_tick(0.25, 0.05), "0.25");
  EXPECT_EQ(format_tick(0.4, 0.2), "0.4");
  EXPECT_EQ(format_tick(120.0, 10.0), "120");
  EXPECT_EQ(format_tick(3.0, 1.0), "3");
  EXPECT_EQ(format_tick(-1.5, 0.5), "-1.5");
  EXPECT_EQ(format_tick(0.0, 0.001), "0.000");
  EXPECT_EQ(format_tick(2.5e6, 5e5), "2.5e+06");
  EXPECT_EQ(format_tick(3e-8, 1e-8), "3e-08");
  EXPECT_EQ(format_tick(1000500.0, 500.0), "1.0005e+06");
  EXPECT_EQ(format_tick(0.0, 1e-8), "0");
}

}  // namespace
}  // namespace cubexr::plot

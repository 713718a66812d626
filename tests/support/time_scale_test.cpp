// tests/support/time_scale.hpp: the factor that scales the margins of wall-clock bounds.
#include "tests/support/time_scale.hpp"

#include <gtest/gtest.h>

#include <chrono>

#include "tests/support/scoped_env.hpp"

namespace cubexr::test {
namespace {

using namespace std::chrono_literals;

TEST(TimeScale, ParsesAFactorOfAtLeastOne) {
  EXPECT_EQ(parse_time_scale(nullptr), 1.0);
  EXPECT_EQ(parse_time_scale(""), 1.0);
  EXPECT_EQ(parse_time_scale("4"), 4.0);
  EXPECT_EQ(parse_time_scale("2.5"), 2.5);
  EXPECT_EQ(parse_time_scale("1"), 1.0);
  // Invalid: not a number, trailing text, not finite, below 1 (a scale never tightens a bound).
  EXPECT_EQ(parse_time_scale("fast"), 1.0);
  EXPECT_EQ(parse_time_scale("4x"), 1.0);
  EXPECT_EQ(parse_time_scale("inf"), 1.0);
  EXPECT_EQ(parse_time_scale("nan"), 1.0);
  EXPECT_EQ(parse_time_scale("0.5"), 1.0);
  EXPECT_EQ(parse_time_scale("-3"), 1.0);
}

TEST(TimeScale, ScalesMarginsFromTheEnvironment) {
  ScopedEnv env;
  env.set("CUBEXR_TEST_TIME_SCALE", std::nullopt);
  EXPECT_EQ(time_scale(), 1.0);
  EXPECT_EQ(scaled(250ms), 250ms);
  env.set("CUBEXR_TEST_TIME_SCALE", "4");
  EXPECT_EQ(time_scale(), 4.0);
  EXPECT_EQ(scaled(250ms), 1000ms);
  EXPECT_EQ(scaled(2s), 8s);
  EXPECT_DOUBLE_EQ(scaled(0.15), 0.6);
  env.set("CUBEXR_TEST_TIME_SCALE", "1.5");
  EXPECT_EQ(scaled(std::chrono::milliseconds(3)), std::chrono::milliseconds(5));  // rounded up
  env.set("CUBEXR_TEST_TIME_SCALE", "bogus");
  EXPECT_EQ(scaled(250ms), 250ms);
}

TEST(TimeScale, EventuallyReturnsAsSoonAsThePredicateHoldsAndFalseWhenItNeverDoes) {
  ScopedEnv env;
  env.set("CUBEXR_TEST_TIME_SCALE", std::nullopt);
  int calls = 0;
  EXPECT_TRUE(eventually([&] { return ++calls >= 3; }, 10s, 0ms));
  EXPECT_EQ(calls, 3);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(eventually([] { return false; }, 30ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 30ms);  // it waited its timeout
}

}  // namespace
}  // namespace cubexr::test

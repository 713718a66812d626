#include "core/fusion/accel_bias_buffer.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace cubexr::fusion {
namespace {

TEST(AccelBiasBuffer, RejectsZeroCapacity) {
  EXPECT_THROW(AccelBiasBuffer(0), std::invalid_argument);
}

TEST(AccelBiasBuffer, FullOnlyAtCapacityAndMeanOfSamples) {
  AccelBiasBuffer buffer(4);
  EXPECT_TRUE(buffer.empty());
  EXPECT_EQ(buffer.capacity(), 4u);
  EXPECT_TRUE(buffer.mean().isZero());
  EXPECT_FALSE(buffer.push({1.0, 0.0, -2.0}));
  EXPECT_FALSE(buffer.push({2.0, 1.0, -2.0}));
  EXPECT_EQ(buffer.size(), 2u);
  EXPECT_TRUE(buffer.mean().isApprox(Eigen::Vector3d(1.5, 0.5, -2.0)));
  EXPECT_FALSE(buffer.push({3.0, 2.0, -2.0}));
  EXPECT_TRUE(buffer.push({4.0, 3.0, -2.0}));
  EXPECT_TRUE(buffer.full());
  EXPECT_TRUE(buffer.mean().isApprox(Eigen::Vector3d(2.5, 1.5, -2.0)));
}

TEST(AccelBiasBuffer, CircularOverwritesTheOldest) {
  AccelBiasBuffer buffer(3);
  for (double x : {1.0, 2.0, 3.0, 10.0}) buffer.push({x, 0.0, 0.0});
  EXPECT_EQ(buffer.size(), 3u);
  // 1 was overwritten: (2 + 3 + 10) / 3.
  EXPECT_NEAR(buffer.mean().x(), 5.0, 1e-12);
  buffer.push({20.0, 0.0, 0.0});  // overwrites 2
  EXPECT_NEAR(buffer.mean().x(), 11.0, 1e-12);
}

TEST(AccelBiasBuffer, ClearStartsOver) {
  AccelBiasBuffer buffer(2);
  buffer.push({5.0, 5.0, 5.0});
  buffer.push({7.0, 7.0, 7.0});
  buffer.clear();
  EXPECT_TRUE(buffer.empty());
  EXPECT_EQ(buffer.capacity(), 2u);
  EXPECT_FALSE(buffer.push({1.0, 2.0, 3.0}));
  EXPECT_TRUE(buffer.mean().isApprox(Eigen::Vector3d(1.0, 2.0, 3.0)));
}

TEST(AccelBiasBuffer, IgnoresNonFiniteSamples) {
  AccelBiasBuffer buffer(2);
  buffer.push({1.0, 1.0, 1.0});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(buffer.push({nan, 0.0, 0.0}));
  EXPECT_FALSE(buffer.push({0.0, inf, 0.0}));
  EXPECT_EQ(buffer.size(), 1u);
  EXPECT_TRUE(buffer.mean().isApprox(Eigen::Vector3d(1.0, 1.0, 1.0)));
}

}  // namespace
}  // namespace cubexr::fusion

#include "core/sim/grip_profile.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cubexr::sim {
namespace {

TEST(GripProfile, NoneIsZero) {
  const GripProfile grip = GripProfile::from_name("none", {}, 1);
  for (int c = 0; c < 3; ++c) {
    for (double t = -1.0; t < 30.0; t += 0.013) EXPECT_EQ(grip.force_n(c, t), 0.0);
  }
}

TEST(GripProfile, ConstantIsTheConfiguredForce) {
  GripProfile::Params p;
  p.constant_force_n = 7.5;
  const GripProfile grip = GripProfile::from_name("constant", p, 1);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(grip.force_n(c, 12.3), 7.5);
}

TEST(GripProfile, SqueezeCyclesBetweenReleaseAndARandomPeak) {
  const GripProfile::Params p;
  const GripProfile grip(GripProfile::Kind::kSqueeze, p, 5);
  double overall_min_peak = 1e9, overall_max_peak = 0.0;
  for (int slot = 0; slot < 40; ++slot) {
    for (int c = 0; c < 3; ++c) {
      double peak = 0.0, released_s = 0.0, held_s = 0.0, last = grip.force_n(c, slot * p.slot_s);
      for (double t = slot * p.slot_s; t < (slot + 1) * p.slot_s; t += 1e-3) {
        const double f = grip.force_n(c, t);
        EXPECT_GE(f, 0.0);
        EXPECT_LE(f, p.peak_max_n);
        EXPECT_LT(std::abs(f - last), 0.2) << "jump at " << t;  // ramps, no steps
        last = f;
        peak = std::max(peak, f);
        if (f == 0.0) released_s += 1e-3;
        if (f == peak && f > 0.0) held_s += 1e-3;
      }
      EXPECT_GE(peak, p.peak_min_n) << "slot " << slot;
      EXPECT_GT(released_s, p.slot_s - p.rise_max_s - p.hold_max_s - p.release_max_s - 0.01);
      EXPECT_GT(held_s, p.hold_min_s - 0.01);
      overall_min_peak = std::min(overall_min_peak, peak);
      overall_max_peak = std::max(overall_max_peak, peak);
    }
  }
  // Random peaks spread over 2-15 N.
  EXPECT_LT(overall_min_peak, 4.0);
  EXPECT_GT(overall_max_peak, 13.0);
}

TEST(GripProfile, SqueezeIsSeededAndAPureFunctionOfTime) {
  const GripProfile a(GripProfile::Kind::kSqueeze, {}, 9);
  const GripProfile b(GripProfile::Kind::kSqueeze, {}, 9);
  const GripProfile c(GripProfile::Kind::kSqueeze, {}, 10);
  int differs = 0, channels_differ = 0;
  for (double t = 50.0; t > 0.0; t -= 0.037) {  // backwards on purpose
    EXPECT_EQ(a.force_n(1, t), b.force_n(1, t));
    differs += a.force_n(1, t) != c.force_n(1, t);
    channels_differ += a.force_n(0, t) != a.force_n(2, t);
  }
  EXPECT_GT(differs, 100);
  EXPECT_GT(channels_differ, 100);
}

TEST(GripProfile, RejectsBadNamesChannelsAndParams) {
  try {
    GripProfile::from_name("crush", {}, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("crush"), std::string::npos);
    for (std::string_view name : GripProfile::names()) {
      EXPECT_NE(message.find(std::string(name)), std::string::npos) << message;
    }
  }
  const GripProfile grip(GripProfile::Kind::kSqueeze, {}, 1);
  EXPECT_THROW(grip.force_n(3, 0.0), std::out_of_range);
  EXPECT_THROW(grip.force_n(-1, 0.0), std::out_of_range);
  GripProfile::Params p;
  p.hold_max_s = 10.0;  // longer than a slot
  EXPECT_THROW(GripProfile(GripProfile::Kind::kSqueeze, p, 1), std::invalid_argument);
  p = {};
  p.peak_min_n = 20.0;
  EXPECT_THROW(GripProfile(GripProfile::Kind::kSqueeze, p, 1), std::invalid_argument);
}

TEST(GripProfile, ScriptedSharesTheTotalEvenlyAndEasesBetweenKeys) {
  const GripProfile grip =
      GripProfile::scripted({{1.0, 0.0}, {1.2, 12.0}, {2.0, 12.0}, {2.3, 0.0}}, {});
  EXPECT_EQ(grip.kind(), GripProfile::Kind::kScripted);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(grip.force_n(c, -5.0), 0.0);  // holds the first key before it
    EXPECT_EQ(grip.force_n(c, 1.0), 0.0);
    EXPECT_NEAR(grip.force_n(c, 1.1), 2.0, 1e-12);  // half way up: 6 N in all, 2 N each
    EXPECT_EQ(grip.force_n(c, 1.2), 4.0);
    EXPECT_EQ(grip.force_n(c, 1.7), 4.0);
    EXPECT_EQ(grip.force_n(c, 9.0), 0.0);
  }
  // C^1: no slope at the keys, monotone between them.
  EXPECT_NEAR(grip.force_n(0, 1.2 - 1e-6), 4.0, 1e-9);
  double last = 0.0;
  for (double t = 1.0; t <= 1.2; t += 0.001) {
    EXPECT_GE(grip.force_n(1, t), last - 1e-12);
    last = grip.force_n(1, t);
  }
  EXPECT_THROW(grip.force_n(3, 0.0), std::out_of_range);
}

TEST(GripProfile, ScriptedRejectsBadKeys) {
  EXPECT_THROW(GripProfile::scripted({}, {}), std::invalid_argument);
  EXPECT_THROW(GripProfile::scripted({{1.0, 1.0}, {1.0, 2.0}}, {}), std::invalid_argument);
  EXPECT_THROW(GripProfile::scripted({{1.0, -1.0}}, {}), std::invalid_argument);
  EXPECT_THROW(GripProfile::scripted({{std::nan(""), 1.0}}, {}), std::invalid_argument);
  EXPECT_THROW(GripProfile(GripProfile::Kind::kScripted, {}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::sim

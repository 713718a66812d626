// The FSR divider inverse: exact against the forward equation, open / saturated / invalid ends.
#include "core/force/fsr_divider.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace cubexr::force {
namespace {

TEST(FsrDivider, InverseOfTheDividerEquationIsExact) {
  const FsrDivider divider;
  for (const double r : {300.0, 1e3, 6.9e3, 10e3, 27.6e3, 100e3, 1e6}) {
    // Forward by hand (Fig. 4.6: V across R_M), then back.
    const double v = 3.3 * 10e3 / (10e3 + r);
    EXPECT_NEAR(divider.resistance_ohm(v) / r, 1.0, 1e-12) << r;
    EXPECT_NEAR(divider.voltage_v(r), v, 1e-15);
    EXPECT_EQ(divider.classify(v), FsrDivider::Reading::kNormal);
  }
  // Voltage rises with force, i.e. falls with resistance.
  EXPECT_GT(divider.voltage_v(1e3), divider.voltage_v(10e3));
}

TEST(FsrDivider, OpenSaturatedAndInvalidEnds) {
  const FsrDivider divider;
  EXPECT_EQ(divider.classify(0.0), FsrDivider::Reading::kOpen);
  EXPECT_EQ(divider.classify(0.005), FsrDivider::Reading::kOpen);
  EXPECT_TRUE(std::isinf(divider.resistance_ohm(0.0)));
  EXPECT_GT(divider.resistance_ohm(0.0), 0.0);
  EXPECT_EQ(divider.classify(3.3), FsrDivider::Reading::kSaturated);
  EXPECT_EQ(divider.resistance_ohm(3.3), 0.0);
  EXPECT_EQ(divider.resistance_ohm(3.4), 0.0);
  EXPECT_EQ(divider.classify(std::numeric_limits<double>::quiet_NaN()),
            FsrDivider::Reading::kInvalid);
  EXPECT_TRUE(std::isnan(divider.resistance_ohm(-0.1)));
  EXPECT_EQ(divider.voltage_v(std::numeric_limits<double>::infinity()), 0.0);
}

TEST(FsrDivider, ParamsFromTheHello) {
  const FsrDividerParams p = divider_params_from_hello(3000, 4700);
  EXPECT_DOUBLE_EQ(p.vcc_v, 3.0);
  EXPECT_DOUBLE_EQ(p.r_m_ohm, 4700.0);
  const FsrDivider divider(p);
  EXPECT_NEAR(divider.resistance_ohm(3.0 * 4700 / (4700 + 2000.0)), 2000.0, 1e-9);
  // Zero fields (unknown) keep the fallback.
  const FsrDividerParams kept = divider_params_from_hello(0, 0);
  EXPECT_EQ(kept.vcc_v, 3.3);
  EXPECT_EQ(kept.r_m_ohm, 10e3);
  FsrDividerParams bad;
  bad.open_v = 5.0;
  EXPECT_THROW(FsrDivider{bad}, std::invalid_argument);
  bad = FsrDividerParams{};
  bad.r_m_ohm = 0;
  EXPECT_THROW(FsrDivider{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::force

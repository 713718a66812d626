// The FSR power law and its log-log fit.
#include "core/force/fsr_calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace cubexr::force {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(FsrCalibration, PowerLawBothWays) {
  const FsrCalibration cal;
  for (const double f : {0.3, 1.0, 2.5, 10.0, 20.0}) {
    EXPECT_NEAR(cal.force_n(cal.resistance_ohm(f)) / f, 1.0, 1e-12) << f;
  }
  EXPECT_NEAR(cal.resistance_ohm(1.0), cal.params().k_ohm, 1e-9);
  // Above the zero threshold (and open): no force; shorted: the maximum.
  EXPECT_EQ(cal.force_n(cal.params().zero_ohm), 0.0);
  EXPECT_EQ(cal.force_n(kInf), 0.0);
  EXPECT_EQ(cal.force_n(0.0), cal.params().max_force_n);
  EXPECT_EQ(cal.force_n(1.0), cal.params().max_force_n);  // (6892/1)^(1/0.86) N is clamped
  EXPECT_TRUE(std::isnan(cal.force_n(-1.0)));
  EXPECT_TRUE(std::isnan(cal.force_n(std::numeric_limits<double>::quiet_NaN())));
  // The default zero threshold sits above R at the 0.2 N actuation force.
  EXPECT_GT(cal.params().zero_ohm, cal.resistance_ohm(0.2));
  FsrCalibrationParams bad;
  bad.exponent = 0;
  EXPECT_THROW(FsrCalibration{bad}, std::invalid_argument);
}

TEST(FsrFit, TheDataSheetPointsGiveTheDefaults) {
  // FSR 400 series curve points (the defaults' source): 0.2 N 30 k, 1 N 6 k, 10 N 1 k.
  const std::vector<FsrCalibrationPoint> points{{0.2, 30e3}, {1.0, 6e3}, {10.0, 1e3}};
  const FsrFit fit = fit_fsr_calibration(points);
  const FsrCalibrationParams defaults;
  EXPECT_NEAR(fit.params.k_ohm / defaults.k_ohm, 1.0, 1e-3);
  EXPECT_NEAR(fit.params.exponent, defaults.exponent, 1e-3);
  EXPECT_NEAR(fit.params.zero_ohm / defaults.zero_ohm, 1.0, 0.01);
  EXPECT_EQ(fit.points, 3u);
  EXPECT_EQ(fit.forces, 3u);
  EXPECT_GT(fit.residual, 0.0);  // three points are not exactly on one line
}

TEST(FsrFit, RecoversKAndExponentFromNoisyPoints) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.03);  // 3 % resistance scatter
  for (const auto& [k, n] :
       std::vector<std::pair<double, double>>{{6500.0, 0.80}, {7300.0, 0.92}}) {
    std::vector<FsrCalibrationPoint> points;
    for (const double f : {0.5, 1.0, 2.0, 5.0, 10.0, 15.0}) {
      for (int repeat = 0; repeat < 5; ++repeat) {
        points.push_back({f, k * std::pow(f, -n) * std::exp(noise(rng))});
      }
    }
    points.push_back({0.0, kInf});  // unloaded: open
    const FsrFit fit = fit_fsr_calibration(points);
    // 30 points with 3 % scatter over a 30:1 force span: k within 2 %, n within 0.02.
    EXPECT_NEAR(fit.params.k_ohm / k, 1.0, 0.02) << k;
    EXPECT_NEAR(fit.params.exponent, n, 0.02) << n;
    EXPECT_GT(fit.residual, 0.02);
    EXPECT_LT(fit.residual, 0.04);
    EXPECT_EQ(fit.points, 30u);
    EXPECT_EQ(fit.forces, 6u);
    // Zero threshold: 3x the fitted R at 0.2 N (the unloaded reading is open).
    EXPECT_NEAR(fit.params.zero_ohm, 3.0 * fit.params.k_ohm * std::pow(0.2, -fit.params.exponent),
                1e-6 * fit.params.zero_ohm);
  }
}

TEST(FsrFit, AnUnloadedReadingBelowTheMarginLowersTheZeroThreshold) {
  const std::vector<FsrCalibrationPoint> points{
      {1.0, 7000.0}, {10.0, 7000.0 * std::pow(10.0, -0.86)}, {0.0, 60e3}};
  const FsrFit fit = fit_fsr_calibration(points);
  const double r_act = fit.params.k_ohm * std::pow(0.2, -fit.params.exponent);
  EXPECT_NEAR(fit.params.zero_ohm, std::sqrt(r_act * 60e3), 1e-6 * fit.params.zero_ohm);
  EXPECT_EQ(FsrCalibration(fit.params).force_n(60e3), 0.0);
}

void expect_fit_error(const std::vector<FsrCalibrationPoint>& points, const std::string& text) {
  try {
    fit_fsr_calibration(points);
    FAIL() << "expected an error containing " << text;
  } catch (const FsrFitError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(FsrFit, ErrorsForTooFewLoadsAndBadPoints) {
  expect_fit_error({}, "at least 2");
  expect_fit_error({{5.0, 1500.0}, {5.0, 1510.0}, {0.0, kInf}}, "at least 2");  // one distinct load
  expect_fit_error({{2.0, kInf}, {5.0, 1500.0}}, "point 0 (2 N)");              // loaded but open
  expect_fit_error({{2.0, 3000.0}, {5.0, 0.0}}, "shorted");
  expect_fit_error({{-1.0, 3000.0}, {5.0, 1500.0}}, "force >= 0");
  expect_fit_error({{2.0, 1000.0}, {5.0, 3000.0}}, "positive exponent");  // rises with load
  expect_fit_error({{2.0, 3000.0}, {5.0, 1500.0}, {0.0, 2000.0}}, "preloaded");
}

}  // namespace
}  // namespace cubexr::force

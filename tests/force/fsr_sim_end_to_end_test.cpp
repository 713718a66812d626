// End to end against the simulator's own FSR-406 model (core/sim/fsr_model.hpp, each sensor with
// its drawn +-6 % k): known loads -> simulated divider voltages (optionally through the simulated
// A0 ADC) -> this library's divider inverse and fit -> forces back within a few percent. Also
// shows that without the fit (data-sheet defaults) the error is the part-to-part spread.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/force/fsr_calibration.hpp"
#include "core/force/fsr_divider.hpp"
#include "core/force/grip_force.hpp"
#include "core/sim/a0_adc.hpp"
#include "core/sim/fsr_model.hpp"

namespace cubexr::force {
namespace {

const std::vector<double> kLoads{0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0};

// Worst relative force error over 0.5..15 N of `cal` reading `sensor` through `volts_of`.
template <typename VoltsOf>
double worst_error(const FsrCalibration& cal, const FsrDivider& divider, VoltsOf volts_of) {
  double worst = 0.0;
  for (double f = 0.5; f <= 15.0; f *= 1.25) {
    const double estimate = cal.force_n(divider.resistance_ohm(volts_of(f)));
    worst = std::max(worst, std::abs(estimate - f) / f);
  }
  return worst;
}

TEST(FsrSimEndToEnd, FitOfExactSimulatedVoltagesRecoversTheForces) {
  const FsrDivider divider;
  double worst_default = 0.0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const sim::FsrModel sensor(sim::FsrModel::Params{}, seed);
    std::vector<FsrCalibrationPoint> points;
    for (const double f : kLoads)
      points.push_back({f, divider.resistance_ohm(sensor.voltage_v(f))});
    const FsrFit fit = fit_fsr_calibration(points);
    EXPECT_NEAR(fit.params.k_ohm / sensor.k_ohm(), 1.0, 1e-6) << seed;
    EXPECT_LT(fit.residual, 1e-9);
    const auto volts = [&](double f) { return sensor.voltage_v(f); };
    EXPECT_LT(worst_error(FsrCalibration(fit.params), divider, volts), 1e-6) << seed;
    // Unloaded: the simulated open sensor reads 0 N.
    EXPECT_EQ(FsrCalibration(fit.params).force_n(divider.resistance_ohm(sensor.voltage_v(0.0))),
              0.0);
    worst_default = std::max(worst_default, worst_error(FsrCalibration(), divider, volts));
  }
  // The data-sheet model alone is off by the spread (+-6 % in k is up to ~7 % in force).
  EXPECT_GT(worst_default, 0.02);
}

TEST(FsrSimEndToEnd, FitThroughTheSimulatedAdcIsWithinAFewPercent) {
  const FsrDivider divider;
  const sim::A0Adc adc(sim::A0Adc::Params{}, 11);
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const sim::FsrModel sensor(sim::FsrModel::Params{}, seed);
    // As the CLI does: the mean of the readings over a stable second (here 100 reads) per load.
    const auto mean_volts = [&](double f, double t0) {
      double sum = 0.0;
      for (int i = 0; i < 100; ++i) {
        sum += adc.voltage_from_counts(adc.sample(sensor.voltage_v(f), 0, t0 + 0.01 * i));
      }
      return sum / 100.0;
    };
    std::vector<FsrCalibrationPoint> points;
    double t = 0.0;
    for (const double f : kLoads) {
      points.push_back({f, divider.resistance_ohm(mean_volts(f, t))});
      t += 10.0;
    }
    const FsrFit fit = fit_fsr_calibration(points);
    EXPECT_NEAR(fit.params.k_ohm / sensor.k_ohm(), 1.0, 0.01) << seed;
    EXPECT_NEAR(fit.params.exponent, sim::FsrModel::Params{}.exponent, 0.005) << seed;
    // Reading single ADC samples afterwards (quantisation 3 mV at ~3 V is ~1-2 % of force at
    // 15 N): within 5 % over 0.5..15 N.
    double worst = 0.0;
    const FsrCalibration cal(fit.params);
    for (double f = 0.5; f <= 15.0; f *= 1.25) {
      const double v = adc.voltage_from_counts(adc.sample(sensor.voltage_v(f), 0, 1000.0 + f));
      worst = std::max(worst, std::abs(cal.force_n(divider.resistance_ohm(v)) - f) / f);
    }
    EXPECT_LT(worst, 0.05) << seed;
  }
}

TEST(FsrSimEndToEnd, GripForceOfThreeSimulatedSensors) {
  const FsrDivider divider;
  std::array<FsrCalibrationParams, kForceChannels> fitted{};
  std::vector<sim::FsrModel> sensors;
  for (int c = 0; c < kForceChannels; ++c) {
    sensors.emplace_back(sim::FsrModel::Params{}, static_cast<uint64_t>(40 + c));
    std::vector<FsrCalibrationPoint> points;
    for (const double f : kLoads)
      points.push_back({f, divider.resistance_ohm(sensors.back().voltage_v(f))});
    fitted[static_cast<std::size_t>(c)] = fit_fsr_calibration(points).params;
  }
  GripForce grip(GripForceParams{}, FsrDividerParams{}, fitted);
  const double loads[3] = {2.0, 4.5, 7.0};
  for (int c = 0; c < kForceChannels; ++c) {
    protocol::ForceSample s;
    s.channel = static_cast<uint8_t>(c);
    s.volts = sensors[static_cast<std::size_t>(c)].voltage_v(loads[c]);
    ASSERT_EQ(grip.update(s), GripForce::Update::kAccepted);
  }
  EXPECT_NEAR(grip.output().grip_force_n, 13.5, 13.5 * 1e-6);
  EXPECT_NEAR(grip.output().squeeze, 13.5 / 20.0, 1e-6);
  EXPECT_TRUE(grip.output().click);
}

}  // namespace
}  // namespace cubexr::force

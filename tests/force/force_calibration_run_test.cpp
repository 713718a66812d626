// tools/calibration's ForceCalibrationRun fed with simulated FSR voltages: the steps (channel,
// weight) advance on stable readings, or on confirm() and a stable reading, the fit comes close
// to the simulated sensors' law, and a weight that never settles times out with the reason.
#include "tools/calibration/force_calibration_run.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/sim/fsr_model.hpp"

namespace cubexr::tools::calibration {
namespace {

// Three simulated sensors under a load per channel, sampled at 100 Hz each, with ADC-like
// noise (~1 LSB).
class Rig {
 public:
  Rig() {
    for (uint64_t seed = 1; seed <= 3; ++seed) sensors_.emplace_back(sim::FsrModel::Params{}, seed);
  }
  // One tick: a sample of each channel; the events the run announces go to `events`.
  void tick(ForceCalibrationRun& run, const double (&loads_n)[3],
            std::vector<std::string>* events = nullptr) {
    t_ns_ += 10'000'000;
    for (uint8_t c = 0; c < 3; ++c) {
      protocol::ForceSample s;
      s.host_time_ns = t_ns_;
      s.channel = c;
      s.volts = sensors_[c].voltage_v(loads_n[c]) + noise_(rng_);
      const Progress& p = run.add(s);
      if (events != nullptr && !p.event.empty()) events->push_back(p.event);
    }
  }
  const sim::FsrModel& sensor(int c) const { return sensors_[static_cast<std::size_t>(c)]; }

 private:
  std::vector<sim::FsrModel> sensors_;
  int64_t t_ns_ = 1'000'000'000;
  std::mt19937 rng_{11};
  std::normal_distribution<double> noise_{0.0, 0.003};
};

ForceCalibrationRun::Params two_channels() {
  ForceCalibrationRun::Params params;
  params.channels = {0, 2};
  params.weights_n = {0, 2, 5, 10};
  params.stable_s = 1.0;
  return params;
}

TEST(ForceCalibrationRun, StableReadingsStepThroughAndFitTheSensorsLaw) {
  ForceCalibrationRun run(two_channels());
  ASSERT_EQ(run.steps().size(), 8u);
  EXPECT_EQ(run.steps()[1].prompt, "place 2 N on channel 0");
  EXPECT_EQ(run.steps()[4].prompt, "place 0 N on channel 2");
  EXPECT_EQ(run.progress().steps, 8u);
  Rig rig;
  std::vector<std::string> events;
  // Each step: the weight is on its channel (the others unloaded) until the run moves on.
  while (const ForceCalibrationRun::Step* step = run.current_step()) {
    const std::size_t k = run.progress().step;
    double loads[3] = {0, 0, 0};
    loads[step->channel] = step->weight_n;
    double fraction_max = 0.0;
    for (int i = 0; i < 1000 && run.progress().step == k; ++i) {
      rig.tick(run, loads, &events);
      fraction_max = std::max(fraction_max, run.progress().fraction);
      ASSERT_FALSE(run.progress().time_up);
    }
    ASSERT_EQ(run.progress().step, k + 1) << run.progress().advice;
    EXPECT_GT(fraction_max, 0.5);
  }
  EXPECT_TRUE(run.progress().done);
  ASSERT_EQ(events.size(), 8u);
  EXPECT_EQ(events[1].rfind("  channel 0, 2 N: ", 0), 0u) << events[1];
  // After a channel's last weight, with several channels: take it off.
  EXPECT_NE(events[3].find("\nremove the weight from channel 0"), std::string::npos) << events[3];
  ASSERT_EQ(run.readings().size(), 8u);

  force::ForceCalibration calibration;
  const Result result = run.finish(calibration);
  ASSERT_TRUE(result.ok) << result.error;
  for (const int c : {0, 2}) {
    ASSERT_TRUE(calibration.channels[static_cast<std::size_t>(c)].has_value());
    const force::FsrCalibration fitted(calibration.channels[static_cast<std::size_t>(c)]->params);
    for (const double f : {1.0, 3.0, 8.0}) {
      EXPECT_NEAR(fitted.force_n(rig.sensor(c).resistance_ohm(f)), f, 0.05 * f) << c << " " << f;
    }
    EXPECT_NEAR(fitted.params().exponent, rig.sensor(c).params().exponent, 0.03);
  }
  EXPECT_FALSE(calibration.channels[1].has_value());  // not calibrated: left alone
  // A fit line and four reading lines a channel.
  ASSERT_EQ(result.lines.size(), 10u);
  EXPECT_EQ(result.lines[0].rfind("channel 0: k = ", 0), 0u) << result.lines[0];
  EXPECT_EQ(result.lines[5].rfind("channel 2: k = ", 0), 0u) << result.lines[5];
  ASSERT_FALSE(result.plot.empty());
  EXPECT_EQ(result.plot.type(), CV_8UC3);
}

TEST(ForceCalibrationRun, WithoutConfirmAnUnchangedLevelDoesNotCount) {
  ForceCalibrationRun::Params params = two_channels();
  params.channels = {1};
  params.weights_n = {5, 10};
  ForceCalibrationRun run(params);
  Rig rig;
  const double five[3] = {0, 5, 0};
  for (int i = 0; i < 300 && run.progress().step == 0; ++i) rig.tick(run, five);
  ASSERT_EQ(run.progress().step, 1u);
  // Still 5 N: the 10 N step waits for the level to change.
  for (int i = 0; i < 500; ++i) rig.tick(run, five);
  EXPECT_EQ(run.progress().step, 1u);
  EXPECT_NE(run.progress().advice.find("has not changed"), std::string::npos)
      << run.progress().advice;
  const double ten[3] = {0, 10, 0};
  for (int i = 0; i < 300 && run.progress().step == 1; ++i) rig.tick(run, ten);
  EXPECT_TRUE(run.progress().done);
}

TEST(ForceCalibrationRun, ConfirmStartsEachStep) {
  ForceCalibrationRun::Params params = two_channels();
  params.channels = {0};
  params.weights_n = {5, 5};  // a repeat: no level change needed with confirmation anyway
  params.wait_for_confirm = true;
  ForceCalibrationRun run(params);
  Rig rig;
  const double five[3] = {5, 0, 0};
  for (int i = 0; i < 500; ++i) rig.tick(run, five);
  EXPECT_EQ(run.progress().step, 0u);  // not confirmed: nothing recorded
  EXPECT_EQ(run.progress().fraction, 0.0);
  EXPECT_NE(run.progress().advice.find("place 5 N on channel 0, then confirm"), std::string::npos)
      << run.progress().advice;
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_FALSE(run.confirmed());
    run.confirm();
    for (int i = 0; i < 300 && run.progress().step == k; ++i) rig.tick(run, five);
    EXPECT_EQ(run.progress().step, k + 1);
  }
  EXPECT_TRUE(run.progress().done);
  force::ForceCalibration calibration;
  const Result result = run.finish(calibration);
  // One distinct load: the fit refuses, with the channel named.
  EXPECT_FALSE(result.ok);
  EXPECT_EQ(result.error.rfind("channel 0: ", 0), 0u) << result.error;
  EXPECT_NE(result.error.find("at least 2"), std::string::npos) << result.error;
}

TEST(ForceCalibrationRun, AWeightThatNeverSettlesTimesOut) {
  ForceCalibrationRun::Params params = two_channels();
  params.channels = {0};
  params.weight_timeout_s = 5.0;
  ForceCalibrationRun run(params);
  protocol::ForceSample s;
  s.channel = 0;
  for (int i = 0; i < 1000 && !run.progress().time_up; ++i) {
    s.host_time_ns = int64_t{10'000'000} * i;
    s.volts = 1.0 + 0.3 * (i % 2);  // wobbling far beyond the tolerance
    run.add(s);
  }
  EXPECT_TRUE(run.progress().time_up);
  EXPECT_EQ(run.failure(), "channel 0, 0 N: no stable reading within 5 s");
  force::ForceCalibration calibration;
  const Result result = run.finish(calibration);
  EXPECT_FALSE(result.ok);
  EXPECT_EQ(result.error, run.failure());
}

TEST(ForceCalibrationRun, OfflineReadingsAndBadParams) {
  ForceCalibrationRun::Params params;
  params.skip_missing_channels = true;
  ForceCalibrationRun run(params);
  EXPECT_TRUE(run.progress().done);  // no weights: no live steps
  const sim::FsrModel sensor(sim::FsrModel::Params{}, 4);
  for (const double f : {0.0, 1.0, 4.0, 9.0}) run.add_recorded({1, f, sensor.voltage_v(f)});
  force::ForceCalibration calibration;
  const Result result = run.finish(calibration);
  ASSERT_TRUE(result.ok) << result.error;
  EXPECT_EQ(result.lines.size(), 5u);  // channel 1 only; 0 and 2 are not in the recording
  ASSERT_TRUE(calibration.channels[1].has_value());
  EXPECT_NEAR(calibration.channels[1]->params.k_ohm, sensor.k_ohm(), 0.02 * sensor.k_ohm());

  ForceCalibrationRun empty(params);
  EXPECT_EQ(empty.finish(calibration).error, "no readings of channels 0..2");
  params.skip_missing_channels = false;
  ForceCalibrationRun strict(params);
  EXPECT_EQ(strict.finish(calibration).error, "channel 0: no readings");

  ForceCalibrationRun::Params bad;
  bad.channels = {3};
  EXPECT_THROW(ForceCalibrationRun{bad}, std::invalid_argument);
  bad.channels = {0};
  bad.weights_n = {-1.0};
  EXPECT_THROW(ForceCalibrationRun{bad}, std::invalid_argument);
  bad.weights_n = {1.0};
  bad.divider.r_m_ohm = 0.0;
  EXPECT_THROW(ForceCalibrationRun{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::tools::calibration

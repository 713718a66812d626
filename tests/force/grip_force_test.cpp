// GripForce: grip force and squeeze, click hysteresis, staleness, rejection of bad samples.
#include "core/force/grip_force.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>

namespace cubexr::force {
namespace {

constexpr int64_t kMs = 1'000'000;

// A sample of `channel` reading `force_n` through the default divider and calibration.
protocol::ForceSample sample_for(int channel, double force_n, int64_t t_ns) {
  const FsrCalibration cal;
  const FsrDivider divider;
  protocol::ForceSample s;
  s.host_time_ns = t_ns;
  s.channel = static_cast<uint8_t>(channel);
  s.volts = divider.voltage_v(cal.resistance_ohm(force_n));
  return s;
}

// All three channels at time t, the grip split over them.
void feed(GripForce& grip, double grip_n, int64_t t_ns) {
  for (int c = 0; c < 3; ++c) {
    ASSERT_EQ(grip.update(sample_for(c, grip_n / 3.0, t_ns)), GripForce::Update::kAccepted);
  }
}

TEST(GripForce, SumsTheChannelsAndNormalises) {
  GripForce grip;
  grip.update(sample_for(0, 2.0, 0));
  grip.update(sample_for(1, 3.0, 0));
  ASSERT_EQ(grip.update(sample_for(2, 5.0, 0)), GripForce::Update::kAccepted);
  const GripForceOutput& out = grip.output();
  EXPECT_NEAR(out.channel_force_n[0], 2.0, 1e-9);
  EXPECT_NEAR(out.channel_force_n[1], 3.0, 1e-9);
  EXPECT_NEAR(out.channel_force_n[2], 5.0, 1e-9);
  EXPECT_NEAR(out.grip_force_n, 10.0, 1e-9);
  EXPECT_NEAR(out.squeeze, 0.5, 1e-9);  // 10 N of the 20 N full scale
  EXPECT_FALSE(out.click);
  EXPECT_EQ(out.force_above_click, 0.0);
  EXPECT_FALSE(out.stale);
  // Untouched (open) channels read 0; the squeeze saturates at 1.
  GripForce second;
  protocol::ForceSample open;
  open.volts = 0.0;
  for (int c = 0; c < 3; ++c) {
    open.channel = static_cast<uint8_t>(c);
    second.update(open);
  }
  EXPECT_EQ(second.output().grip_force_n, 0.0);
  feed(second, 45.0, 1);
  EXPECT_EQ(second.output().squeeze, 1.0);
  EXPECT_EQ(second.output().force_above_click, 1.0);
}

TEST(GripForce, ClickHasHysteresisAndDoesNotChatter) {
  GripForce grip;  // press 0.6 (12 N), release 0.4 (8 N)
  int64_t t = 0;
  feed(grip, 5.0, t);
  EXPECT_FALSE(grip.output().click);
  // Noise around the press threshold: +-0.5 N about 12 N. One press, no releases.
  int transitions = 0;
  bool last = grip.output().click;
  for (int i = 0; i < 200; ++i) {
    t += 10 * kMs;
    feed(grip, 12.0 + ((i % 2) != 0 ? 0.5 : -0.5), t);
    if (grip.output().click != last) ++transitions;
    last = grip.output().click;
  }
  EXPECT_EQ(transitions, 1);
  EXPECT_TRUE(grip.output().click);
  // Noise around the release threshold: still clicked until it goes below 8 N ... then stays off.
  transitions = 0;
  for (int i = 0; i < 100; ++i) {
    t += 10 * kMs;
    feed(grip, 9.0 + ((i % 2) != 0 ? 0.5 : -0.5), t);
    EXPECT_TRUE(grip.output().click);
  }
  for (int i = 0; i < 100; ++i) {
    t += 10 * kMs;
    feed(grip, 8.0 + ((i % 2) != 0 ? 0.5 : -0.5), t);
    if (grip.output().click != last) ++transitions;
    last = grip.output().click;
  }
  EXPECT_EQ(transitions, 1);
  EXPECT_FALSE(grip.output().click);
}

TEST(GripForce, ForceAboveTheClickPointAndChangeTimes) {
  GripForce grip;
  feed(grip, 4.0, 0);
  EXPECT_EQ(grip.output().click_change_ns, 0);
  feed(grip, 16.0, 100 * kMs);  // squeeze 0.8: (0.8 - 0.6) / 0.4 = 0.5
  EXPECT_TRUE(grip.output().click);
  EXPECT_NEAR(grip.output().force_above_click, 0.5, 1e-9);
  EXPECT_EQ(grip.output().click_change_ns, 100 * kMs);
  EXPECT_EQ(grip.output().last_change_ns, 100 * kMs);
  feed(grip, 16.0, 150 * kMs);  // unchanged value: no new change time
  EXPECT_EQ(grip.output().last_change_ns, 100 * kMs);
  feed(grip, 10.0, 200 * kMs);  // 0.5: clicked still, but below the click point
  EXPECT_TRUE(grip.output().click);
  EXPECT_EQ(grip.output().force_above_click, 0.0);
  EXPECT_EQ(grip.output().last_change_ns, 200 * kMs);
  EXPECT_EQ(grip.output().click_change_ns, 100 * kMs);
}

TEST(GripForce, StaleChannelReadsZeroAndMarksTheOutput) {
  GripForce grip;                       // timeout 0.2 s
  EXPECT_TRUE(grip.evaluate(0).stale);  // nothing received yet
  feed(grip, 9.0, 0);
  EXPECT_FALSE(grip.output().stale);
  // Channels 0 and 1 keep reporting, channel 2 stops.
  for (int64_t t = 10 * kMs; t <= 300 * kMs; t += 10 * kMs) {
    grip.update(sample_for(0, 3.0, t));
    grip.update(sample_for(1, 3.0, t));
  }
  const GripForceOutput& out = grip.output();
  EXPECT_TRUE(out.stale);
  EXPECT_TRUE(out.channel_stale[2]);
  EXPECT_FALSE(out.channel_stale[0]);
  EXPECT_EQ(out.channel_force_n[2], 0.0);
  EXPECT_NEAR(out.grip_force_n, 6.0, 1e-9);
  // At 0.19 s after its last sample a channel is still fresh.
  GripForce fresh;
  feed(fresh, 9.0, 0);
  EXPECT_FALSE(fresh.evaluate(190 * kMs).stale);
  EXPECT_TRUE(fresh.evaluate(210 * kMs).stale);
  EXPECT_EQ(fresh.output().grip_force_n, 0.0);
  // Evaluating at an earlier time does not bring it back.
  EXPECT_TRUE(fresh.evaluate(100 * kMs).stale);
  // A new sample revives the channel.
  fresh.update(sample_for(1, 4.0, 300 * kMs));
  EXPECT_FALSE(fresh.output().channel_stale[1]);
  EXPECT_NEAR(fresh.output().channel_force_n[1], 4.0, 1e-9);
}

TEST(GripForce, RejectsBadSamplesWithoutTouchingTheState) {
  GripForce grip;
  feed(grip, 9.0, 100 * kMs);
  const GripForceOutput before = grip.output();
  protocol::ForceSample bad = sample_for(1, 6.0, 110 * kMs);
  bad.volts = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(grip.update(bad), GripForce::Update::kRejected);
  bad.volts = -0.2;
  EXPECT_EQ(grip.update(bad), GripForce::Update::kRejected);
  bad.volts = 3.5;  // above V_cc + 0.1 V
  EXPECT_EQ(grip.update(bad), GripForce::Update::kRejected);
  bad = sample_for(1, 6.0, 110 * kMs);
  bad.channel = 7;
  EXPECT_EQ(grip.update(bad), GripForce::Update::kRejected);
  bad = sample_for(1, 6.0, 50 * kMs);  // older than the channel's last
  EXPECT_EQ(grip.update(bad), GripForce::Update::kRejected);
  EXPECT_EQ(grip.rejected(), 5u);
  const GripForceOutput& after = grip.output();
  EXPECT_EQ(after.grip_force_n, before.grip_force_n);
  EXPECT_EQ(after.channel_force_n, before.channel_force_n);
  EXPECT_EQ(after.time_ns, before.time_ns);
  EXPECT_FALSE(std::isnan(after.squeeze));
  // The auxiliary channel is ignored, not a rejection.
  protocol::ForceSample aux = sample_for(0, 1.0, 120 * kMs);
  aux.channel = 3;
  EXPECT_EQ(grip.update(aux), GripForce::Update::kIgnored);
  EXPECT_EQ(grip.ignored(), 1u);
  EXPECT_EQ(grip.output().grip_force_n, before.grip_force_n);
  // Slightly above V_cc (ADC offset): clamped to the maximum force, accepted.
  protocol::ForceSample high = sample_for(0, 1.0, 130 * kMs);
  high.volts = 3.35;
  EXPECT_EQ(grip.update(high), GripForce::Update::kAccepted);
  EXPECT_EQ(grip.output().channel_force_n[0], FsrCalibrationParams{}.max_force_n);
}

TEST(GripForce, LowPassFollowsAStepWithItsTimeConstant) {
  GripForceParams params;
  params.tau_s = 0.05;
  GripForce grip(params);
  feed(grip, 3.0, 0);
  EXPECT_NEAR(grip.output().grip_force_n, 3.0, 1e-9);  // the first sample initialises
  // A step to 15 N, sampled every 5 ms: after one tau, 1 - 1/e of the step.
  for (int64_t t = 5 * kMs; t <= 50 * kMs; t += 5 * kMs) feed(grip, 15.0, t);
  EXPECT_NEAR(grip.output().grip_force_n, 3.0 + 12.0 * (1.0 - std::exp(-1.0)), 1e-6);
  for (int64_t t = 55 * kMs; t <= 195 * kMs; t += 5 * kMs) feed(grip, 15.0, t);
  EXPECT_NEAR(grip.output().grip_force_n, 15.0, 12.0 * std::exp(-3.8));
}

TEST(GripForce, CalibrationPerChannelAndParameterChecks) {
  GripForce grip;
  FsrCalibrationParams stiff;
  stiff.k_ohm = 2.0 * FsrCalibrationParams{}.k_ohm;
  grip.set_calibration(1, stiff);
  // The same voltage reads more force on the channel whose sensor has the higher k.
  grip.update(sample_for(0, 4.0, 0));
  grip.update(sample_for(1, 4.0, 0));
  EXPECT_NEAR(grip.output().channel_force_n[1] / grip.output().channel_force_n[0],
              std::pow(2.0, 1.0 / stiff.exponent), 1e-9);
  EXPECT_THROW(grip.set_calibration(3, stiff), std::out_of_range);
  GripForceParams bad;
  bad.release_threshold = 0.7;
  EXPECT_THROW(GripForce{bad}, std::invalid_argument);
  bad = GripForceParams{};
  bad.press_threshold = 1.0;
  EXPECT_THROW(GripForce{bad}, std::invalid_argument);
  bad = GripForceParams{};
  bad.timeout_s = 0.0;
  EXPECT_THROW(GripForce{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::force

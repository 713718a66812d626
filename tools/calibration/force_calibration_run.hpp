// A guided calibration of the cube's FSR channels with known loads: one step a channel and weight
// (channels in order, each through all the weights), each waiting for a stable reading of that
// channel's voltage (StableWindow), then the power-law fit R = k F^-n of each channel
// (core/force/fsr_calibration.hpp) into a force::ForceCalibration, with the figures and a plot.
// `cubexr calibrate force` and the studio's calibration panel both run it.
//
// A step starts recording when the user says the weight is on (confirm(), the Enter key), or,
// without confirmation, takes the first stable level that differs from the previous weight's
// (the weight has been changed and settled). The window's mean voltage is converted to a
// resistance with the divider the device reports (hello supply_mv, divider_ohm).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/force/force_calibration_file.hpp"
#include "core/force/fsr_calibration.hpp"
#include "core/force/fsr_divider.hpp"
#include "core/protocol/samples.hpp"
#include "tools/calibration/progress.hpp"
#include "tools/calibration/result.hpp"
#include "tools/calibration/stable_window.hpp"

namespace cubexr::tools::calibration {

class ForceCalibrationRun {
 public:
  struct Params {
    std::vector<int> channels{0, 1, 2};  // in the order calibrated, each 0..2
    std::vector<double> weights_n;       // loads placed on each channel in turn (0 = unloaded)
    // Seconds of stable reading per weight: 3 s averages the ADC noise to ~1 mV.
    double stable_s = 3.0;
    // Each step waits for confirm() before it records (a prompt the user answers); false: it
    // waits for a stable level different from the previous weight's.
    bool wait_for_confirm = false;
    // Seconds of stream per step (from its first reading of the channel) before the run gives up
    // (time_up): a weight that never settles or is never placed.
    double weight_timeout_s = 120.0;
    force::FsrDivider::Params divider;
    // Offline: a channel of `channels` without readings is left out rather than an error (a
    // recording of some of the channels).
    bool skip_missing_channels = false;
    force::FsrFitParams fit;
  };

  // One averaged reading of one channel under one load.
  struct Reading {
    int channel = 0;
    double force_n = 0;
    double volts = 0;
  };

  struct Step {
    int channel = 0;
    double weight_n = 0;
    std::string prompt;  // "place 5 N on channel 0"
  };

  // Throws std::invalid_argument for a bad divider, a channel outside 0..2, a load that is
  // negative or not finite, or stable_s / weight_timeout_s not positive.
  explicit ForceCalibrationRun(const Params& params);

  const std::vector<Step>& steps() const { return steps_; }
  // The step recording now; nullptr when all are done.
  const Step* current_step() const;
  // The weight of the current step is on: start recording it (wait_for_confirm).
  void confirm();
  bool confirmed() const { return confirmed_; }

  // One live sample (any channel; host_time_ns is the time base). Returns the progress, valid
  // until the next call. A recorded reading is announced in progress().event ("  channel 0,
  // 5 N: 1.2345 V", then "remove the weight from channel 0" after a channel's last weight when
  // there are several channels).
  const Progress& add(const protocol::ForceSample& sample);
  // One reading of a recording (offline: no steps, no progress).
  void add_recorded(const Reading& reading) { readings_.push_back(reading); }

  const Progress& progress() const { return progress_; }
  const std::vector<Reading>& readings() const { return readings_; }
  // Why the live run stopped early (a step timed out), else empty.
  const std::string& failure() const { return failure_; }
  const force::FsrDivider& divider() const { return divider_; }
  const Params& params() const { return params_; }

  // Fits every channel of params.channels from the readings so far and, when all succeed,
  // writes them into `calibration` (other channels kept).
  Result finish(force::ForceCalibration& calibration) const;

 private:
  void describe_step();
  void accept(double mean_v);

  Params params_;
  force::FsrDivider divider_;
  std::vector<Step> steps_;
  std::size_t step_ = 0;
  Progress progress_;
  std::vector<Reading> readings_;
  std::string failure_;
  StableWindow window_;
  bool confirmed_ = false;
  bool step_started_ = false;
  int64_t step_start_ns_ = 0;
  bool started_ = false;
  int64_t first_ns_ = 0;
  // The previous weight's level on this channel (a new weight must change it).
  std::optional<double> previous_v_;
};

}  // namespace cubexr::tools::calibration

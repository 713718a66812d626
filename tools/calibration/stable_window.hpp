// Stable-reading detection for the force calibration: one channel's voltage over a sliding window
// of `seconds`, "stable" when max - min over the whole window is within tolerance(mean):
// max(20 mV, 2 % of the level) — ~6 LSB of the A0 input, wider than its noise, narrower than the
// step between two calibration loads. The voltage is averaged rather than the resistance because
// the ADC noise is additive in volts and R(V) is convex: a mean of resistances is biased high.
#pragma once

#include <cstdint>
#include <deque>
#include <utility>

namespace cubexr::tools::calibration {

class StableWindow {
 public:
  explicit StableWindow(double seconds) : seconds_(seconds) {}
  void clear() { samples_.clear(); }
  void add(int64_t t_ns, double volts);
  // The window spans `seconds` (one sample at or before the newest - seconds is kept).
  bool full() const;
  double mean() const;
  bool stable() const;
  // How long the newest readings have stayed within the tolerance of their mean, as a fraction of
  // `seconds` (0..1; 1 when stable()): the progress of a weight settling.
  double stable_fraction() const;
  static double tolerance(double level_v);

 private:
  double seconds_;
  // Sample storage only (the deque allocates a block every few dozen samples, as any store).
  std::deque<std::pair<int64_t, double>> samples_;
};

}  // namespace cubexr::tools::calibration

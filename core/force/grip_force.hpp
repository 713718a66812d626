// The grip of the cube from its three FSR channels: per-channel force, the grip force, a 0..1
// squeeze value with a click, as an OpenXR controller's squeeze/grip input (e.g. the Valve
// Index controller's "force" and "value" + "click").
//
//   F_c     = calibration_c(R_FSR(V_c))        per channel (fsr_divider, fsr_calibration)
//   F_grip  = F_0 + F_1 + F_2
//   squeeze = clamp(F_grip / full_scale_n, 0, 1)
//   click   : set when squeeze >= press, cleared when squeeze <= release (hysteresis)
//   force   = clamp((squeeze - press) / (1 - press), 0, 1) while clicked, else 0
//             (the Index controller's "force above the click point")
//
// Why the sum: the sensors sit on three faces (+x, +y, +z, cube model); a hand squeezing the
// cube presses the faces under the fingers and the palm against each other, and which faces
// carry the load depends on how the cube is held. The sum measures the squeeze whatever the grip
// (a maximum would drop the force on the other faces; a mean would read a third of a one-face
// press). A single pressed face still counts: pressing one face is a push against the fingers on
// the opposite face, which carries the same force.
//
// Samples: one protocol::ForceSample at a time (host clock). Channel 3 (the auxiliary input) is
// not a force and is ignored. A NaN voltage, a voltage below 0 or above V_cc + max_excess_v, an
// unknown channel or a sample older than the channel's last one is rejected and counted; the
// state is unchanged. A channel with no sample for longer than timeout_s reads 0 and marks the
// output stale. Nothing allocates after construction.
#pragma once

#include <array>
#include <cstdint>

#include "core/force/fsr_calibration.hpp"
#include "core/force/fsr_divider.hpp"
#include "core/protocol/samples.hpp"

namespace cubexr::force {

inline constexpr int kForceChannels = 3;

struct GripForceOutput {
  std::array<double, kForceChannels> channel_force_n{};  // 0 while stale
  std::array<bool, kForceChannels> channel_stale{true, true, true};
  double grip_force_n = 0;  // sum of the channels, N
  double squeeze = 0;       // 0..1
  bool click = false;
  double force_above_click = 0;  // 0..1, 0 while not clicked
  bool stale = true;             // some channel is stale (or never reported)
  int64_t time_ns = 0;           // host time this output is for
  int64_t last_change_ns = 0;    // host time the squeeze value or the click last changed
  int64_t click_change_ns = 0;   // host time the click last changed
};

struct GripForceParams {
  // Low-pass time constant of each channel's force (first order); 0 = none. The FSR itself is
  // fast (< 3 ms rise, data sheet); a few tens of ms smooths ADC noise at the cost of lag.
  double tau_s = 0.0;
  // The grip force that reads squeeze = 1. 20 N is the top of the FSR-406's useful range
  // (sensitivity 0.2-20 N, FSR 400 series data sheet; beyond it the resistance flattens and
  // the A0 input's 3.2 V limit is reached near 35 N) and about a firm one-hand squeeze of a
  // 60 mm cube; a relaxed hold is a few N.
  double full_scale_n = 20.0;
  // Click thresholds on the squeeze value: press at 0.6 (12 N, a deliberate squeeze well
  // above holding the cube), release at 0.4 (8 N). The 0.2 gap (4 N) is far wider than the
  // noise (ADC LSB and FSR repeatability, ~2 % of the force), so the click does not chatter.
  double press_threshold = 0.6;
  double release_threshold = 0.4;
  // A channel silent for longer than this reads 0 (the device sends each channel at
  // tens of Hz: 0.2 s is several lost packets).
  double timeout_s = 0.2;
  // Voltages up to V_cc + this are clamped (ADC offset); above they are rejected.
  double max_excess_v = 0.1;
};

class GripForce {
 public:
  using Params = GripForceParams;

  enum class Update : uint8_t { kAccepted, kIgnored, kRejected };

  // Throws std::invalid_argument for parameters out of range (tau_s < 0, full_scale_n <= 0,
  // not 0 <= release < press < 1, timeout_s <= 0, max_excess_v < 0) or an invalid divider or
  // calibration.
  GripForce(const Params& params, const FsrDivider::Params& divider,
            const std::array<FsrCalibration::Params, kForceChannels>& calibrations);
  // Default divider and data-sheet calibration on every channel.
  explicit GripForce(const Params& params = Params{});

  // One sample; then evaluate(sample.host_time_ns).
  Update update(const protocol::ForceSample& sample);
  // The output at `now_ns` (staleness and click updated; time never goes back: an earlier
  // now_ns evaluates at the last time).
  const GripForceOutput& evaluate(int64_t now_ns);
  const GripForceOutput& output() const { return output_; }

  // The divider the device reports (divider_params_from_hello); calibrations per channel.
  void set_divider(const FsrDivider::Params& divider);
  void set_calibration(int channel, const FsrCalibration::Params& calibration);

  uint64_t rejected() const { return rejected_; }
  uint64_t ignored() const { return ignored_; }
  const Params& params() const { return params_; }
  const FsrDivider& divider() const { return divider_; }
  const FsrCalibration& calibration(int channel) const;

 private:
  struct Channel {
    bool seen = false;
    int64_t last_ns = 0;
    double force_n = 0;  // low-passed
  };

  Params params_;
  FsrDivider divider_;
  std::array<FsrCalibration, kForceChannels> calibrations_;
  std::array<Channel, kForceChannels> channels_{};
  GripForceOutput output_;
  bool evaluated_ = false;
  uint64_t rejected_ = 0;
  uint64_t ignored_ = 0;
};

}  // namespace cubexr::force

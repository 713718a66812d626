// What the probe read from OpenXR for one output period, in plain types (no OpenXR headers), so
// that the JSON form is tested on its own.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace cubexr::tools::probe {

// A located pose; each part is empty when OpenXR reports it not valid.
struct PoseSample {
  std::optional<std::array<double, 3>> p;       // metres, in the base space
  std::optional<std::array<double, 4>> q_wxyz;  // Hamilton, w first (CONVENTIONS.md)
};

struct LocationFlags {
  bool orientation_valid = false;
  bool orientation_tracked = false;
  bool position_valid = false;
  bool position_tracked = false;
};

struct ActiveFlags {
  bool grip = false;
  bool aim = false;
  bool squeeze = false;
  bool force = false;
  bool click = false;
  bool select = false;
};

struct ProbeSample {
  int64_t t_ns = 0;                    // XrTime the poses are located at
  double t_host_s = 0.0;               // the same instant on CLOCK_MONOTONIC
  std::optional<std::string> profile;  // the hand's current interaction profile
  std::optional<PoseSample> grip;      // empty when neither part is valid
  std::optional<PoseSample> aim;
  LocationFlags flags;                           // the grip's location flags
  std::optional<std::array<double, 3>> linear;   // m/s, base space
  std::optional<std::array<double, 3>> angular;  // rad/s, base space
  std::optional<float> squeeze;                  // /input/squeeze/value; empty when inactive
  std::optional<float> force;                    // /input/squeeze/force
  std::optional<bool> click;                     // /input/squeeze/click
  std::optional<bool> select;                    // /input/select/click
  ActiveFlags active;
  // --ahead-ms: the grip located that far past t_ns.
  struct Ahead {
    int64_t t_ns = 0;
    double t_host_s = 0.0;
    std::optional<PoseSample> grip;
  };
  std::optional<Ahead> ahead;
};

}  // namespace cubexr::tools::probe

// The state of a guided calibration run after a sample, for a progress bar and its advice (the
// command line's stderr line, the studio's panel).
#pragma once

#include <cstddef>
#include <string>

namespace cubexr::tools::calibration {

struct Progress {
  // Of the current goal, 0..1: gyroscope rest time, magnetometer orientation coverage,
  // accelerometer faces, force: how long the reading has been stable (of the time wanted).
  double fraction = 0.0;
  // What the user should do now, or what the run sees ("at rest", "3/6 faces up (hold still)").
  std::string advice;
  // The goal is reached: stop recording and call finish().
  bool done = false;
  // A time limit passed before the goal: stop recording and call finish() (the IMU runs fit what
  // they have; a force run has failed and finish() says why).
  bool time_up = false;
  // Something that happened at this sample, one or more lines to show once ("position 3
  // recorded"); empty for most samples.
  std::string event;
  // Runs of several steps (force: one a channel and weight): the current one, 0-based, and their
  // count; step == steps when all are done. Single-step runs: 0 of 1.
  std::size_t step = 0;
  std::size_t steps = 1;
  // Seconds since the run's first sample (host clock).
  double elapsed_s = 0.0;
};

}  // namespace cubexr::tools::calibration

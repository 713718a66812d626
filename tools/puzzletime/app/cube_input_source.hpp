// Where PuzzleTime reads the cube from: core's tracker directly (tracker_input.hpp) or OpenXR
// actions through the cubexr layer (openxr_input.hpp). Either gives the game its CubeInput
// (game.hpp): the attitude in a fixed frame, whether it is valid, the grip force and the grip
// "click".
#pragma once

#include <string>
#include <vector>

#include "tools/puzzletime/logic/game.hpp"

namespace cubexr::puzzletime {

class CubeInputSource {
 public:
  virtual ~CubeInputSource() = default;

  // Appends the cube's states since the last call, oldest first, with t_s in seconds of the
  // host's CLOCK_MONOTONIC minus `t0_s` (the front end's origin; the game needs non-decreasing
  // times, which every source keeps). May append nothing (no new data).
  virtual void poll(double t0_s, std::vector<CubeInput>& fresh) = 0;
  // One line for the screen: "cube tracked (camera + IMU)", "waiting for the cube", ...
  virtual std::string status() const = 0;
  // The status is good (the game can be played).
  virtual bool ok() const = 0;
  // What it reads, for the log's "source" and the console: "tracker 127.0.0.1:51730 + camera".
  virtual std::string describe() const = 0;
  // Why it stopped, when it cannot deliver any more (the OpenXR application exited); empty
  // while it works.
  virtual std::string failure() const { return {}; }
};

}  // namespace cubexr::puzzletime

// One line per level played, for the console: tiles placed, attempts, mean time to pose, mean
// pose error at the placing grip, score.
#pragma once

#include <string>

#include "tools/puzzletime/logic/game.hpp"

namespace cubexr::puzzletime {

struct LevelSummary {
  int level = 0;  // 0-based
  std::string name;
  Phase phase = Phase::kCalibrating;  // where it ended
  int bridges = 0;
  int placed = 0;
  int attempts = 0;
  int timeouts = 0;
  double mean_time_to_pose_s = 0.0;  // over the attempts that reached the pose; NaN: none
  double mean_error_deg = 0.0;       // over the placed tiles; NaN: none
  int score = 0;
};

LevelSummary summarise(const Game& game);
// "level 1 (First bridges): complete: 3/3 tiles placed, 3 attempts (0 timed out), mean time to
// pose 1.23 s, mean error 2.1 deg, score 412"
std::string summary_line(const LevelSummary& s);

}  // namespace cubexr::puzzletime

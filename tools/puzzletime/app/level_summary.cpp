#include "tools/puzzletime/app/level_summary.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace cubexr::puzzletime {

LevelSummary summarise(const Game& game) {
  LevelSummary s;
  s.level = game.level_index();
  s.name = game.level().name;
  s.phase = game.phase();
  s.bridges = static_cast<int>(game.level().bridges.size());
  s.placed = game.bridges_placed();
  s.attempts = static_cast<int>(game.attempts().size());
  s.score = game.score();
  double pose_sum = 0.0, error_sum = 0.0;
  int poses = 0, errors = 0;
  for (const Attempt& a : game.attempts()) {
    if (a.outcome == Outcome::kTimeout) ++s.timeouts;
    if (std::isfinite(a.time_to_pose_s)) {
      pose_sum += a.time_to_pose_s;
      ++poses;
    }
    if (a.outcome == Outcome::kPlaced && std::isfinite(a.pose_error_deg)) {
      error_sum += a.pose_error_deg;
      ++errors;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.mean_time_to_pose_s = poses > 0 ? pose_sum / poses : nan;
  s.mean_error_deg = errors > 0 ? error_sum / errors : nan;
  return s;
}

std::string summary_line(const LevelSummary& s) {
  const char* outcome = s.phase == Phase::kLevelComplete ? "complete"
                        : s.phase == Phase::kGameOver    ? "game over"
                                                         : "not finished";
  char pose[32] = "-", error[32] = "-";
  if (std::isfinite(s.mean_time_to_pose_s)) {
    std::snprintf(pose, sizeof pose, "%.2f s", s.mean_time_to_pose_s);
  }
  if (std::isfinite(s.mean_error_deg))
    std::snprintf(error, sizeof error, "%.1f deg", s.mean_error_deg);
  char line[512];
  std::snprintf(line, sizeof line,
                "level %d (%s): %s: %d/%d tiles placed, %d attempts (%d timed out), mean time to "
                "pose %s, mean error %s, score %d",
                s.level + 1, s.name.c_str(), outcome, s.placed, s.bridges, s.attempts, s.timeouts,
                pose, error, s.score);
  return line;
}

}  // namespace cubexr::puzzletime

// One PuzzleTime level being played: a pure state machine fed with the cube's state, frame by
// frame, by a front end that draws what it exposes (the character, the bridge tiles, the target,
// the pose error, the time left). No clock, no I/O: the time is the input's t_s.
//
// Phases:
//   kCalibrating   the player holds the cube as shown and grips once (a rising edge of
//                  grip_click with a valid orientation): that attitude is the neutral pose
//                  (pose_match.hpp) and the level starts.
//   kRunning       the character runs right at the level's speed, up to the edge of the next
//                  obstacle (the centre of the tile before it) or to the last tile.
//   kAtObstacle    it waits at the edge; the obstacle's bridge is current (only it reacts: one
//                  tile at a time) and its time limit runs. A grip (rising edge) inside the
//                  tolerance places the tile; a grip outside it is a wrong grip (counted, no
//                  penalty). Grips while the orientation is not valid are ignored (the tracker
//                  lost the cube: not the player's fault), and so are grips in other phases.
//   kPlacing       the tile settles into the gap (placing_s), then the character runs on.
//   kHurt          the time ran out: the character falls (hole) or is burnt (lava) and a life is
//                  lost (hurt_s); then the same bridge again (a new attempt), or game over.
//   kLevelComplete the character reached the last tile.
//   kGameOver      no lives left.
// Phase changes happen at their exact times (an arrival or a timeout between two inputs is dated
// when it happened, not at the next input), so the outcome does not depend on the frame rate.
// Each finished attempt (placed or timed out) is an Attempt (attempt_log.hpp).
//
// Score: each tile placed earns place_points, plus time_bonus_points times the fraction of the
// time limit left, plus accuracy_bonus_points times (1 - error / tolerance) (rounded).
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <utility>
#include <vector>

#include "tools/puzzletime/logic/attempt_log.hpp"
#include "tools/puzzletime/logic/level.hpp"
#include "tools/puzzletime/logic/pose_match.hpp"

namespace cubexr::puzzletime {

// The cube as the game sees it at one instant.
struct CubeInput {
  double t_s = 0.0;  // non-decreasing (an earlier time is taken as the previous one)
  // The cube's attitude in a fixed reference frame (the tracker's W, or the XR space): any frame,
  // as long as it stays the same through the level (the game uses it relative to the neutral).
  Eigen::Quaterniond q_ref_B = Eigen::Quaterniond::Identity();
  bool orientation_valid = false;
  double grip_force_n = 0.0;  // total over the sensors (logged with a placement)
  // The grip "button" state (grip_click.hpp); its rising edge acts (not a press already held at
  // the first update).
  bool grip_click = false;
};

enum class Phase {
  kCalibrating,
  kRunning,
  kAtObstacle,
  kPlacing,
  kHurt,
  kLevelComplete,
  kGameOver
};
const char* phase_name(Phase phase);

enum class EventKind {
  kNeutralCaptured,
  kBridgeCurrent,  // an attempt starts
  kPoseReached,    // first time inside the tolerance in this attempt
  kTilePlaced,     // attempt ended: placed
  kWrongGrip,
  kTimeout,  // attempt ended: time limit reached, a life lost
  kLevelComplete,
  kGameOver
};
const char* event_name(EventKind kind);

struct GameEvent {
  EventKind kind = EventKind::kNeutralCaptured;
  double t_s = 0.0;
  int bridge = -1;   // the bridge it concerns, or -1
  int attempt = -1;  // kTilePlaced, kTimeout: the index into Game::attempts()
};

class Game {
 public:
  struct Params {
    double placing_s = 0.6;  // the tile's settling animation; the character waits
    double hurt_s = 1.5;     // the fall or burn animation before the next try
    PoseMatcher::Params match;
    int place_points = 100;
    int time_bonus_points = 50;
    int accuracy_bonus_points = 50;
  };

  // `level_index` is the level's place in its file (logged). Throws std::invalid_argument for a
  // level without bridges or negative durations.
  Game(Level level, int level_index, const Params& params);
  Game(Level level, int level_index) : Game(std::move(level), level_index, Params{}) {}

  // Advances the game to in.t_s and applies the input; returns what happened (valid until the
  // next call). Allocates nothing per frame (only when an attempt starts or ends).
  const std::vector<GameEvent>& update(const CubeInput& in);

  // ---- what a front end draws ----
  Phase phase() const { return phase_; }
  const Level& level() const { return level_; }
  int level_index() const { return level_index_; }
  // The character's position along the track, in tiles from the start of tile 0 (tile i spans
  // [i, i + 1); it starts at 0.5).
  double character_x_tiles() const { return x_tiles_; }
  // The current bridge (kAtObstacle, kPlacing, kHurt), else -1.
  int current_bridge() const { return current_; }
  // The first bridge not placed yet (the one to show next), -1 when all are placed.
  int next_bridge() const;
  bool bridge_placed(int bridge) const;
  int bridges_placed() const;
  // The pose error to the next bridge's target (deg), NaN before the neutral pose or without a
  // valid orientation.
  double error_deg() const { return error_deg_; }
  // Inside the current bridge's tolerance (with hysteresis; false when none is current).
  bool inside() const { return inside_; }
  // Of the current bridge's time limit while kAtObstacle; NaN otherwise.
  double time_left_s() const;
  // 0..1 through kPlacing or kHurt; 0 otherwise.
  double phase_progress() const;
  int lives() const { return lives_; }
  int score() const { return score_; }
  bool neutral_captured() const { return neutral_captured_; }
  const Eigen::Quaterniond& q_neutral() const { return q_neutral_; }
  // The cube relative to the neutral pose (the last valid one; identity before the neutral).
  const Eigen::Quaterniond& q_rel() const { return q_rel_; }
  // Seconds since the level started (the neutral grip); 0 before.
  double level_time_s() const;
  const std::vector<Attempt>& attempts() const { return attempts_; }
  const Params& params() const { return params_; }

 private:
  double stop_x(int bridge) const;  // where the character waits for `bridge`; -1: the end
  void advance_to(double t);
  void apply_input(const CubeInput& in, bool click, double t);
  void begin_attempt(int bridge, double t);
  void place(const CubeInput& in, double t);
  void time_out(double t);
  void emit(EventKind kind, double t, int bridge, int attempt = -1);

  Level level_;
  int level_index_;
  Params params_;
  Phase phase_ = Phase::kCalibrating;
  std::vector<char> placed_;
  std::vector<int> tries_;
  std::vector<Attempt> attempts_;
  std::vector<GameEvent> events_;
  PoseMatcher matcher_;
  Attempt attempt_;  // the attempt in progress (kAtObstacle)
  bool started_ = false;
  bool prev_click_ = false;
  bool neutral_captured_ = false;
  bool inside_ = false;
  Eigen::Quaterniond q_neutral_ = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q_rel_ = Eigen::Quaterniond::Identity();
  double t_ = 0.0;            // the last input time
  double clock_ = 0.0;        // how far the phases have been advanced
  double level_start_ = 0.0;  // the neutral grip
  double phase_start_ = 0.0;  // start of kPlacing / kHurt
  double attempt_start_ = 0.0;
  double x_tiles_ = 0.5;
  double error_deg_ = std::numeric_limits<double>::quiet_NaN();
  int current_ = -1;
  int lives_ = 0;
  int score_ = 0;
};

}  // namespace cubexr::puzzletime

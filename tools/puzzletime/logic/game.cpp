#include "tools/puzzletime/logic/game.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace cubexr::puzzletime {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::kCalibrating:
      return "calibrating";
    case Phase::kRunning:
      return "running";
    case Phase::kAtObstacle:
      return "at_obstacle";
    case Phase::kPlacing:
      return "placing";
    case Phase::kHurt:
      return "hurt";
    case Phase::kLevelComplete:
      return "level_complete";
    case Phase::kGameOver:
      return "game_over";
  }
  return "?";
}

const char* event_name(EventKind kind) {
  switch (kind) {
    case EventKind::kNeutralCaptured:
      return "neutral_captured";
    case EventKind::kBridgeCurrent:
      return "bridge_current";
    case EventKind::kPoseReached:
      return "pose_reached";
    case EventKind::kTilePlaced:
      return "tile_placed";
    case EventKind::kWrongGrip:
      return "wrong_grip";
    case EventKind::kTimeout:
      return "timeout";
    case EventKind::kLevelComplete:
      return "level_complete";
    case EventKind::kGameOver:
      return "game_over";
  }
  return "?";
}

Game::Game(Level level, int level_index, const Params& params)
    : level_(std::move(level)), level_index_(level_index), params_(params), matcher_(params.match) {
  if (level_.bridges.empty()) throw std::invalid_argument("Game: the level has no bridges");
  if (!(level_.speed_tiles_s > 0.0) || level_.lives < 1) {
    throw std::invalid_argument("Game: the level needs a positive speed and at least one life");
  }
  if (!(params_.placing_s >= 0.0) || !(params_.hurt_s >= 0.0) ||
      !(params_.match.hysteresis_deg >= 0.0)) {
    throw std::invalid_argument("Game: placing_s, hurt_s and hysteresis_deg must be >= 0");
  }
  for (size_t k = 0; k < level_.bridges.size(); ++k) {
    const Bridge& b = level_.bridges[k];
    if (b.tile < 1 || b.tile + 1 >= static_cast<int>(level_.tiles.size()) ||
        (k > 0 && b.tile <= level_.bridges[k - 1].tile)) {
      throw std::invalid_argument("Game: bridges must lie inside the track, in track order");
    }
  }
  placed_.assign(level_.bridges.size(), 0);
  tries_.assign(level_.bridges.size(), 0);
  lives_ = level_.lives;
  attempts_.reserve(level_.bridges.size() * static_cast<size_t>(1 + level_.lives));
  events_.reserve(16);
}

int Game::next_bridge() const {
  for (size_t k = 0; k < placed_.size(); ++k) {
    if (!placed_[k]) return static_cast<int>(k);
  }
  return -1;
}

bool Game::bridge_placed(int bridge) const {
  return bridge >= 0 && bridge < static_cast<int>(placed_.size()) &&
         placed_[static_cast<size_t>(bridge)] != 0;
}

int Game::bridges_placed() const {
  return static_cast<int>(std::count(placed_.begin(), placed_.end(), 1));
}

double Game::time_left_s() const {
  if (phase_ != Phase::kAtObstacle) return kNaN;
  return std::max(0.0, attempt_start_ + attempt_.time_limit_s - t_);
}

double Game::phase_progress() const {
  const double len = phase_ == Phase::kPlacing ? params_.placing_s
                     : phase_ == Phase::kHurt  ? params_.hurt_s
                                               : 0.0;
  if (len <= 0.0) return 0.0;
  return std::clamp((t_ - phase_start_) / len, 0.0, 1.0);
}

double Game::level_time_s() const {
  return neutral_captured_ ? t_ - level_start_ : 0.0;
}

double Game::stop_x(int bridge) const {
  if (bridge < 0) return static_cast<double>(level_.tiles.size()) - 0.5;
  return level_.bridges[static_cast<size_t>(bridge)].tile - 0.5;
}

void Game::emit(EventKind kind, double t, int bridge, int attempt) {
  events_.push_back({kind, t, bridge, attempt});
}

const std::vector<GameEvent>& Game::update(const CubeInput& in) {
  events_.clear();
  if (!started_) {
    t_ = in.t_s;
    clock_ = in.t_s;
    // A grip already held when the game starts is not a click: only a press the game sees is.
    prev_click_ = in.grip_click;
    started_ = true;
  }
  const double t = std::max(in.t_s, t_);
  const bool click = in.grip_click && !prev_click_;
  prev_click_ = in.grip_click;
  advance_to(t);
  t_ = t;
  apply_input(in, click, t);
  return events_;
}

// The phases that end by themselves, up to t, each change at its own time.
void Game::advance_to(double t) {
  while (true) {
    switch (phase_) {
      case Phase::kRunning: {
        const int next = next_bridge();
        const double stop = stop_x(next);
        const double need_s = (stop - x_tiles_) / level_.speed_tiles_s;
        if (clock_ + need_s > t) {
          x_tiles_ += level_.speed_tiles_s * (t - clock_);
          clock_ = t;
          return;
        }
        x_tiles_ = stop;
        clock_ += need_s;
        if (next < 0) {
          phase_ = Phase::kLevelComplete;
          emit(EventKind::kLevelComplete, clock_, -1);
          return;
        }
        begin_attempt(next, clock_);
        break;
      }
      case Phase::kAtObstacle: {
        const double deadline = attempt_start_ + attempt_.time_limit_s;
        if (deadline > t) return;
        time_out(deadline);
        break;
      }
      case Phase::kPlacing: {
        const double end = phase_start_ + params_.placing_s;
        if (end > t) return;
        current_ = -1;
        phase_ = Phase::kRunning;
        clock_ = end;
        break;
      }
      case Phase::kHurt: {
        const double end = phase_start_ + params_.hurt_s;
        if (end > t) return;
        if (lives_ == 0) {
          phase_ = Phase::kGameOver;
          current_ = -1;
          emit(EventKind::kGameOver, end, -1);
          return;
        }
        begin_attempt(current_, end);
        break;
      }
      case Phase::kCalibrating:
      case Phase::kLevelComplete:
      case Phase::kGameOver:
        return;
    }
  }
}

void Game::apply_input(const CubeInput& in, bool click, double t) {
  const bool valid = in.orientation_valid;
  if (phase_ == Phase::kCalibrating) {
    if (click && valid) {
      q_neutral_ = in.q_ref_B.normalized();
      q_rel_ = Eigen::Quaterniond::Identity();
      neutral_captured_ = true;
      level_start_ = t;
      clock_ = t;
      phase_ = Phase::kRunning;
      emit(EventKind::kNeutralCaptured, t, -1);
    }
    return;
  }
  const int next = next_bridge();
  if (valid) q_rel_ = relative_to_neutral(q_neutral_, in.q_ref_B);
  error_deg_ = (valid && next >= 0)
                   ? angle_between_deg(q_rel_, level_.bridges[static_cast<size_t>(next)].q_target)
                   : kNaN;
  if (phase_ != Phase::kAtObstacle) {
    inside_ = false;
    return;
  }
  if (valid) {
    inside_ = matcher_.update(error_deg_, attempt_.tolerance_deg);
    if (!(attempt_.min_error_deg <= error_deg_)) attempt_.min_error_deg = error_deg_;
    if (inside_ && std::isnan(attempt_.time_to_pose_s)) {
      attempt_.time_to_pose_s = t - attempt_start_;
      emit(EventKind::kPoseReached, t, current_);
    }
  } else {
    matcher_.reset();
    inside_ = false;
  }
  if (!click || !valid) return;
  if (inside_) {
    place(in, t);
  } else {
    ++attempt_.wrong_grips;
    emit(EventKind::kWrongGrip, t, current_);
  }
}

void Game::begin_attempt(int bridge, double t) {
  const Bridge& b = level_.bridges[static_cast<size_t>(bridge)];
  current_ = bridge;
  phase_ = Phase::kAtObstacle;
  attempt_start_ = t;
  clock_ = t;
  matcher_.reset();
  inside_ = false;
  attempt_ = Attempt{};
  attempt_.level = level_index_;
  attempt_.level_name = level_.name;
  attempt_.bridge = bridge;
  attempt_.attempt = tries_[static_cast<size_t>(bridge)]++;
  attempt_.target_text = b.target_text;
  attempt_.q_target = b.q_target;
  attempt_.tolerance_deg = b.tolerance_deg;
  attempt_.time_limit_s = b.time_limit_s;
  attempt_.start_s = t - level_start_;
  emit(EventKind::kBridgeCurrent, t, bridge);
}

void Game::place(const CubeInput& in, double t) {
  attempt_.outcome = Outcome::kPlaced;
  attempt_.time_to_place_s = t - attempt_start_;
  attempt_.pose_error_deg = error_deg_;
  attempt_.grip_force_n = in.grip_force_n;
  const double time_left =
      std::clamp(1.0 - attempt_.time_to_place_s / attempt_.time_limit_s, 0.0, 1.0);
  const double accuracy = std::clamp(1.0 - error_deg_ / attempt_.tolerance_deg, 0.0, 1.0);
  score_ += params_.place_points +
            static_cast<int>(std::lround(params_.time_bonus_points * time_left +
                                         params_.accuracy_bonus_points * accuracy));
  attempts_.push_back(attempt_);
  placed_[static_cast<size_t>(current_)] = 1;
  phase_ = Phase::kPlacing;
  phase_start_ = t;
  clock_ = t;
  inside_ = false;
  emit(EventKind::kTilePlaced, t, current_, static_cast<int>(attempts_.size()) - 1);
}

void Game::time_out(double t) {
  attempt_.outcome = Outcome::kTimeout;
  attempts_.push_back(attempt_);
  --lives_;
  phase_ = Phase::kHurt;
  phase_start_ = t;
  clock_ = t;
  inside_ = false;
  emit(EventKind::kTimeout, t, current_, static_cast<int>(attempts_.size()) - 1);
}

}  // namespace cubexr::puzzletime

// The per-attempt log of a PuzzleTime session, as a CSV file for a therapist.
//
// An attempt is one try at one bridge: it starts when the bridge becomes current (the character
// waits at its edge) and ends with the tile placed or the time limit reached (a life lost; the
// same bridge is tried again in a new attempt).
//
// The CSV file: the first line is a comment with the session metadata,
//   # cubexr-puzzletime-attempts v1; player=...; started_utc=...; source=...; levels_file=...
// (key=value pairs separated by "; "; values never hold ';' or line breaks), then a header line and
// one row per attempt, in the order they ended:
//   level            1-based level number in the levels file
//   level_name       the level's name (commas and quotes replaced by spaces)
//   bridge           1-based bridge number within the level
//   attempt          1-based try at that bridge
//   target           the target as the levels file gave it ("yaw +90 pitch -30")
//   target_qw..qz    the target relative to the neutral pose (unit quaternion)
//   tolerance_deg    the bridge's tolerance
//   time_limit_s     the bridge's time limit
//   start_s          when the bridge became current, in s since the level started (the grip
//                    that set the neutral pose)
//   time_to_pose_s   from start_s to the first time inside the tolerance (empty: never)
//   time_to_place_s  from start_s to the grip that placed the tile (empty: not placed)
//   pose_error_deg   the pose error at that grip (empty: not placed)
//   min_error_deg    the smallest pose error seen during the attempt (empty: no valid pose)
//   grip_force_n     the total grip force at that grip (empty: not placed)
//   wrong_grips      grips outside the tolerance during the attempt
//   outcome          placed | timeout
// Times are in s with 3 decimals, angles in deg and forces in N with 2, quaternions with 6.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace cubexr::puzzletime {

enum class Outcome { kPlaced, kTimeout };
const char* outcome_name(Outcome outcome);

struct Attempt {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

  int level = 0;  // 0-based here, 1-based in the file
  std::string level_name;
  int bridge = 0;   // 0-based here, 1-based in the file
  int attempt = 0;  // 0-based here, 1-based in the file
  std::string target_text;
  Eigen::Quaterniond q_target = Eigen::Quaterniond::Identity();
  double tolerance_deg = 0.0;
  double time_limit_s = 0.0;
  double start_s = 0.0;  // since the level started
  double time_to_pose_s = kNone;
  double time_to_place_s = kNone;
  double pose_error_deg = kNone;
  double min_error_deg = kNone;
  double grip_force_n = kNone;
  int wrong_grips = 0;
  Outcome outcome = Outcome::kTimeout;
};

struct SessionInfo {
  std::string player;       // a name or a pseudonymous code
  std::string started_utc;  // ISO 8601
  std::string source;       // "tracker", "openxr", "simulation", ...
  std::string levels_file;
};

class AttemptLog {
 public:
  explicit AttemptLog(SessionInfo info) : info_(std::move(info)) {}
  AttemptLog() = default;

  void add(const Attempt& attempt) { attempts_.push_back(attempt); }
  const std::vector<Attempt>& attempts() const { return attempts_; }
  const SessionInfo& info() const { return info_; }

  // The file described above.
  void write_csv(std::ostream& out) const;
  // write_csv to `path` (created or replaced); std::runtime_error when it cannot be written.
  void save(const std::string& path) const;

  static const char* csv_header();

 private:
  SessionInfo info_;
  std::vector<Attempt> attempts_;
};

}  // namespace cubexr::puzzletime

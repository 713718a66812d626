#include "tools/puzzletime/logic/attempt_log.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace cubexr::puzzletime {
namespace {

// Metadata values: no separators or line breaks.
std::string meta_value(std::string s) {
  for (char& c : s) {
    if (c == ';' || c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

// CSV text fields: no commas, quotes or line breaks (a therapist's spreadsheet reads it as is).
std::string field(std::string s) {
  for (char& c : s) {
    if (c == ',' || c == '"' || c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

// Fixed decimals (a therapist compares columns by eye); empty for "none" (NaN).
std::string number(double x, int decimals) {
  if (!std::isfinite(x)) return "";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  std::string s = buf;
  // A value that rounds to zero from below prints as "-0.000": write it as 0.
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

constexpr int kTime = 3;   // ms
constexpr int kAngle = 2;  // 0.01 deg
constexpr int kForce = 2;  // 0.01 N
constexpr int kQuat = 6;

}  // namespace

const char* outcome_name(Outcome outcome) {
  return outcome == Outcome::kPlaced ? "placed" : "timeout";
}

const char* AttemptLog::csv_header() {
  return "level,level_name,bridge,attempt,target,target_qw,target_qx,target_qy,target_qz,"
         "tolerance_deg,time_limit_s,start_s,time_to_pose_s,time_to_place_s,pose_error_deg,"
         "min_error_deg,grip_force_n,wrong_grips,outcome";
}

void AttemptLog::write_csv(std::ostream& out) const {
  out << "# cubexr-puzzletime-attempts v1; player=" << meta_value(info_.player)
      << "; started_utc=" << meta_value(info_.started_utc)
      << "; source=" << meta_value(info_.source)
      << "; levels_file=" << meta_value(info_.levels_file) << "\n";
  out << csv_header() << "\n";
  for (const Attempt& a : attempts_) {
    out << a.level + 1 << ',' << field(a.level_name) << ',' << a.bridge + 1 << ',' << a.attempt + 1
        << ',' << field(a.target_text) << ',' << number(a.q_target.w(), kQuat) << ','
        << number(a.q_target.x(), kQuat) << ',' << number(a.q_target.y(), kQuat) << ','
        << number(a.q_target.z(), kQuat) << ',' << number(a.tolerance_deg, kAngle) << ','
        << number(a.time_limit_s, kTime) << ',' << number(a.start_s, kTime) << ','
        << number(a.time_to_pose_s, kTime) << ',' << number(a.time_to_place_s, kTime) << ','
        << number(a.pose_error_deg, kAngle) << ',' << number(a.min_error_deg, kAngle) << ','
        << number(a.grip_force_n, kForce) << ',' << a.wrong_grips << ',' << outcome_name(a.outcome)
        << "\n";
  }
}

void AttemptLog::save(const std::string& path) const {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot write the attempt log");
  write_csv(out);
  out.flush();
  if (!out) throw std::runtime_error(path + ": writing the attempt log failed");
}

}  // namespace cubexr::puzzletime

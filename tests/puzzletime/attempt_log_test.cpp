#include "tools/puzzletime/logic/attempt_log.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/temp_dir.hpp"
#include "tools/puzzletime/logic/rotation_axes.hpp"

namespace cubexr::puzzletime {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

AttemptLog sample_log() {
  AttemptLog log(SessionInfo{"P-07", "2026-12-15T08:00:00Z", "simulation; seed 3", "levels.json"});
  Attempt placed;
  placed.level = 1;
  placed.level_name = "Tip, and turn";
  placed.bridge = 2;
  placed.attempt = 0;
  placed.target_text = "yaw -90 pitch +45";
  placed.q_target = rotation_from_angles(-90, 45, 0);
  placed.tolerance_deg = 24;
  placed.time_limit_s = 15;
  placed.start_s = 12.3456;
  placed.time_to_pose_s = 1.25;
  placed.time_to_place_s = 2.5;
  placed.pose_error_deg = 3.14159;
  placed.min_error_deg = 1.5;
  placed.grip_force_n = 27.3449;
  placed.wrong_grips = 2;
  placed.outcome = Outcome::kPlaced;
  log.add(placed);
  Attempt timeout = placed;
  timeout.bridge = 3;
  timeout.time_to_pose_s = Attempt::kNone;
  timeout.time_to_place_s = Attempt::kNone;
  timeout.pose_error_deg = Attempt::kNone;
  timeout.grip_force_n = Attempt::kNone;
  timeout.min_error_deg = 40.0;
  timeout.wrong_grips = 0;
  timeout.outcome = Outcome::kTimeout;
  log.add(timeout);
  return log;
}

TEST(AttemptLog, WritesMetadataAHeaderAndOneRowPerAttempt) {
  std::ostringstream out;
  sample_log().write_csv(out);
  std::istringstream in(out.str());
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line,
            "# cubexr-puzzletime-attempts v1; player=P-07; started_utc=2026-12-15T08:00:00Z; "
            "source=simulation  seed 3; levels_file=levels.json");
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, AttemptLog::csv_header());
  const std::vector<std::string> header = split(line);
  ASSERT_EQ(header.size(), 19u);

  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) rows.push_back(split(line));
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& row : rows) ASSERT_EQ(row.size(), header.size());
  const auto col = [&](size_t row, const std::string& name) {
    for (size_t c = 0; c < header.size(); ++c) {
      if (header[c] == name) return rows[row][c];
    }
    ADD_FAILURE() << "no column " << name;
    return std::string();
  };
  EXPECT_EQ(col(0, "level"), "2");  // 1-based in the file
  EXPECT_EQ(col(0, "level_name"), "Tip  and turn");
  EXPECT_EQ(col(0, "bridge"), "3");
  EXPECT_EQ(col(0, "attempt"), "1");
  EXPECT_EQ(col(0, "target"), "yaw -90 pitch +45");
  EXPECT_NEAR(std::stod(col(0, "target_qw")), rotation_from_angles(-90, 45, 0).w(), 1e-6);
  EXPECT_NEAR(std::stod(col(0, "target_qz")), rotation_from_angles(-90, 45, 0).z(), 1e-6);
  EXPECT_EQ(col(0, "tolerance_deg"), "24.00");
  EXPECT_EQ(col(0, "time_limit_s"), "15.000");
  EXPECT_EQ(col(0, "start_s"), "12.346");
  EXPECT_EQ(col(0, "time_to_pose_s"), "1.250");
  EXPECT_EQ(col(0, "time_to_place_s"), "2.500");
  EXPECT_EQ(col(0, "pose_error_deg"), "3.14");
  EXPECT_EQ(col(0, "min_error_deg"), "1.50");
  EXPECT_EQ(col(0, "grip_force_n"), "27.34");
  EXPECT_EQ(col(0, "wrong_grips"), "2");
  EXPECT_EQ(col(0, "outcome"), "placed");
  EXPECT_EQ(col(1, "bridge"), "4");
  EXPECT_EQ(col(1, "time_to_pose_s"), "");  // never inside the tolerance
  EXPECT_EQ(col(1, "time_to_place_s"), "");
  EXPECT_EQ(col(1, "pose_error_deg"), "");
  EXPECT_EQ(col(1, "grip_force_n"), "");
  EXPECT_EQ(col(1, "min_error_deg"), "40.00");
  EXPECT_EQ(col(1, "outcome"), "timeout");
}

TEST(AttemptLog, SavesToAFile) {
  const cubexr::testing::TempDir dir("cubexr_attempts");
  const AttemptLog log = sample_log();
  log.save(dir.file("attempts.csv"));
  std::ifstream in(dir.file("attempts.csv"));
  std::stringstream text;
  text << in.rdbuf();
  std::ostringstream expected;
  log.write_csv(expected);
  EXPECT_EQ(text.str(), expected.str());
  EXPECT_THROW(log.save(dir.file("no/such/dir/attempts.csv")), std::runtime_error);
}

}  // namespace
}  // namespace cubexr::puzzletime

// `cubexr record --simulate` and `cubexr replay`, as a user runs them: the simulated cube (the
// firmware core over loopback UDP) and its rendered camera, the live tracker, the session on
// disk; then the replay, twice, byte for byte the same, close to the ground truth, and again
// from the saved frames (--redetect) and in the seed mode.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "core/tracker/session_format.hpp"

namespace cubexr::tracker {
namespace {

namespace fs = std::filesystem;

// Under a sanitizer the rendering and detection run 5-20x slower: fewer frames reach the
// tracker (a live camera drops late frames), so fewer rows are tracked and the fusion has less
// to average.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr double kSlowBuild = 1.0;
#else
constexpr double kSlowBuild = 0.0;
#endif
constexpr size_t kMinTrackedRows = kSlowBuild > 0 ? 1000 : 6000;
constexpr double kPositionRmsBoundM = kSlowBuild > 0 ? 0.010 : 0.003;
constexpr double kRotationRmsBoundRad = (kSlowBuild > 0 ? 1.5 : 0.5) * M_PI / 180.0;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run(const std::string& args) {
  const std::string command = std::string(CUBEXR_BINARY) + " " + args;
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Columns of a poses CSV by name (the replay's output).
struct PoseRows {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  size_t column(const std::string& name) const {
    for (size_t c = 0; c < header.size(); ++c) {
      if (header[c] == name) return c;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, ',')) out.push_back(field);
  return out;
}

PoseRows read_poses(const fs::path& p) {
  PoseRows r;
  std::ifstream in(p);
  std::string line;
  if (std::getline(in, line)) r.header = split(line);
  while (std::getline(in, line)) r.rows.push_back(split(line));
  return r;
}

struct Errors {
  size_t tracked = 0;
  double position_rms_m = 0.0, position_max_m = 0.0, rotation_rms_rad = 0.0;
};

// The replayed cube in C against the truth in C, over the rows in state "tracking".
Errors errors_against_truth(const PoseRows& poses, const std::vector<TruthRecord>& truth) {
  std::map<int64_t, const TruthRecord*> by_time;
  for (const TruthRecord& t : truth) by_time[t.t_ns] = &t;
  const size_t c_ns = poses.column("host_ns"), c_state = poses.column("state"),
               c_px = poses.column("c_px"), c_qw = poses.column("c_qw");
  Errors e;
  double sum_p = 0.0, sum_r = 0.0;
  for (const auto& row : poses.rows) {
    if (row[c_state] != "tracking") continue;
    const auto it = by_time.find(std::stoll(row[c_ns]));
    if (it == by_time.end()) continue;
    const Eigen::Vector3d p(std::stod(row[c_px]), std::stod(row[c_px + 1]), std::stod(row[c_px + 2]));
    const Eigen::Quaterniond q(std::stod(row[c_qw]), std::stod(row[c_qw + 1]), std::stod(row[c_qw + 2]),
                               std::stod(row[c_qw + 3]));
    const Eigen::Isometry3d& T = it->second->T_C_B;
    const double dp = (p - T.translation()).norm();
    const double dr = Eigen::AngleAxisd(q.normalized().toRotationMatrix().transpose() * T.rotation()).angle();
    sum_p += dp * dp;
    sum_r += dr * dr;
    e.position_max_m = std::max(e.position_max_m, dp);
    ++e.tracked;
  }
  if (e.tracked > 0) {
    e.position_rms_m = std::sqrt(sum_p / static_cast<double>(e.tracked));
    e.rotation_rms_rad = std::sqrt(sum_r / static_cast<double>(e.tracked));
  }
  return e;
}

// The session is recorded once per ctest run by the fixture test record_replay_session
// (tests/integration/CMakeLists.txt) into CUBEXR_SESSION_DIR; run alone, this binary records it.
class RecordReplay : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(CUBEXR_SESSION_DIR);
    if (!fs::exists(session() / kSessionJson)) {
      fs::remove_all(*dir_);
      fs::create_directories(*dir_);
      run(record_arguments());
    }
    record_ok_ = fs::exists(session() / kSessionJson) &&
                 slurp(*dir_ / "record.out").find("recorded") != std::string::npos;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string record_arguments() {
    return std::string(CUBEXR_RECORD_ARGS) + " --out " + session().string() + " > " +
           (*dir_ / "record.out").string() + " 2> " + (*dir_ / "record.err").string();
  }
  static fs::path session() { return *dir_ / "session"; }
  static fs::path* dir_;
  static bool record_ok_;
};
fs::path* RecordReplay::dir_ = nullptr;
bool RecordReplay::record_ok_ = false;

TEST_F(RecordReplay, RecordsASimulatedSessionWithGroundTruth) {
  ASSERT_TRUE(record_ok_) << slurp(*dir_ / "record.err");
  EXPECT_THAT(slurp(*dir_ / "record.out"), testing::HasSubstr("world aligned"));
  const SessionInfo info = read_session_info(session());
  EXPECT_EQ(info.source, "simulation");
  ASSERT_TRUE(info.simulation.has_value());
  EXPECT_EQ(info.simulation->motion, "slow");
  EXPECT_TRUE(info.has_device);
  EXPECT_TRUE(info.has_frames);
  // 10 s (12 s under a sanitizer) at 1 kHz; the simulated cube's loop may fall behind a few %.
  EXPECT_GE(info.counts.imu, kSlowBuild > 0 ? 9000u : 9900u);
  EXPECT_EQ(info.counts.truth, info.counts.imu);
  EXPECT_GT(info.counts.detections, 40u);  // 30 Hz, fewer when the machine is slow (late frames drop)
  EXPECT_EQ(info.counts.dropped_imu + info.counts.dropped_force + info.counts.dropped_detections +
                info.counts.dropped_poses,
            0u);
  EXPECT_GE(info.counts.frames, info.counts.detections);
  EXPECT_EQ(read_truth_records(session() / kSessionTruth).size(), info.counts.imu);
  // The live tracker tracked (poses.csv is what it published).
  const PoseRows live = read_poses(session() / kSessionPoses);
  const Errors e = errors_against_truth(live, read_truth_records(session() / kSessionTruth));
  EXPECT_GT(e.tracked, kMinTrackedRows / 4);
}

TEST_F(RecordReplay, ReplayIsByteForByteTheSameAndFollowsTheTruth) {
  ASSERT_TRUE(record_ok_);
  const fs::path a = *dir_ / "replay_a.csv", b = *dir_ / "replay_b.csv";
  ASSERT_EQ(run("replay --session " + session().string() + " --output " + a.string()), 0);
  ASSERT_EQ(run("replay --session " + session().string() + " --output " + b.string()), 0);
  const std::string text = slurp(a);
  EXPECT_FALSE(text.empty());
  EXPECT_TRUE(text == slurp(b)) << "two replays differ";
  const PoseRows poses = read_poses(a);
  const SessionInfo info = read_session_info(session());
  EXPECT_EQ(poses.rows.size(), info.counts.imu);  // one row per IMU sample
  const Errors e = errors_against_truth(poses, read_truth_records(session() / kSessionTruth));
  std::printf("replay vs truth: %zu tracked rows, position rms %.2f mm (max %.2f), rotation rms %.3f deg\n",
              e.tracked, e.position_rms_m * 1e3, e.position_max_m * 1e3, e.rotation_rms_rad * 180.0 / M_PI);
  EXPECT_GT(e.tracked, kMinTrackedRows);
  // Rendered frames at 0.5 m, 1 kHz IMU: measured 0.3 mm / 0.15° (release).
  EXPECT_LT(e.position_rms_m, kPositionRmsBoundM);
  EXPECT_LT(e.position_max_m, 5.0 * kPositionRmsBoundM);
  EXPECT_LT(e.rotation_rms_rad, kRotationRmsBoundRad);
}

TEST_F(RecordReplay, RedetectsTheSavedFramesDeterministically) {
  ASSERT_TRUE(record_ok_);
  const fs::path a = *dir_ / "redetect_a.csv", b = *dir_ / "redetect_b.csv";
  ASSERT_EQ(run("replay --redetect --session " + session().string() + " --output " + a.string()), 0);
  ASSERT_EQ(run("replay --redetect --session " + session().string() + " --output " + b.string()), 0);
  EXPECT_TRUE(slurp(a) == slurp(b));
  const Errors e = errors_against_truth(read_poses(a), read_truth_records(session() / kSessionTruth));
  EXPECT_GT(e.tracked, kMinTrackedRows);
  EXPECT_LT(e.position_rms_m, kPositionRmsBoundM);
  EXPECT_LT(e.rotation_rms_rad, kRotationRmsBoundRad);
}

TEST_F(RecordReplay, SeedModeAndBadArguments) {
  ASSERT_TRUE(record_ok_);
  const fs::path seed = *dir_ / "seed.csv";
  ASSERT_EQ(run("replay --mode seed --session " + session().string() + " --output " + seed.string()), 0);
  const PoseRows poses = read_poses(seed);
  EXPECT_EQ(poses.rows.size(), read_session_info(session()).counts.imu);
  // The seed mode tracks too, less precisely (no bias or lever-arm states): centimetres.
  const Errors e = errors_against_truth(poses, read_truth_records(session() / kSessionTruth));
  EXPECT_GT(e.tracked, kMinTrackedRows / 4);
  EXPECT_LT(e.position_rms_m, 0.05);

  // A session directory that is not one: exit 4, the file named, no output left behind.
  const fs::path out = *dir_ / "nothing.csv";
  const fs::path err = *dir_ / "bad.err";
  EXPECT_EQ(run("replay --session " + dir_->string() + " --output " + out.string() + " 2> " + err.string()), 4);
  EXPECT_THAT(slurp(err), testing::HasSubstr("session.json"));
  EXPECT_FALSE(fs::exists(out));
  // Recording into a directory that holds files: refused.
  EXPECT_EQ(run("record --simulate rest --seconds 1 --out " + session().string() + " 2> " + err.string()), 4);
  EXPECT_THAT(slurp(err), testing::HasSubstr("not empty"));
  // No cube answers: exit 2, why, and no empty session left behind.
  const fs::path nowhere = *dir_ / "no_device";
  EXPECT_EQ(run("record --device 02cbe0009999 --only-targets --target 127.0.0.1:9 --connect-timeout 1 --out " +
                nowhere.string() + " 2> " + err.string()),
            2);
  EXPECT_THAT(slurp(err), testing::HasSubstr("no IMU sample within 1 s"));
  EXPECT_FALSE(fs::exists(nowhere));
}

}  // namespace
}  // namespace cubexr::tracker

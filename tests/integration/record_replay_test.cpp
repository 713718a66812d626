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

int run_shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int run(const std::string& args) { return run_shell(std::string(CUBEXR_BINARY) + " " + args); }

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

// The session's files agree with its session.json: each CSV ends at a complete row and holds
// as many rows as counted, and frames/ holds the frames times.csv lists.
void expect_consistent_session(const fs::path& dir, const SessionInfo& info) {
  for (const char* name : {kSessionImu, kSessionForce, kSessionDetections, kSessionPoses, kSessionLink}) {
    const std::string text = slurp(dir / name);
    ASSERT_FALSE(text.empty()) << name;
    EXPECT_EQ(text.back(), '\n') << name << " ends mid-row";
  }
  EXPECT_EQ(read_imu_records(dir / kSessionImu).size(), info.counts.imu);
  EXPECT_EQ(read_detection_records(dir / kSessionDetections).size(), info.counts.detections);
  EXPECT_EQ(read_poses(dir / kSessionPoses).rows.size(), info.counts.poses);
  if (info.has_frames) {
    EXPECT_EQ(read_poses(dir / kSessionFrames / "times.csv").rows.size(), info.counts.frames);
  }
}

std::string copy_session(const fs::path& from, const fs::path& to) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
  return to.string();
}

TEST_F(RecordReplay, ReplayReportsFilesShorterThanCountedAndMissingFrames) {
  ASSERT_TRUE(record_ok_);
  const SessionInfo info = read_session_info(session());
  const fs::path err = *dir_ / "short.err", out = *dir_ / "short.csv";
  // imu.csv cut at a line end, detections.csv with its header only: replayed, with warnings.
  const std::string cut = copy_session(session(), *dir_ / "session_cut");
  {
    std::ifstream in(session() / kSessionImu);
    std::ofstream imu(fs::path(cut) / kSessionImu, std::ios::trunc);
    std::string line;
    for (int k = 0; k <= 2000 && std::getline(in, line); ++k) imu << line << "\n";
  }
  std::ofstream(fs::path(cut) / kSessionDetections, std::ios::trunc) << detections_csv_header() << "\n";
  EXPECT_EQ(run("replay --session " + cut + " --output " + out.string() + " 2> " + err.string()), 0);
  const std::string warnings = slurp(err);
  EXPECT_THAT(warnings, testing::HasSubstr("imu.csv: 2000 rows"));
  EXPECT_THAT(warnings, testing::HasSubstr("counts.imu " + std::to_string(info.counts.imu)));
  EXPECT_THAT(warnings, testing::HasSubstr("detections.csv: 0 rows"));
  EXPECT_THAT(warnings, testing::HasSubstr("counts.detections " + std::to_string(info.counts.detections)));
  EXPECT_EQ(read_poses(out).rows.size(), 2000u);
  // --redetect without frames/: an error naming it, no output left behind.
  const std::string no_frames = copy_session(session(), *dir_ / "session_no_frames");
  fs::remove_all(fs::path(no_frames) / kSessionFrames);
  EXPECT_EQ(run("replay --redetect --session " + no_frames + " --output " + out.string() + " 2> " + err.string()), 4);
  EXPECT_THAT(slurp(err), testing::HasSubstr(no_frames + "/frames: no such directory"));
  EXPECT_FALSE(fs::exists(out));
  // Frames missing from frames/: their recorded detections are used, and the replay says so.
  const std::string some_frames = copy_session(session(), *dir_ / "session_some_frames");
  size_t removed = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(some_frames) / kSessionFrames)) {
    if (entry.path().extension() == ".png" && removed < 5 && fs::remove(entry.path())) ++removed;
  }
  EXPECT_EQ(run("replay --redetect --session " + some_frames + " --output " + out.string() + " 2> " + err.string()), 0);
  EXPECT_THAT(slurp(err), testing::HasSubstr("have no saved frame"));
  for (const std::string& d : {cut, no_frames, some_frames}) fs::remove_all(d);
}

TEST_F(RecordReplay, RecordNamesAFileGivenAsItsOutput) {
  const fs::path file = *dir_ / "a_file.txt", err = *dir_ / "file.err";
  std::ofstream(file) << "not a directory\n";
  EXPECT_EQ(run("record --simulate rest --seconds 1 --out " + file.string() + " 2> " + err.string()), 4);
  EXPECT_THAT(slurp(err), testing::HasSubstr(file.string() + ": is a file"));
  EXPECT_EQ(slurp(file), "not a directory\n");
  fs::remove(file);
}

// A write error during the recording (here each file limited to a few hundred KB, RLIMIT_FSIZE,
// which any user may set): the recording stops at once, says which file and why, and leaves a
// session the replay reads.
TEST_F(RecordReplay, RecordStopsAtAWriteErrorAndLeavesAReadableSession) {
  const fs::path out = *dir_ / "limited", err = *dir_ / "limited.err";
  fs::remove_all(out);
  // `ulimit -f` counts blocks of 512 (dash) or 1024 bytes (bash): 200 or 400 KB. SIGXFSZ ignored,
  // so the write fails with EFBIG instead of killing the process.
  const int rc = run_shell("trap '' XFSZ; ulimit -f 400; exec '" + std::string(CUBEXR_BINARY) +
                           "' record --simulate slow --no-camera --seconds 20 --out " + out.string() +
                           " > /dev/null 2> " + err.string());
  const std::string messages = slurp(err);
  EXPECT_EQ(rc, 4) << messages;
  EXPECT_THAT(messages, testing::HasSubstr(".csv: cannot write: File too large"));
  EXPECT_THAT(messages, testing::HasSubstr("cubexr replay reads it"));
  const SessionInfo info = read_session_info(out);
  EXPECT_THAT(info.incomplete, testing::HasSubstr("File too large"));
  expect_consistent_session(out, info);
  // It stopped at the error, not at --seconds 20: the samples it received (written or lost)
  // are far fewer than 20 s of them.
  EXPECT_LT(info.counts.imu + info.counts.dropped_imu, 10'000u);
  EXPECT_GT(info.counts.imu, 0u);
  const fs::path poses = *dir_ / "limited.csv", replay_err = *dir_ / "limited_replay.err";
  EXPECT_EQ(run("replay --session " + out.string() + " --output " + poses.string() + " 2> " + replay_err.string()), 0);
  EXPECT_EQ(read_poses(poses).rows.size(), info.counts.imu);
  EXPECT_THAT(slurp(replay_err), testing::Not(testing::HasSubstr("rows, but session.json has")));
  fs::remove_all(out);
}

// The fixture's camera intrinsics (a small camera: a sanitizer build still renders frames).
std::string record_intrinsics() {
  const std::string args = CUBEXR_RECORD_ARGS;
  const std::string option = "--intrinsics ";
  const size_t at = args.find(option) + option.size();
  return args.substr(at, args.find(' ', at) - at);
}

// A full disk (a 2 MB tmpfs): needs a mount, so root or an unprivileged user namespace; skipped
// where neither is allowed. The frames fill it: no libpng noise, the OS's reason, and a session
// whose frames, CSVs and session.json agree.
TEST_F(RecordReplay, RecordOnAFullDiskStopsAndLeavesAReadableSession) {
  const fs::path mount = *dir_ / "tmpfs", copy = *dir_ / "full_disk", err = *dir_ / "full_disk.err",
                 rc_file = *dir_ / "full_disk.rc";
  fs::remove_all(copy);
  fs::create_directories(mount);
  if (run_shell("unshare -rm sh -c 'mount -t tmpfs -o size=64k tmpfs " + mount.string() + "' 2> /dev/null") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs here (needs root or unprivileged user namespaces)";
  }
  const std::string script = "mount -t tmpfs -o size=2m tmpfs " + mount.string() + " && { '" +
                             std::string(CUBEXR_BINARY) + "' record --simulate slow --seconds 10 " +
                             "--intrinsics " + record_intrinsics() + " --out " + (mount / "s").string() +
                             " > /dev/null 2> " + err.string() + "; echo \\$? > " + rc_file.string() +
                             "; cp -a " + (mount / "s").string() + " " + copy.string() + "; }";
  ASSERT_EQ(run_shell("unshare -rm sh -c \"" + script + "\""), 0);
  const std::string messages = slurp(err);
  EXPECT_EQ(slurp(rc_file), "4\n") << messages;
  EXPECT_THAT(messages, testing::HasSubstr(": cannot write: No space left on device"));
  EXPECT_THAT(messages, testing::Not(testing::HasSubstr("libpng")));
  const SessionInfo info = read_session_info(copy);
  EXPECT_THAT(info.incomplete, testing::HasSubstr("No space left on device"));
  EXPECT_TRUE(info.has_device);
  expect_consistent_session(copy, info);
  EXPECT_GT(info.counts.imu, 0u);
  const fs::path poses = *dir_ / "full_disk.csv", replay_err = *dir_ / "full_disk_replay.err";
  EXPECT_EQ(run("replay --redetect --session " + copy.string() + " --output " + poses.string() + " 2> " +
                replay_err.string()),
            0)
      << slurp(replay_err);
  EXPECT_EQ(read_poses(poses).rows.size(), info.counts.imu);
  EXPECT_THAT(slurp(replay_err), testing::Not(testing::HasSubstr("rows, but session.json has")));
  fs::remove_all(copy);
}

}  // namespace
}  // namespace cubexr::tracker

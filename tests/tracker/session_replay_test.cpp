// Recording a tracker (SessionRecorder as its TrackerTap) and replaying the session
// (replay_session): the replay is deterministic (the same bytes on every run), agrees with what
// the live tracker published, keeps the state flags through an occlusion, can switch the fusion
// mode, and rejects a corrupted session with a message naming the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "core/tracker/session_recorder.hpp"
#include "core/tracker/session_replay.hpp"
#include "tests/tracker/tracker_test_support.hpp"

namespace cubexr::tracker::test {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / ("cubexr_replay_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

// Records the tracker test's scenario: still, moving and visible, occluded 1 s, visible again.
SessionInfo record_scenario(const fs::path& dir, std::vector<PoseSnapshot>& live) {
  SessionInfo info;
  info.source = "simulation";
  info.model = scenario_model();
  info.has_camera = true;
  info.camera_source = "injected";
  SessionRecorder recorder(dir, info);
  {
    auto imu = std::make_unique<InjectedSampleSource>();
    InjectedSampleSource* imu_ptr = imu.get();
    protocol::DeviceInfo device;
    device.known = true;
    device.id = "02cbe00000aa";
    device.hello.supply_mv = 3300;
    device.hello.divider_ohm = 10000;
    imu->set_device_info(device);
    auto camera = std::make_unique<InjectedCameraInput>();
    InjectedCameraInput* camera_ptr = camera.get();
    TrackerSetup setup;
    setup.model = scenario_model();
    setup.camera = std::move(camera);
    setup.calibration = imu::ImuCalibration{};  // not this machine's file
    setup.tap = &recorder;
    Tracker tracker(std::move(imu), std::move(setup));
    tracker.start();
    LockStep drive(tracker, *imu_ptr, camera_ptr);
    const auto sample = [&](double) { live.push_back(tracker.latest()); };
    drive.run(3.0 - 1e-6, true, sample);
    drive.run(4.0 - 1e-6, false, sample);
    drive.run(5.0, true, sample);
    tracker.stop();
  }
  return recorder.finish();
}

std::string replay_to_text(const fs::path& dir, const ReplayOptions& options, ReplayResult* result = nullptr) {
  std::string text = std::string(poses_csv_header()) + "\n";
  ReplayResult r = replay_session(dir, options, [&](const PoseSnapshot& s) { append_pose_row(text, s); });
  if (result) *result = r;
  return text;
}

std::vector<PoseSnapshot> replay_snapshots(const fs::path& dir, const ReplayOptions& options) {
  std::vector<PoseSnapshot> out;
  replay_session(dir, options, [&](const PoseSnapshot& s) { out.push_back(s); });
  return out;
}

class SessionReplay : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(temp_dir("scenario"));
    live_ = new std::vector<PoseSnapshot>();
    info_ = new SessionInfo(record_scenario(*dir_, *live_));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete info_;
    delete live_;
  }
  static fs::path* dir_;
  static SessionInfo* info_;
  static std::vector<PoseSnapshot>* live_;  // the live tracker's snapshot after each frame
};
fs::path* SessionReplay::dir_ = nullptr;
SessionInfo* SessionReplay::info_ = nullptr;
std::vector<PoseSnapshot>* SessionReplay::live_ = nullptr;

TEST_F(SessionReplay, RecordsEverySampleFrameAndSnapshot) {
  const SessionCounts& c = info_->counts;
  EXPECT_EQ(c.imu, 5001u);  // 0 .. 5 s at 1 kHz
  EXPECT_EQ(c.detections, 151u);
  EXPECT_GT(c.poses, 300u);
  EXPECT_EQ(c.dropped_imu + c.dropped_force + c.dropped_detections + c.dropped_poses, 0u);
  EXPECT_TRUE(info_->has_device);
  EXPECT_EQ(info_->device.id, "02cbe00000aa");
  ASSERT_TRUE(info_->calibration.has_value());
  EXPECT_NEAR(info_->duration_s, 5.0, 1e-6);
  // The files read back as what was counted.
  EXPECT_EQ(read_imu_records(*dir_ / kSessionImu).size(), c.imu);
  EXPECT_EQ(read_detection_records(*dir_ / kSessionDetections).size(), c.detections);
  const SessionInfo reread = read_session_info(*dir_);
  EXPECT_EQ(reread.counts.poses, c.poses);
}

TEST_F(SessionReplay, IsDeterministicByteForByte) {
  ReplayResult first;
  const std::string a = replay_to_text(*dir_, {}, &first);
  const std::string b = replay_to_text(*dir_, {});
  EXPECT_EQ(first.snapshots, info_->counts.imu);
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b) << "two replays of one session differ";
  EXPECT_TRUE(first.stats.world_aligned);
  EXPECT_GT(first.stats.camera_applied, 60u);
}

TEST_F(SessionReplay, AgreesWithTheLiveTrackerAndKeepsTheStates) {
  const std::vector<PoseSnapshot> replayed = replay_snapshots(*dir_, {});
  ASSERT_EQ(replayed.size(), info_->counts.imu);
  // The live snapshots (one per IMU batch) against the replay's (one per sample) at the same
  // sample: the same pipeline, so the same state and, up to when within a batch the camera
  // poses were applied, the same pose.
  std::map<int64_t, const PoseSnapshot*> by_time;
  for (const PoseSnapshot& s : replayed) by_time[s.t_ns] = &s;
  size_t compared = 0;
  double live_p = 0.0, live_r = 0.0;
  // (The last sample's row follows the tracker's stop: lost, as the live tracker's last snapshot.)
  EXPECT_EQ(replayed.back().state, TrackingState::kLost);
  for (const PoseSnapshot& l : *live_) {
    if (l.t_ns == replayed.back().t_ns) continue;
    const auto it = by_time.find(l.t_ns);
    if (it == by_time.end() || !l.position_valid) continue;
    const PoseSnapshot& r = *it->second;
    EXPECT_EQ(r.state, l.state) << "t_ns " << l.t_ns;
    live_p = std::max(live_p, (r.p_W_B_vec() - l.p_W_B_vec()).norm());
    live_r = std::max(live_r, rotation_error(r.T_W_B().rotation(), l.T_W_B().rotation()));
    ++compared;
  }
  EXPECT_GT(compared, 100u);
  // (Measured: identical. Within a loop iteration the live tracker hands camera poses to the
  // fusion after all its samples, the replay after each: rounding could differ, nothing more.)
  EXPECT_LT(live_p, 1e-4);
  EXPECT_LT(live_r, 0.01 * kDeg);
  std::printf("replay vs live: %zu snapshots, worst %.3f mm, %.4f deg\n", compared, live_p * 1e3,
              live_r / kDeg);
  // States: tracking while visible and moving, inertial-only in the 1 s occlusion, tracking again.
  int tracking = 0, inertial = 0, again = 0;
  double worst_p = 0.0, worst_r = 0.0;
  const Eigen::Isometry3d T_C_W_true = camera_T_W_C().inverse();
  for (size_t k = 0; k + 1 < replayed.size(); ++k) {
    const PoseSnapshot& s = replayed[k];
    const double t = static_cast<double>(s.t_ns - kBaseNs) * 1e-9;
    if (t > 1.3 && t < 3.0) {
      EXPECT_EQ(s.state, TrackingState::kTracking) << "t = " << t;
      ++tracking;
    }
    if (t > 3.25 && t < 4.0) {
      EXPECT_EQ(s.state, TrackingState::kInertialOnly) << "t = " << t;
      EXPECT_TRUE(s.position_valid);
      EXPECT_FALSE(s.position_tracked);
      ++inertial;
    }
    if (t > 4.1) {
      EXPECT_EQ(s.state, TrackingState::kTracking) << "t = " << t;
      ++again;
    }
    if (s.state == TrackingState::kTracking) {
      const Eigen::Isometry3d est = s.T_C_W() * s.T_W_B();
      const Eigen::Isometry3d truth = T_C_W_true * truth_T_W_B(eased(t));
      worst_p = std::max(worst_p, (est.translation() - truth.translation()).norm());
      worst_r = std::max(worst_r, rotation_error(est.rotation(), truth.rotation()));
    }
  }
  EXPECT_GT(tracking, 1000);
  EXPECT_GT(inertial, 500);
  EXPECT_GT(again, 500);
  // The tracker test's bounds (0.2° / 1 mm camera noise).
  EXPECT_LT(worst_p, 0.012);
  EXPECT_LT(worst_r, 2.0 * kDeg);
}

TEST_F(SessionReplay, CanRunTheSeedModeOnTheSameSession) {
  ReplayOptions seed;
  seed.fusion_mode = "seed";
  ReplayResult result;
  const std::string a = replay_to_text(*dir_, seed, &result);
  EXPECT_EQ(result.snapshots, info_->counts.imu);
  EXPECT_NE(a, replay_to_text(*dir_, {}));  // another estimate ...
  EXPECT_EQ(a, replay_to_text(*dir_, seed));  // ... as deterministic
  ReplayOptions bad;
  bad.fusion_mode = "magic";
  EXPECT_THROW(replay_session(*dir_, bad, {}), std::invalid_argument);
}

TEST_F(SessionReplay, ACorruptedSessionNamesTheFileAndLine) {
  const fs::path copy = temp_dir("corrupt");
  fs::copy(*dir_, copy, fs::copy_options::recursive);
  {
    std::ofstream out(copy / kSessionDetections, std::ios::app);
    out << "999,1,2,1,0,0,0.5,1,0,0,0,0";
    for (int k = 0; k < 21; ++k) out << ",0";
    out << ",0,0,1\n";  // after_imu 1, after rows with thousands
  }
  try {
    replay_session(copy, {}, {});
    ADD_FAILURE() << "no error";
  } catch (const SessionFormatError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("detections.csv:"));
    EXPECT_THAT(e.what(), testing::HasSubstr("after_imu decreases"));
  }
  fs::remove(copy / kSessionImu);
  EXPECT_THROW(replay_session(copy, {}, {}), SessionFormatError);
  ReplayOptions redetect;
  redetect.redetect = true;
  EXPECT_THROW(replay_session(*dir_, redetect, {}), SessionFormatError);  // no frames saved
  fs::remove_all(copy);
}

TEST(SessionRecorder, RefusesADirectoryThatHoldsFiles) {
  const fs::path dir = temp_dir("occupied");
  fs::create_directories(dir);
  std::ofstream(dir / "something.txt") << "x";
  EXPECT_THROW(SessionRecorder(dir, SessionInfo{}), SessionFormatError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cubexr::tracker::test

// Recording a tracker (SessionRecorder as its TrackerTap) and replaying the session
// (replay_session): the replay is deterministic (the same bytes on every run), agrees with what
// the live tracker published, keeps the state flags through an occlusion, can switch the fusion
// mode, and rejects a corrupted session with a message naming the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>

#include "core/tracker/session_recorder.hpp"
#include "core/tracker/session_replay.hpp"
#include "tests/support/text_file.hpp"
#include "tests/tracker/tracker_test_support.hpp"

namespace cubexr::tracker::test {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / ("cubexr_replay_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

SessionInfo scenario_info() {
  SessionInfo info;
  info.source = "simulation";
  info.model = scenario_model();
  info.has_camera = true;
  info.camera_source = "injected";
  return info;
}

// Runs the tracker test's scenario into `recorder`: still, moving and visible, occluded 1 s,
// visible again. `on_frame` after each camera frame.
void drive_scenario(SessionRecorder& recorder, const std::function<void(const Tracker&)>& on_frame) {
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
  const auto frame = [&](double) { on_frame(tracker); };
  drive.run(3.0 - 1e-6, true, frame);
  drive.run(4.0 - 1e-6, false, frame);
  drive.run(5.0, true, frame);
  tracker.stop();
}

// Records the scenario; `live`: the live tracker's snapshot after each frame.
SessionInfo record_scenario(const fs::path& dir, std::vector<PoseSnapshot>& live) {
  SessionRecorder recorder(dir, scenario_info());
  drive_scenario(recorder, [&](const Tracker& tracker) { live.push_back(tracker.latest()); });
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

TEST(SessionRecorder, NamesAFileGivenAsTheDirectory) {
  const fs::path file = temp_dir("a_file");
  std::ofstream(file) << "x";
  try {
    SessionRecorder recorder(file, SessionInfo{});
    ADD_FAILURE() << "no error";
  } catch (const SessionFormatError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr(file.string() + ": is a file"));
  }
  fs::remove(file);
}

using cubexr::test::read_text;

size_t data_lines(const fs::path& p) {
  const std::string text = read_text(p);
  const size_t lines = static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
  return lines > 0 ? lines - 1 : 0;  // the header
}

// The operating system's files until `budget` bytes are written in all; then a write fails as on
// a full disk: the part that fits is written (mid-row), and every later write fails.
class FullDisk final : public RecordingStorage {
 public:
  explicit FullDisk(uint64_t budget) : budget_(budget) {}
  std::unique_ptr<RecordingFile> create(const fs::path& path) override {
    return std::make_unique<File>(*this, os_recording_storage()->create(path));
  }
  // Appends tried after the first failure (the recorder should stop at it).
  uint64_t appends_after_failure() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return appends_after_failure_;
  }

 private:
  class File final : public RecordingFile {
   public:
    File(FullDisk& disk, std::unique_ptr<RecordingFile> real) : disk_(disk), real_(std::move(real)) {}
    std::optional<std::string> append(std::string_view bytes) override { return disk_.append(*real_, bytes); }
    std::optional<std::string> truncate(uint64_t size) override { return real_->truncate(size); }
    std::optional<std::string> close() override { return real_->close(); }

   private:
    FullDisk& disk_;
    std::unique_ptr<RecordingFile> real_;
  };

  std::optional<std::string> append(RecordingFile& real, std::string_view bytes) {
    std::lock_guard<std::mutex> lock(mutex_);  // the writer and the frame thread
    if (full_) {
      ++appends_after_failure_;
      return "No space left on device";
    }
    if (bytes.size() <= budget_) {
      budget_ -= bytes.size();
      return real.append(bytes);
    }
    (void)real.append(bytes.substr(0, static_cast<size_t>(budget_)));
    budget_ = 0;
    full_ = true;
    return "No space left on device";
  }

  mutable std::mutex mutex_;
  uint64_t budget_;
  bool full_ = false;
  uint64_t appends_after_failure_ = 0;
};

// A small grey image that PNG cannot compress (a frame of ~5 KB).
cv::Mat noise_image(uint64_t seed) {
  cv::Mat image(60, 80, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

TEST(SessionRecorder, StopsAtTheFirstWriteErrorAndLeavesASessionTheReplayReads) {
  const fs::path dir = temp_dir("full_disk");
  auto disk = std::make_shared<FullDisk>(400 * 1024);  // the whole scenario needs ~2 MB
  SessionRecorder::Params params;
  params.storage = disk;
  SessionRecorder recorder(dir, scenario_info(), params);
  recorder.enable_frames();
  uint64_t frames_added = 0;
  drive_scenario(recorder, [&](const Tracker&) {
    vision::Frame frame;
    frame.image = noise_image(frames_added);
    frame.index = frames_added++;
    frame.t_host_ns = kBaseNs + static_cast<int64_t>(frame.index) * 33'333'333;
    recorder.add_frame(frame);
  });
  // Said while the recorder runs (its writer thread writes as the data comes; wait for it).
  std::optional<std::string> error;
  for (int k = 0; k < 3000 && !error; ++k) {
    error = recorder.write_error();
    if (!error) std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(error.has_value()) << "no write error reported while recording";
  EXPECT_THAT(*error, testing::HasSubstr(dir.string()));
  EXPECT_THAT(*error, testing::HasSubstr(": cannot write: No space left on device"));
  try {
    recorder.finish();
    ADD_FAILURE() << "finish() did not report the write error";
  } catch (const SessionFormatError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr(*error));
  }
  // The recorder writes from two threads (the files' writer and the frames'): the one that did not
  // fail may have had one write under way when the other failed, and stops after it.
  EXPECT_LE(disk->appends_after_failure(), 1u) << "the recorder wrote on after the first error";
  EXPECT_FALSE(fs::exists(dir / ".space-reserve"));

  // Every CSV ends at a complete row, and session.json counts the rows the files hold.
  for (const char* name : {kSessionImu, kSessionForce, kSessionDetections, kSessionPoses, kSessionLink}) {
    const std::string text = read_text(dir / name);
    ASSERT_FALSE(text.empty()) << name;
    EXPECT_EQ(text.back(), '\n') << name << " ends mid-row";
  }
  const std::string times = read_text(dir / kSessionFrames / "times.csv");
  ASSERT_FALSE(times.empty());
  EXPECT_EQ(times.back(), '\n');
  const SessionInfo info = read_session_info(dir);
  EXPECT_THAT(info.incomplete, testing::HasSubstr("No space left on device"));
  EXPECT_TRUE(info.has_device);  // the rewritten session.json, not the first one
  EXPECT_GT(info.counts.imu, 0u);
  EXPECT_LT(info.counts.imu, 5001u);
  EXPECT_EQ(info.counts.imu + info.counts.dropped_imu, 5001u);  // written, or counted as lost
  EXPECT_EQ(read_imu_records(dir / kSessionImu).size(), info.counts.imu);
  EXPECT_EQ(read_force_records(dir / kSessionForce).size(), info.counts.force);
  EXPECT_EQ(read_detection_records(dir / kSessionDetections).size(), info.counts.detections);
  EXPECT_EQ(read_link_records(dir / kSessionLink).size(), info.counts.link);
  EXPECT_EQ(data_lines(dir / kSessionPoses), info.counts.poses);
  EXPECT_EQ(info.counts.frames + info.counts.dropped_frames, frames_added);
  EXPECT_EQ(data_lines(dir / kSessionFrames / "times.csv"), info.counts.frames);
  size_t pngs = 0;
  for (const auto& entry : fs::directory_iterator(dir / kSessionFrames)) {
    if (entry.path().extension() != ".png") continue;
    ++pngs;
    EXPECT_FALSE(cv::imread(entry.path().string(), cv::IMREAD_UNCHANGED).empty()) << entry.path();
  }
  EXPECT_EQ(pngs, info.counts.frames);  // no cut image left behind
  EXPECT_GT(recorder.progress().dropped, 0u);

  // The replay reads it to where it stops, warning only that it is incomplete.
  ReplayResult result;
  replay_to_text(dir, {}, &result);
  EXPECT_EQ(result.snapshots, info.counts.imu);
  EXPECT_THAT(result.warnings, testing::ElementsAre(testing::HasSubstr("No space left on device")));
  fs::remove_all(dir);
}

TEST(SessionRecorder, ThatCannotStartSaysWhyAndLeavesNothing) {
  const fs::path dir = temp_dir("no_room");
  SessionRecorder::Params params;
  params.storage = std::make_shared<FullDisk>(300);  // not even the CSV headers fit
  try {
    SessionRecorder recorder(dir, scenario_info(), params);
    ADD_FAILURE() << "no error";
  } catch (const SessionFormatError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr(".csv: cannot write: No space left on device"));
  }
  EXPECT_FALSE(fs::exists(dir));
}

TEST_F(SessionReplay, WarnsOfFilesShorterThanSessionJsonCounts) {
  const fs::path copy = temp_dir("cut");
  fs::copy(*dir_, copy, fs::copy_options::recursive);
  // imu.csv cut at a line end after 3000 rows; detections.csv left with its header only.
  {
    std::ifstream in(*dir_ / kSessionImu);
    std::ofstream out(copy / kSessionImu, std::ios::trunc);
    std::string line;
    for (int k = 0; k <= 3000 && std::getline(in, line); ++k) out << line << "\n";
  }
  std::ofstream(copy / kSessionDetections, std::ios::trunc) << detections_csv_header() << "\n";
  ReplayResult result;
  replay_to_text(copy, {}, &result);
  EXPECT_EQ(result.snapshots, 3000u);
  EXPECT_THAT(result.warnings,
              testing::UnorderedElementsAre(
                  testing::AllOf(testing::HasSubstr((copy / kSessionImu).string() + ": 3000 rows"),
                                 testing::HasSubstr("counts.imu 5001")),
                  testing::AllOf(testing::HasSubstr((copy / kSessionDetections).string() + ": 0 rows"),
                                 testing::HasSubstr("counts.detections 151"))));
  // The recorded session itself: no warning.
  replay_to_text(*dir_, {}, &result);
  EXPECT_THAT(result.warnings, testing::IsEmpty());
  fs::remove_all(copy);
}

TEST_F(SessionReplay, RedetectWithoutTheFramesFolderNamesIt) {
  const fs::path copy = temp_dir("no_frames");
  fs::copy(*dir_, copy, fs::copy_options::recursive);
  SessionInfo info = read_session_info(copy);
  info.has_frames = true;  // session.json says frames were saved; frames/ is gone
  write_session_json(copy, info);
  ReplayOptions redetect;
  redetect.redetect = true;
  try {
    replay_session(copy, redetect, {});
    ADD_FAILURE() << "no error";
  } catch (const SessionFormatError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr((copy / kSessionFrames).string() + ": no such directory"));
  }
  fs::remove_all(copy);
}

}  // namespace
}  // namespace cubexr::tracker::test

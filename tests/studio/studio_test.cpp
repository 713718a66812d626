// The studio's pieces without a window: the feed between the tracker's threads and the window,
// the modes' state (rates, loss, the IMU-only attitude, errors against a truth), the window image
// (the virtual cube drawn over a real OpenCV detection of a rendered cube) and the guided
// calibration saving its result.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "core/imu/calibration_store.hpp"
#include "core/sim/cube_renderer.hpp"
#include "core/sim/rng.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/cube_detector.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/vision/synthetic_board_views.hpp"
#include "tools/studio/calibration_guide.hpp"
#include "tools/studio/camera_calibration_guide.hpp"
#include "tools/studio/studio_feed.hpp"
#include "tools/studio/studio_state.hpp"
#include "tools/studio/studio_view.hpp"

namespace cubexr::tools::studio {
namespace {

constexpr double kG = 9.80665;
constexpr double kDeg = std::numbers::pi / 180.0;

// Counts what reaches it, as a session recorder would see it.
class CountingTap final : public tracker::TrackerTap {
 public:
  int devices = 0, imu = 0, force = 0, observations = 0, links = 0, snapshots = 0;
  void on_device(const protocol::DeviceInfo&, const std::optional<imu::ImuCalibration>&) override {
    ++devices;
  }
  void on_imu(const protocol::ImuSample&) override { ++imu; }
  void on_force(const protocol::ForceSample&) override { ++force; }
  void on_observation(const tracker::CameraObservation&) override { ++observations; }
  void on_link(int64_t, protocol::LinkState) override { ++links; }
  void on_snapshot(const tracker::PoseSnapshot&) override { ++snapshots; }
};

protocol::ImuSample still_sample(int64_t t_ns, const Eigen::Vector3d& acc,
                                 const Eigen::Vector3d& gyr = Eigen::Vector3d::Zero()) {
  protocol::ImuSample s;
  s.host_time_ns = t_ns;
  s.device_time_us = t_ns / 1000;
  for (int i = 0; i < 3; ++i) {
    s.acc_m_s2[i] = acc[i];
    s.gyr_rad_s[i] = gyr[i];
  }
  return s;
}

protocol::DeviceInfo device_info() {
  protocol::DeviceInfo info;
  info.known = true;
  info.id = "02cbe0e2e0ff";
  return info;
}

TEST(StudioFeedTest, ForwardsToARecorderOnlyWhileAttachedAndTellsItTheDeviceFirst) {
  StudioFeed feed;
  feed.on_device(device_info(), std::nullopt);
  feed.on_imu(still_sample(1, {0, 0, kG}));
  CountingTap recorder;
  feed.attach(&recorder);
  EXPECT_EQ(recorder.devices, 1);  // the device was known before: given at attach
  EXPECT_THROW(feed.attach(&recorder), std::logic_error);
  feed.on_imu(still_sample(2, {0, 0, kG}));
  feed.on_force(protocol::ForceSample{});
  feed.on_observation(tracker::CameraObservation{});
  feed.on_snapshot(tracker::PoseSnapshot{});
  feed.on_link(3, protocol::LinkState::kStreaming);
  feed.detach();
  feed.on_imu(still_sample(4, {0, 0, kG}));
  EXPECT_EQ(recorder.imu, 1);
  EXPECT_EQ(recorder.force, 1);
  EXPECT_EQ(recorder.observations, 1);
  EXPECT_EQ(recorder.snapshots, 1);
  EXPECT_EQ(recorder.links, 1);
  // The window sees everything, attached or not.
  protocol::ImuSample s;
  int popped = 0;
  while (feed.pop_imu(s)) ++popped;
  EXPECT_EQ(popped, 3);
  EXPECT_EQ(feed.link(), protocol::LinkState::kStreaming);
}

// A recorder that must not be entered once detach() has returned (it is finished and destroyed
// then, in the studio).
class ClosingTap final : public tracker::TrackerTap {
 public:
  std::atomic<bool> closed{false};
  std::atomic<int> calls_after_close{0};
  std::atomic<int> calls{0};
  void on_device(const protocol::DeviceInfo&, const std::optional<imu::ImuCalibration>&) override {}
  void on_imu(const protocol::ImuSample&) override {
    calls.fetch_add(1);
    if (closed.load()) calls_after_close.fetch_add(1);
  }
  void on_force(const protocol::ForceSample&) override {}
  void on_observation(const tracker::CameraObservation&) override {}
  void on_link(int64_t, protocol::LinkState) override {}
  void on_snapshot(const tracker::PoseSnapshot&) override {}
};

TEST(StudioFeedTest, DetachReturnsOnlyOnceTheFusionThreadHasLeftTheRecorder) {
  StudioFeedParams params;
  params.imu_capacity = 64;
  StudioFeed feed(params);
  std::atomic<bool> stop{false};
  // The fusion thread: samples as fast as it can, the window never draining (drops counted).
  std::thread fusion([&] {
    int64_t t = 1;
    while (!stop.load()) feed.on_imu(still_sample(t++, {0, 0, kG}));
  });
  int total_calls = 0;
  for (int round = 0; round < 200; ++round) {
    ClosingTap recorder;
    feed.attach(&recorder);
    while (recorder.calls.load() < 5) std::this_thread::yield();
    feed.detach();
    recorder.closed.store(true);
    std::this_thread::sleep_for(std::chrono::microseconds(50));
    EXPECT_EQ(recorder.calls_after_close.load(), 0) << "round " << round;
    total_calls += recorder.calls.load();
  }
  stop.store(true);
  fusion.join();
  EXPECT_GE(total_calls, 1000);
  EXPECT_GT(feed.drops().imu, 0u);
}

TEST(StudioFeedTest, AFullQueueDropsAndCountsInsteadOfBlockingTheTracker) {
  StudioFeedParams params;
  params.imu_capacity = 16;
  StudioFeed feed(params);
  for (int i = 0; i < 100; ++i) feed.on_imu(still_sample(i + 1, {0, 0, kG}));
  protocol::ImuSample s;
  int popped = 0;
  while (feed.pop_imu(s)) ++popped;
  EXPECT_GT(popped, 0);
  EXPECT_EQ(static_cast<uint64_t>(popped) + feed.drops().imu, 100u);
}

TEST(StudioFeedTest, TakeFrameCopiesOnlyANewerFrame) {
  StudioFeed feed;
  FrameView view;
  EXPECT_FALSE(feed.take_frame(view));
  vision::Frame frame;
  frame.image = cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  frame.index = 0;
  frame.t_host_ns = 42;
  feed.on_detection(frame, vision::CubeDetection{});
  ASSERT_TRUE(feed.take_frame(view));
  EXPECT_EQ(view.t_exposure_ns, 42);
  EXPECT_EQ(view.image.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));
  EXPECT_FALSE(feed.take_frame(view));  // the same frame again
  frame.index = 1;
  feed.on_detection(frame, vision::CubeDetection{});
  EXPECT_TRUE(feed.take_frame(view));
}

TEST(StudioStateTest, CountsTheImuRateAndTheLossFromTheDeviceClock) {
  StudioFeed feed;
  StudioState state(vision::CubeModel::default_model());
  // 1 kHz for 3 s with every tenth sample missing.
  for (int i = 0; i < 3000; ++i) {
    if (i % 10 == 9) continue;
    feed.on_imu(still_sample(1'000'000'000 + int64_t{i} * 1'000'000, {0, 0, kG}));
  }
  state.update(feed);
  EXPECT_NEAR(state.imu_loss_percent(), 10.0, 1.5);
  EXPECT_NEAR(state.imu_rate_hz(), 900.0, 30.0);
}

TEST(StudioStateTest, TheImuOnlyAttitudeFindsTheTiltAndIsComparedWithTheTruth) {
  StudioFeed feed;
  StudioState state(vision::CubeModel::default_model());
  // The cube rolled 30 deg about its x axis, still: gravity seen in B (= I for the default model).
  const Eigen::Quaterniond q_W_B(Eigen::AngleAxisd(30.0 * kDeg, Eigen::Vector3d::UnitX()));
  const Eigen::Vector3d acc_B = q_W_B.conjugate() * Eigen::Vector3d(0, 0, kG);
  state.set_truth([q_W_B](int64_t) {
    Truth t;
    t.T_Wsim_B.linear() = q_W_B.toRotationMatrix();
    t.T_C_B.translation() = Eigen::Vector3d(0, 0, 0.4);
    return t;
  });
  for (int i = 0; i < 4000; ++i)
    feed.on_imu(still_sample(1'000'000 + int64_t{i} * 1'000'000, acc_B));
  state.update(feed);
  EXPECT_LT(state.imu_tilt_error_deg(), 1.0);
  const std::vector<plot::Panel> panels = state.panels(Mode::kImu);
  ASSERT_EQ(panels.size(), 3u);
  // The roll series ends near 30 deg, and its truth is drawn beside it.
  const plot::Panel& attitude = panels[0];
  bool found = false;
  for (const plot::Series& s : attitude.series) {
    if (s.label == "roll") {
      found = true;
      EXPECT_NEAR(s.value.back(), 30.0, 1.0);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(attitude.series.size(), 6u);
}

TEST(StudioStateTest, TheMarkerPoseIsComparedWithTheTruthFrameByFrame) {
  StudioFeed feed;
  StudioState state(vision::CubeModel::default_model());
  state.set_truth([](int64_t) {
    Truth t;
    t.T_C_B.translation() = Eigen::Vector3d(0.005, 0.0, 0.4);  // 5 mm beside the measurement
    return t;
  });
  feed.on_imu(still_sample(1'000'000, {0, 0, kG}));
  for (int k = 0; k < 30; ++k) {
    tracker::CameraObservation o;
    o.t_exposure_ns = 1'000'000 + int64_t{k} * 33'000'000;
    o.frame_index = static_cast<uint64_t>(k);
    o.ok = k % 3 != 2;  // a third of the frames without the cube
    o.p_C_B = Eigen::Vector3d(0.0, 0.0, 0.4);
    feed.on_observation(o);
  }
  feed.on_imu(still_sample(1'100'000'000, {0, 0, kG}));
  state.update(feed);
  EXPECT_NEAR(state.marker_position_error_mm(), 5.0, 1e-6);
  EXPECT_NEAR(state.marker_rotation_error_deg(), 0.0, 1e-6);
  EXPECT_NEAR(state.detected_percent(), 66.7, 1.0);
  ASSERT_TRUE(state.last_marker_T_C_B().has_value());
  EXPECT_EQ(state.panels(Mode::kMarker).size(), 4u);  // position, attitude, rates, error
  EXPECT_EQ(state.panels(Mode::kFused).size(), 4u);
  EXPECT_EQ(state.panels(Mode::kGrip).size(), 2u);
}

TEST(StudioViewTest, TabsAreFoundWhereTheyAreDrawn) {
  EXPECT_EQ(tab_at(230, 20), Mode::kMarker);
  EXPECT_EQ(tab_at(230 + 130, 20), Mode::kImu);
  EXPECT_EQ(tab_at(230 + 3 * 130, 20), Mode::kGrip);
  EXPECT_FALSE(tab_at(100, 20).has_value());   // the title
  EXPECT_FALSE(tab_at(230, 200).has_value());  // below the bar
}

// The virtual cube (magenta) over a rendered cube that OpenCV really detected.
class StudioViewRenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    T_C_B_.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(2.6, Eigen::Vector3d::UnitX()))
                          .toRotationMatrix();
    T_C_B_.translation() = Eigen::Vector3d(0.0, 0.0, 0.35);
    const sim::CubeRenderer renderer(model_, intrinsics_);
    frame_.image = renderer.render(T_C_B_);
    frame_.frame_index = 1;
    frame_.t_exposure_ns = 1'000'000'000;
    vision::CubeDetector detector(model_, intrinsics_, vision::CubeDetectorParams{});
    frame_.detection = detector.detect(frame_.image, std::nullopt);
  }

  double magenta_in_camera(Mode mode, const StudioState& state, bool with_frame) const {
    StudioViewInputs in;
    in.mode = mode;
    in.state = &state;
    in.frame = with_frame ? &frame_ : nullptr;
    in.model = &model_;
    in.intrinsics = &intrinsics_;
    const cv::Mat image = render_studio(in);
    EXPECT_EQ(image.cols, 1600);
    EXPECT_EQ(image.rows, 900);
    cv::Mat mask;
    const cv::Mat camera = image(cv::Rect(0, 44, 960, 540));
    cv::inRange(camera, cv::Scalar(200, 0, 200), cv::Scalar(255, 70, 255), mask);
    return static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(mask.total());
  }

  vision::CubeModel model_ = vision::CubeModel::default_model();
  vision::CameraIntrinsics intrinsics_ = vision::CameraIntrinsics::ideal(640, 360, 500.0);
  Eigen::Isometry3d T_C_B_ = Eigen::Isometry3d::Identity();
  FrameView frame_;
};

TEST_F(StudioViewRenderTest, MarkerModeDrawsTheFramesOwnPoseOverTheCube) {
  ASSERT_TRUE(frame_.detection.pose.ok) << "the rendered cube was not detected";
  StudioFeed feed;
  StudioState state(model_);
  EXPECT_GT(magenta_in_camera(Mode::kMarker, state, true), 0.002);
  EXPECT_EQ(magenta_in_camera(Mode::kMarker, state, false), 0.0);
}

TEST_F(StudioViewRenderTest, FusedModeDrawsTheTrackersPoseAndNothingBeforeItHasOne) {
  StudioFeed feed;
  StudioState state(model_);
  EXPECT_EQ(magenta_in_camera(Mode::kFused, state, true), 0.0);  // no snapshot yet
  tracker::PoseSnapshot s;
  s.sequence = 1;
  s.t_ns = frame_.t_exposure_ns;
  s.state = tracker::TrackingState::kTracking;
  s.orientation_valid = s.position_valid = s.world_aligned = true;
  s.set_T_C_W(Eigen::Isometry3d::Identity());  // W = C: the snapshot's pose is the cube in C
  s.set_q_W_B(Eigen::Quaterniond(T_C_B_.linear()));
  s.set_p_W_B(T_C_B_.translation());
  feed.on_snapshot(s);
  state.update(feed);
  ASSERT_TRUE(state.fused_T_C_B().has_value());
  EXPECT_GT(magenta_in_camera(Mode::kFused, state, true), 0.002);
}

TEST(CalibrationGuideTest, AGyroscopeAtRestIsCalibratedAndSavedWithItsPlot) {
  const testing::TempDir dir("cubexr_studio_guide");
  CalibrationGuideParams params;
  params.device_id = "02cbe0e2e0ff";
  params.calibration_file = dir.path() / "device.json";
  CalibrationGuide guide(CalibrationKind::kGyro, params);
  const Eigen::Vector3d bias(0.010, -0.020, 0.005);
  sim::Rng rng(7);
  int64_t t = 1'000'000'000;
  for (int i = 0; i < 40'000 && !guide.finished(); ++i, t += 1'000'000) {
    const Eigen::Vector3d noise(0.002 * rng.normal(), 0.002 * rng.normal(), 0.002 * rng.normal());
    guide.add_imu(still_sample(t, {0.01, -0.02, kG}, bias + noise));
  }
  ASSERT_TRUE(guide.finished());
  EXPECT_FALSE(guide.panel().failed) << guide.panel().advice;
  EXPECT_NE(guide.panel().advice.find("saved"), std::string::npos);
  EXPECT_FALSE(guide.panel().result_lines.empty());
  EXPECT_FALSE(guide.panel().plot.empty());
  const imu::ImuCalibration saved = imu::load_calibration(*params.calibration_file);
  ASSERT_TRUE(saved.has_gyro);
  EXPECT_LT((saved.gyro_bias_rad_s - bias).norm(), 1e-3);
}

TEST(CalibrationGuideTest, AnAccelerometerThatNeverRestsIsNotSavedAndSaysWhy) {
  const testing::TempDir dir("cubexr_studio_guide");
  CalibrationGuideParams params;
  params.device_id = "02cbe0e2e0ff";
  params.calibration_file = dir.path() / "device.json";
  CalibrationGuide guide(CalibrationKind::kAccel, params);
  int64_t t = 1'000'000'000;
  // Turning all the time, for longer than the accelerometer run's time limit.
  for (int i = 0; i < 200'000 && !guide.finished(); ++i, t += 1'000'000) {
    const double a = 1e-3 * i;
    guide.add_imu(still_sample(t, {kG * std::sin(a), 0.0, kG * std::cos(a)}, {0.0, 1.0, 0.0}));
  }
  ASSERT_TRUE(guide.finished());
  EXPECT_TRUE(guide.panel().failed);
  EXPECT_NE(guide.panel().advice.find("not calibrated"), std::string::npos) << guide.panel().advice;
  EXPECT_FALSE(std::filesystem::exists(*params.calibration_file));
}

TEST(CameraCalibrationGuideTest, ABoardShownEveryWayCalibratesTheCameraAndSavesIt) {
  const testing::TempDir dir("cubexr_studio_camera");
  const vision::CameraIntrinsics camera = vision::testing::test_camera();
  CameraCalibrationGuideParams params;
  params.board.cols = 9;
  params.board.rows = 6;
  params.board.square_m = 0.03;
  params.target_views = 12;
  params.target_coverage = 0.5;
  params.out = dir.path() / "camera.yaml";
  CameraCalibrationGuide guide(params);
  const vision::testing::BoardTexture board = vision::testing::chessboard_texture(
      params.board.cols, params.board.rows, params.board.square_m, 100);
  const vision::testing::BoardViewRenderer renderer(camera);
  const auto poses = vision::testing::calibration_poses(camera, board, 24, 11);
  // Below the calibrator's minimum, space only says how many views are still needed.
  guide.calibrate_now();
  EXPECT_FALSE(guide.finished());
  EXPECT_NE(guide.panel().advice.find("needed"), std::string::npos) << guide.panel().advice;
  double t = 0.0;
  for (std::size_t i = 0; i < poses.size() && !guide.finished(); ++i) {
    const cv::Mat image = renderer.render(board, poses[i], 1.5, 200 + i);
    guide.add_frame(image, t);
    guide.add_frame(image, t + 0.1);  // the same board again, too soon: not a new view
    t += 1.0;
  }
  ASSERT_TRUE(guide.finished()) << guide.panel().advice;
  EXPECT_FALSE(guide.panel().failed) << guide.panel().advice;
  EXPECT_GE(guide.calibrator().view_count(), 12);
  EXPECT_FALSE(guide.panel().plot.empty());  // the coverage map
  EXPECT_EQ(guide.panel().result_lines.size(), 3u);
  const vision::CameraIntrinsics saved = vision::load_intrinsics(params.out.string());
  EXPECT_NEAR(saved.fx(), camera.fx(), 0.01 * camera.fx());
  EXPECT_NEAR(saved.cy(), camera.cy(), 0.01 * camera.cy());
}

TEST(CameraCalibrationGuideTest, FramesWithoutABoardAddNoView) {
  const testing::TempDir dir("cubexr_studio_camera");
  CameraCalibrationGuideParams params;
  params.out = dir.path() / "camera.yaml";
  CameraCalibrationGuide guide(params);
  const cv::Mat grey(360, 640, CV_8UC1, cv::Scalar(90));
  for (int i = 0; i < 5; ++i) guide.add_frame(grey, i);
  EXPECT_EQ(guide.calibrator().view_count(), 0);
  EXPECT_FALSE(guide.last_detection().found);
  EXPECT_NE(guide.panel().advice.find("no board"), std::string::npos);
  EXPECT_THROW(CameraCalibrationGuide(CameraCalibrationGuideParams{}), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::tools::studio

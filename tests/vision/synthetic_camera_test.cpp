// The synthetic camera: rendered frames of a moving cube with host time stamps.
#include "core/sim/synthetic_camera.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "core/protocol/host_clock.hpp"

namespace cubexr::sim {
namespace {

SyntheticCameraParams small_params() {
  SyntheticCameraParams p;
  p.fps = 50;
  p.start_host_ns = 1'000'000'000;
  p.frame_count = 5;
  return p;
}

CubeRenderer small_renderer() {
  return CubeRenderer(vision::CubeModel::default_model(),
                      vision::CameraIntrinsics::ideal(320, 240, 300));
}

TEST(SyntheticCamera, ReadsFramesWithIncreasingTimestampsShowingTheCube) {
  SyntheticCamera camera(small_renderer(), make_motion("slow", 3), small_params());
  EXPECT_EQ(camera.describe(), "synthetic:320x240@50");
  vision::Frame frame;
  int64_t last_ns = -1;
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  for (uint64_t i = 0; i < 5; ++i) {
    ASSERT_TRUE(camera.read(frame));
    EXPECT_EQ(frame.index, i);
    EXPECT_EQ(frame.t_host_ns, 1'000'000'000 + static_cast<int64_t>(i) * 20'000'000);
    EXPECT_GT(frame.t_host_ns, last_ns);
    last_ns = frame.t_host_ns;
    ASSERT_EQ(frame.image.type(), CV_8UC1);
    ASSERT_EQ(frame.image.size(), cv::Size(320, 240));
    // Not blank: the cube's white and black are there, and its marker decodes.
    double lo = 0, hi = 0;
    cv::minMaxLoc(frame.image, &lo, &hi);
    EXPECT_GT(hi - lo, 100.0);
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(frame.image, dictionary, corners, ids);
    EXPECT_GE(ids.size(), 1u);
  }
  EXPECT_FALSE(camera.read(frame));
}

TEST(SyntheticCamera, DefaultCameraLooksAtTheCubeFromTheFront) {
  const SyntheticCamera camera(small_renderer(), make_motion("rest", 1), small_params());
  const Eigen::Isometry3d T_C_B = camera.T_C_B(0);
  EXPECT_NEAR(T_C_B.translation().x(), 0.0, 1e-9);
  EXPECT_NEAR(T_C_B.translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(T_C_B.translation().z(), 0.6, 1e-9);
  // The upright cube shows its -y face: its normal points back at the camera (-z_C).
  const Eigen::Vector3d n_C = T_C_B.linear() * Eigen::Vector3d(0, -1, 0);
  EXPECT_NEAR(n_C.z(), -1.0, 1e-9);
  const auto visible = camera.renderer().visible_markers(T_C_B);
  ASSERT_EQ(visible.size(), 1u);
  EXPECT_EQ(visible[0].id, 3);  // "-y": 3 in the default model
}

TEST(SyntheticCamera, FramesFollowTheMotionAndSeedsDiffer) {
  SyntheticCameraParams p = small_params();
  SyntheticCamera camera(small_renderer(), make_motion("fast", 5), p);
  vision::Frame a, b;
  ASSERT_TRUE(camera.read(a));
  ASSERT_TRUE(camera.read(b));
  EXPECT_GT(cv::norm(a.image, b.image, cv::NORM_L1), 0.0);
  EXPECT_GT((camera.T_C_B(0).translation() - camera.T_C_B(1).translation()).norm() +
                Eigen::AngleAxisd(camera.T_C_B(0).linear().transpose() * camera.T_C_B(1).linear())
                    .angle(),
            1e-4);
}

TEST(SyntheticCamera, ExposureBlursTheMovingCube) {
  SyntheticCameraParams p = small_params();
  p.render.read_noise = 0;
  SyntheticCamera sharp(small_renderer(), make_motion("fast", 5), p);
  p.render.exposure_s = 0.03;
  SyntheticCamera blurred(small_renderer(), make_motion("fast", 5), p);
  vision::Frame a, b;
  ASSERT_TRUE(sharp.read(a));
  ASSERT_TRUE(blurred.read(b));
  // Blur spreads the edges: fewer strong horizontal gradients.
  const auto strong_edges = [](const cv::Mat& image) {
    cv::Mat dx;
    cv::Sobel(image, dx, CV_32F, 1, 0);
    return cv::countNonZero(cv::abs(dx) > 400);
  };
  EXPECT_GT(cv::norm(a.image, b.image, cv::NORM_INF), 20.0);
  EXPECT_LT(strong_edges(b.image), strong_edges(a.image));
}

TEST(SyntheticCamera, PacedReadWaitsForTheFrameTime) {
  SyntheticCameraParams p = small_params();
  p.paced = true;
  p.start_host_ns = -1;  // now
  p.fps = 100;
  p.frame_count = 3;
  SyntheticCamera camera(small_renderer(), make_motion("rest", 1), p);
  vision::Frame frame;
  while (camera.read(frame)) {
    EXPECT_GE(protocol::host_now_ns(), frame.t_host_ns);
  }
  EXPECT_EQ(frame.index, 2u);
}

TEST(SyntheticCamera, PacedReaderThatFallsBehindGetsTheNewestFrame) {
  SyntheticCameraParams p = small_params();
  p.paced = true;
  p.start_host_ns = -1;
  p.fps = 100;
  p.frame_count = 0;  // endless
  SyntheticCamera camera(small_renderer(), make_motion("rest", 1), p);
  vision::Frame frame;
  ASSERT_TRUE(camera.read(frame));
  const uint64_t first = frame.index;
  const uint64_t skipped_before = camera.skipped();
  const int64_t first_t_ns = frame.t_host_ns;
  std::this_thread::sleep_for(std::chrono::milliseconds(105));  // 10 more frames exposed meanwhile
  const int64_t read_ns = protocol::host_now_ns();
  ASSERT_TRUE(camera.read(frame));
  EXPECT_GE(frame.index, first + 10);
  EXPECT_EQ(camera.skipped() - skipped_before, frame.index - first - 1);
  // It is the newest frame exposed when the read began (within a frame period before it), and its
  // stamp is its exposure on the 100 Hz grid, not the time it was read (rendering takes a while,
  // longer in a sanitizer build): no wall-clock margin.
  constexpr int64_t kPeriodNs = 10'000'000;
  EXPECT_GE(frame.t_host_ns, read_ns - kPeriodNs);
  EXPECT_LE(frame.t_host_ns, protocol::host_now_ns());
  EXPECT_NEAR(static_cast<double>(frame.t_host_ns - first_t_ns),
              static_cast<double>(frame.index - first) * kPeriodNs, 1000.0);
}

TEST(SyntheticCamera, RejectsBadParams) {
  SyntheticCameraParams p = small_params();
  p.fps = 0;
  EXPECT_THROW(SyntheticCamera(small_renderer(), make_motion("rest", 1), p), std::invalid_argument);
  EXPECT_THROW(SyntheticCamera(small_renderer(), nullptr, small_params()), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::sim

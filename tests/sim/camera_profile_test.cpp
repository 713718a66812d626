// The named camera profiles: what each contains, the lookup's error, and part 5's trade (a short
// exposure smears less and is noisier).
#include "core/sim/camera_profile.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace cubexr::sim {
namespace {

using vision::CameraIntrinsics;
using vision::CubeModel;

TEST(CameraProfile, EachNameGivesItsProfile) {
  for (const std::string& name : camera_profile_names()) {
    EXPECT_EQ(camera_profile(name).name, name);
    EXPECT_FALSE(camera_profile(name).summary.empty());
  }
  const CameraProfile ideal = camera_profile("ideal");
  EXPECT_FALSE(ideal.hand);
  EXPECT_FALSE(ideal.render.camera.has_value());
  EXPECT_EQ(ideal.render.exposure_s, 0.0);
  EXPECT_EQ(ideal.render.gamma, 2.2);

  const CameraProfile webcam = camera_profile("webcam");
  EXPECT_TRUE(webcam.hand);
  EXPECT_EQ(webcam.render.exposure_s, 0.010);
  EXPECT_EQ(webcam.render.readout_s, 0.0);
  ASSERT_TRUE(webcam.render.camera.has_value());
  const CameraPipelineParams& c = *webcam.render.camera;
  EXPECT_TRUE(c.auto_exposure);
  EXPECT_EQ(c.tone.kind, ToneCurve::Kind::kSrgb);
  EXPECT_EQ(c.sharpen_amount, 0.8);
  EXPECT_EQ(c.sharpen_radius_px, 1.5);
  EXPECT_EQ(c.jpeg_quality, 80);
  EXPECT_GT(c.vignetting, 0.0);
  EXPECT_GT(c.shot_noise, 0.0);

  const CameraProfile short_exposure = camera_profile("webcam-short");
  EXPECT_EQ(short_exposure.render.exposure_s, 0.002);
  EXPECT_TRUE(short_exposure.hand);
  EXPECT_GT(camera_profile("webcam-rolling").render.readout_s, 0.0);

  const CameraProfile linear = camera_profile("linear");
  ASSERT_TRUE(linear.render.camera.has_value());
  EXPECT_EQ(linear.render.camera->tone.kind, ToneCurve::Kind::kLinear);
  EXPECT_EQ(linear.render.camera->sharpen_amount, 0.0);
  EXPECT_EQ(linear.render.camera->jpeg_quality, 0);
  EXPECT_FALSE(linear.hand);
}

TEST(CameraProfile, AnUnknownNameListsTheKnownOnes) {
  try {
    (void)camera_profile("webcam2");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("webcam2"), std::string::npos);
    for (const std::string& name : camera_profile_names()) {
      EXPECT_NE(what.find(name), std::string::npos) << what;
    }
  }
  EXPECT_THROW((void)camera_profile(""), std::invalid_argument);
  EXPECT_THROW((void)camera_profile("Ideal"), std::invalid_argument);
}

TEST(CameraProfile, AppliesToASyntheticCamera) {
  SyntheticCameraParams p;
  p.render.seed = 42;
  apply_camera_profile(camera_profile("webcam"), 7, p);
  ASSERT_TRUE(p.hand.has_value());
  EXPECT_EQ(p.hand->finger_width_m, HandModel::variant(7).finger_width_m);
  EXPECT_EQ(p.render.seed, 42u);
  EXPECT_EQ(p.render.exposure_s, 0.010);
  apply_camera_profile(camera_profile("ideal"), 7, p);
  EXPECT_FALSE(p.hand.has_value());
  EXPECT_EQ(p.render.exposure_s, 0.0);
}

// The steepest rise (grey levels per pixel) across the cube's left silhouette (x = 160 - 0.03 /
// 0.37 * 300 = 135.7 px), on the mean of rows 105-135 (the noise averages out, the edge does not).
double edge_slope(const cv::Mat& image) {
  cv::Mat rows;
  image(cv::Rect(120, 105, 30, 31)).convertTo(rows, CV_64F);
  cv::Mat profile;
  cv::reduce(rows, profile, 0, cv::REDUCE_AVG);
  double best = 0;
  for (int x = 5; x < 22; ++x) best = std::max(best, profile.at<double>(0, x + 1) - profile.at<double>(0, x));
  return best;
}

TEST(CameraProfile, AShortExposureSmearsLessAndIsNoisier) {
  const CubeRenderer renderer(CubeModel::default_model(), CameraIntrinsics::ideal(320, 240, 300));
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  T_C_B.translation() = Eigen::Vector3d(0, 0, 0.4);
  const auto render = [&](const std::string& name) {
    RenderParams p = camera_profile(name).render;
    p.v_C_m_s = Eigen::Vector3d(1.0, 0, 0);  // 10 mm in 10 ms: 7.5 px at 0.4 m
    p.seed = 3;
    return renderer.render(T_C_B, p);
  };
  const cv::Mat normal = render("webcam"), short_exposure = render("webcam-short");
  // 8 px of smear against 1.6: the short exposure's edge is far steeper.
  EXPECT_GT(edge_slope(short_exposure), 2.0 * edge_slope(normal));
  // Noise in the background (a patch far from the cube, corrected for the vignetting's slope by
  // differencing neighbours): the high gain shows.
  const auto noise = [](const cv::Mat& image) {
    cv::Mat a, b, diff;
    image(cv::Rect(20, 100, 60, 40)).convertTo(a, CV_32F);
    image(cv::Rect(21, 100, 60, 40)).convertTo(b, CV_32F);
    cv::subtract(a, b, diff);
    cv::Scalar mean, sd;
    cv::meanStdDev(diff, mean, sd);
    return sd[0];
  };
  EXPECT_GT(noise(short_exposure), 1.5 * noise(normal));
  // Auto exposure keeps their brightness alike.
  EXPECT_NEAR(cv::mean(short_exposure)[0], cv::mean(normal)[0], 6.0);
}

}  // namespace
}  // namespace cubexr::sim

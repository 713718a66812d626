// Interleaved motion sampling (RenderParams::interleave_motion_samples, the webcam profiles'
// real-time blur): each sub-pixel sample sees one sub-frame, and the image still matches the exact
// mean of the sub-frames.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/sim/cube_renderer.hpp"

namespace cubexr::sim {
namespace {

TEST(MotionSampling, InterleavedMatchesTheMeanOfTheSubFrames) {
  const CubeRenderer renderer(vision::CubeModel::default_model(),
                              vision::CameraIntrinsics::ideal(320, 240, 300));
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  T_C_B.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_C_B.translation() = Eigen::Vector3d(0, 0, 0.4);
  RenderParams p;
  p.read_noise = 0;
  p.gamma = 1.0;
  p.exposure_s = 0.010;
  p.v_C_m_s = Eigen::Vector3d(1.0, 0.3, 0);  // ~8 px of smear
  p.w_C_rad_s = Eigen::Vector3d(0, 0, 3.0);
  p.supersample = 4;
  p.motion_samples = 16;
  const cv::Mat exact = renderer.render(T_C_B, p);
  p.interleave_motion_samples = true;
  const cv::Mat interleaved = renderer.render(T_C_B, p);
  cv::Mat diff;
  cv::absdiff(exact, interleaved, diff);
  // Each pixel's 16 samples see all 16 sub-frames, at other sub-pixel offsets: the blur is the
  // same to a few grey levels where it is steep, and the mean over the cube does not move.
  EXPECT_LT(cv::mean(diff)[0], 0.5);
  // A pixel sees each sub-frame at one point, not over its area: at a marker cell's corner a few
  // differ by a quarter of the contrast; 99 % of them by less than 6 %.
  double worst = 0;
  cv::minMaxLoc(diff, nullptr, &worst);
  EXPECT_LT(worst, 0.4 * 255);
  EXPECT_GT(worst, 0.0);  // it is another sampling, not the same one
  EXPECT_LT(cv::countNonZero(diff > 15), static_cast<int>(0.01 * static_cast<double>(diff.total())));
  EXPECT_NEAR(cv::mean(interleaved)[0], cv::mean(exact)[0], 0.05);
  // And it is still a blur: far from the sharp render.
  RenderParams still = p;
  still.exposure_s = 0;
  EXPECT_GT(cv::norm(renderer.render(T_C_B, still), interleaved, cv::NORM_INF), 60.0);
}

}  // namespace
}  // namespace cubexr::sim

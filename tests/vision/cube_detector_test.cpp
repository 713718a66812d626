// The cube detector on rendered frames (core/sim CubeRenderer): pose accuracy, the measured tone
// curve, and the tracking mode with its fall-back.
#include "core/vision/cube_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "core/sim/cube_renderer.hpp"

namespace cubexr::vision {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d pose(double z_m, const Eigen::Quaterniond& q, double x_m = 0, double y_m = 0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(x_m, y_m, z_m);
  return t;
}

// A corner of the cube towards the camera: three faces visible.
Eigen::Quaterniond three_faces(double spin_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(spin_rad, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(2.4, Eigen::Vector3d(1, -1, 0).normalized()));
}

class CubeDetectorTest : public ::testing::Test {
 protected:
  CameraIntrinsics cam_ = CameraIntrinsics::ideal(1280, 720, 900.0);
  CubeModel cube_ = CubeModel::default_model();
  sim::CubeRenderer renderer_{cube_, cam_};

  sim::RenderParams render_params(double gamma, uint64_t seed) const {
    sim::RenderParams rp;
    rp.gamma = gamma;
    rp.blur_px = 0.6;
    rp.read_noise = 2.0 / 255.0;
    rp.seed = seed;
    return rp;
  }
};

TEST_F(CubeDetectorTest, PoseAtHalfAMetreWithinAMillimetreAndAThirdOfADegree) {
  CubeDetector detector(cube_, cam_);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> spin(0, 2 * std::numbers::pi), lateral(-0.05, 0.05);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Isometry3d truth = pose(0.5, three_faces(spin(rng)), lateral(rng), lateral(rng));
    const cv::Mat image = renderer_.render(truth, render_params(2.2, static_cast<uint64_t>(i + 1)));
    const CubeDetection& d = detector.detect(image);
    ASSERT_TRUE(d.pose.ok) << i;
    EXPECT_GE(d.pose.marker_ids.size(), 2u) << i;
    EXPECT_LT((d.pose.p_C_B - truth.translation()).norm(), 1e-3) << i;
    EXPECT_LT(d.pose.q_C_B.angularDistance(Eigen::Quaterniond(truth.linear())), 0.3 * kDeg) << i;
    EXPECT_LT(d.pose.reprojection_rms_px, 0.5) << i;
  }
}

// The tone curve matters to the refinement: the camera's gamma gives sub-millimetre poses for
// linear and gamma-encoded cameras alike; assuming 2.2 on a linear camera, without the edge-bias
// correction, biases the depth.
TEST_F(CubeDetectorTest, TheCamerasGammaMattersForDepth) {
  const Eigen::Isometry3d truth = pose(0.5, three_faces(1.0));
  for (const double gamma : {1.0, 2.2}) {
    CubeDetectorParams matched;
    matched.markers.gamma = gamma;
    CubeDetector detector(cube_, cam_, matched);
    const cv::Mat image = renderer_.render(truth, render_params(gamma, 9));
    const CubeDetection& d = detector.detect(image);
    ASSERT_TRUE(d.pose.ok) << gamma;
    EXPECT_LT((d.pose.p_C_B - truth.translation()).norm(), 1e-3) << gamma;
  }
  const cv::Mat linear_image = renderer_.render(truth, render_params(1.0, 9));
  CubeDetectorParams wrong_params;
  wrong_params.markers.gamma = 2.2;
  wrong_params.edge_bias.enabled = false;  // the fixed curve alone (edge_bias_test: corrected)
  CubeDetector wrong(cube_, cam_, wrong_params);
  CubeDetectorParams right_params;
  right_params.markers.gamma = 1.0;
  CubeDetector right(cube_, cam_, right_params);
  const double err_wrong = (wrong.detect(linear_image).pose.p_C_B - truth.translation()).norm();
  const double err_right = (right.detect(linear_image).pose.p_C_B - truth.translation()).norm();
  EXPECT_GT(err_wrong, 2.0 * err_right);
}

TEST_F(CubeDetectorTest, TrackingModeSearchesPredictedRegionsAndFallsBack) {
  CubeDetector detector(cube_, cam_);
  const Eigen::Isometry3d truth = pose(0.6, three_faces(2.0), 0.05, -0.03);
  const cv::Mat image = renderer_.render(truth, render_params(2.2, 11));
  Eigen::Isometry3d predicted = truth;
  predicted.translation() += Eigen::Vector3d(0.008, -0.004, 0.01);
  const CubeDetection& d = detector.detect(image, predicted);
  ASSERT_TRUE(d.pose.ok);
  EXPECT_TRUE(d.searched_rois);
  EXPECT_FALSE(d.fell_back_to_full_frame);
  EXPECT_LT((d.pose.p_C_B - truth.translation()).norm(), 1e-3);

  // A prediction far off (the cube moved out of the predicted regions): full frame.
  Eigen::Isometry3d far_off = truth;
  far_off.translation() += Eigen::Vector3d(0.25, 0.12, 0.0);
  const CubeDetection& f = detector.detect(image, far_off);
  ASSERT_TRUE(f.pose.ok);
  EXPECT_TRUE(f.fell_back_to_full_frame);
  EXPECT_LT((f.pose.p_C_B - truth.translation()).norm(), 1e-3);
}

TEST_F(CubeDetectorTest, NoCubeNoPoseAndBadImageTypeThrows) {
  CubeDetector detector(cube_, cam_);
  sim::RenderParams rp = render_params(2.2, 13);
  rp.background_clutter = true;
  const cv::Mat empty_view = renderer_.render(pose(-1.0, Eigen::Quaterniond::Identity(), 20.0), rp);
  const CubeDetection& d = detector.detect(empty_view);
  EXPECT_FALSE(d.pose.ok);
  EXPECT_TRUE(d.markers.empty());
  EXPECT_THROW(detector.detect(cv::Mat(10, 10, CV_32F, cv::Scalar(0))), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::vision

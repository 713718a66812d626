// Single-marker pose (homography, seed eq. 2.6-2.7, and IPPE) on synthetic corners projected at
// known poses.
#include "core/vision/marker_pose.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/angles.hpp"
#include "tests/vision/pose_test_helpers.hpp"

namespace cubexr::vision {
namespace {

constexpr double kMarkerSize = 0.040;
using cubexr::test::kDeg;
using cubexr::test::kPi;

using namespace pose_test;  // tests/vision/pose_test_helpers.hpp

Eigen::Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

// A marker at `distance_m`, its centre on a random ray through the central image region, its
// normal tilted up to `max_tilt` from the line of sight, turned randomly about the normal.
Eigen::Isometry3d random_marker_pose(std::mt19937& rng, double distance_m, double max_tilt,
                                     const CameraIntrinsics& cam) {
  std::uniform_real_distribution<double> tilt(0.0, max_tilt), spin(-kPi, kPi);
  const Eigen::Vector3d ray = random_central_ray(rng, cam);
  // Normal towards the camera, then tilted about an axis perpendicular to the line of sight.
  const Eigen::Quaterniond facing =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), -ray);
  const Eigen::Vector3d tilt_axis = ray.cross(random_unit(rng)).normalized();
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(tilt(rng), tilt_axis) * facing *
                             Eigen::AngleAxisd(spin(rng), Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = distance_m * ray;
  return T;
}

MarkerObservation observe(const Eigen::Isometry3d& T_C_M, const CameraIntrinsics& cam,
                          double noise_px, std::mt19937& rng) {
  std::vector<cv::Point3d> p_C;
  for (const cv::Point3d& c : marker_corners_M(kMarkerSize)) {
    const Eigen::Vector3d p = T_C_M * Eigen::Vector3d(c.x, c.y, c.z);
    p_C.emplace_back(p.x(), p.y(), p.z());
  }
  std::vector<cv::Point2d> px;
  project_points(cam, p_C, px);
  std::normal_distribution<double> noise(0.0, 1.0);
  MarkerObservation m;
  m.id = 7;
  m.corner_sigma_px = noise_px > 0 ? noise_px : 0.3;
  for (size_t i = 0; i < 4; ++i) {
    m.corners_px[i] = px[i] + cv::Point2d(noise_px * noise(rng), noise_px * noise(rng));
  }
  return m;
}

TEST(MarkerPose, CornersInOpenCvIppeSquareOrder) {
  // OpenCV 4.6 SOLVEPNP_IPPE_SQUARE: (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2).
  const auto c = marker_corners_M(0.04);
  EXPECT_EQ(c[0], cv::Point3d(-0.02, 0.02, 0));
  EXPECT_EQ(c[1], cv::Point3d(0.02, 0.02, 0));
  EXPECT_EQ(c[2], cv::Point3d(0.02, -0.02, 0));
  EXPECT_EQ(c[3], cv::Point3d(-0.02, -0.02, 0));
}

class MarkerPoseCameras : public ::testing::TestWithParam<bool> {
 protected:
  CameraIntrinsics camera() const { return pose_test::test_camera(GetParam()); }
};

TEST_P(MarkerPoseCameras, NoiseFreeCornersGiveTheExactPose) {
  const CameraIntrinsics cam = camera();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> dist(0.3, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Isometry3d truth = random_marker_pose(rng, dist(rng), 60 * kDeg, cam);
    const MarkerObservation m = observe(truth, cam, 0.0, rng);

    const PoseEstimate h = marker_pose_homography(m, kMarkerSize, cam);
    ASSERT_TRUE(h.ok) << "trial " << trial;
    EXPECT_LT(position_error(h, truth), 1e-6) << "trial " << trial;
    EXPECT_LT(angle_error(h, truth), 1e-6) << "trial " << trial;
    EXPECT_LT(h.reprojection_rms_px, 1e-6);
    EXPECT_EQ(h.corners_used, 4);
    ASSERT_EQ(h.marker_ids, std::vector<int>{7});

    const std::vector<PoseEstimate> ippe = marker_pose_ippe(m, kMarkerSize, cam);
    ASSERT_FALSE(ippe.empty()) << "trial " << trial;
    EXPECT_LT(position_error(ippe[0], truth), 1e-6) << "trial " << trial;
    EXPECT_LT(angle_error(ippe[0], truth), 1e-6) << "trial " << trial;
    for (size_t i = 1; i < ippe.size(); ++i) {
      EXPECT_LE(ippe[i - 1].reprojection_rms_px, ippe[i].reprojection_rms_px);
    }
  }
}

TEST_P(MarkerPoseCameras, NoisyCornersAtHalfAMetre) {
  // 0.05 px corner noise, 0.5 m, tilts up to 50°, 300 poses. Measured (ideal camera):
  // homography median 1.3 mm / 1.1°, p95 6 mm / 4.5°: the seed's decomposition takes the
  // orientation from the homography's perspective terms, which a 72 px marker barely constrains
  // (errors grow with Z/s). IPPE, lower-error solution: median 0.25 mm / 0.13°.
  const CameraIntrinsics cam = camera();
  std::mt19937 rng(12);
  std::vector<double> h_pos, h_ang, i_pos, i_ang;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Isometry3d truth = random_marker_pose(rng, 0.5, 50 * kDeg, cam);
    const MarkerObservation m = observe(truth, cam, 0.05, rng);
    const PoseEstimate h = marker_pose_homography(m, kMarkerSize, cam);
    ASSERT_TRUE(h.ok);
    h_pos.push_back(position_error(h, truth));
    h_ang.push_back(angle_error(h, truth));
    const std::vector<PoseEstimate> ippe = marker_pose_ippe(m, kMarkerSize, cam);
    ASSERT_FALSE(ippe.empty());
    i_pos.push_back(position_error(ippe[0], truth));
    i_ang.push_back(angle_error(ippe[0], truth));
  }
  std::printf(
      "0.5 m, 0.05 px: homography median %.3f mm %.3f deg p95 %.3f mm %.3f deg; "
      "IPPE median %.3f mm %.3f deg p95 %.3f mm %.3f deg\n",
      percentile(h_pos, 0.5) * 1e3, percentile(h_ang, 0.5) / kDeg, percentile(h_pos, 0.95) * 1e3,
      percentile(h_ang, 0.95) / kDeg, percentile(i_pos, 0.5) * 1e3, percentile(i_ang, 0.5) / kDeg,
      percentile(i_pos, 0.95) * 1e3, percentile(i_ang, 0.95) / kDeg);
  EXPECT_LT(percentile(h_pos, 0.5), 2.0e-3);
  EXPECT_LT(percentile(h_ang, 0.5), 1.7 * kDeg);
  EXPECT_LT(percentile(h_pos, 0.95), 10e-3);
  EXPECT_LT(percentile(i_pos, 0.5), 0.4e-3);
  EXPECT_LT(percentile(i_ang, 0.5), 0.25 * kDeg);
  EXPECT_LT(percentile(i_pos, 0.95), 1.5e-3);
  // IPPE is the better single-marker method.
  EXPECT_LT(percentile(i_pos, 0.5), percentile(h_pos, 0.5));
  EXPECT_LT(percentile(i_ang, 0.5), percentile(h_ang, 0.5));
}

INSTANTIATE_TEST_SUITE_P(IdealAndDistorted, MarkerPoseCameras, ::testing::Bool(), camera_name);

TEST(MarkerPose, BothIppeSolutionsAreThePlanarAmbiguity) {
  // A small, distant, tilted marker: the two solutions reproject almost equally well and differ
  // by roughly twice the tilt. Tilted exactly about the marker's x axis, the case where OpenCV's
  // closed-form IPPE_SQUARE returns NaN and the 45°-turned IPPE answers instead.
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900);
  std::mt19937 rng(13);
  const Eigen::Isometry3d truth =
      random_marker_pose(rng, 1.2, 0.0, cam) *
      Eigen::Isometry3d(Eigen::AngleAxisd(25 * kDeg, Eigen::Vector3d::UnitX()));
  const MarkerObservation m = observe(truth, cam, 0.0, rng);
  const std::vector<PoseEstimate> ippe = marker_pose_ippe(m, kMarkerSize, cam);
  ASSERT_EQ(ippe.size(), 2u);
  EXPECT_LT(angle_error(ippe[0], truth), 1e-6);
  const double between = ippe[0].q_C_B.angularDistance(ippe[1].q_C_B);
  EXPECT_GT(between, 35 * kDeg);
  EXPECT_LT(between, 65 * kDeg);
  EXPECT_LT(ippe[1].reprojection_rms_px, 1.0);
  EXPECT_GT(ippe[1].p_C_B.z(), 0.0);
}

TEST(MarkerPose, CovarianceMatchesMonteCarloSpread) {
  // A 30°-tilted marker at 0.5 m with 0.3 px noise: the flip is far off, so the error is the
  // linearised one. Each diagonal of the sample covariance within a factor 1.5 of the predicted.
  const CameraIntrinsics cam = distorted_camera();
  std::mt19937 rng(14);
  const Eigen::Isometry3d truth =
      random_marker_pose(rng, 0.5, 0.0, cam) *
      Eigen::Isometry3d(Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitY()));
  Eigen::Matrix<double, 6, 6> sample = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> predicted = Eigen::Matrix<double, 6, 6>::Zero();
  constexpr int kTrials = 500;
  for (int trial = 0; trial < kTrials; ++trial) {
    const PoseEstimate h = marker_pose_ippe(observe(truth, cam, 0.3, rng), kMarkerSize, cam)[0];
    const Eigen::AngleAxisd d(Eigen::Quaterniond(truth.linear()) * h.q_C_B.conjugate());
    Eigen::Matrix<double, 6, 1> e;
    e << d.angle() * d.axis(), truth.translation() - h.p_C_B;
    sample += e * e.transpose() / kTrials;
    predicted += h.covariance / kTrials;
  }
  for (int i = 0; i < 6; ++i) {
    const double ratio = sample(i, i) / predicted(i, i);
    EXPECT_GT(ratio, 1 / 1.5) << "diagonal " << i;
    EXPECT_LT(ratio, 1.5) << "diagonal " << i;
  }
}

TEST(MarkerPose, DegenerateCornersAreRejected) {
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900);
  MarkerObservation collinear;
  collinear.corners_px = {cv::Point2d(100, 100), cv::Point2d(150, 100), cv::Point2d(200, 100),
                          cv::Point2d(250, 100)};
  EXPECT_FALSE(marker_pose_homography(collinear, kMarkerSize, cam).ok);
  EXPECT_TRUE(marker_pose_ippe(collinear, kMarkerSize, cam).empty());

  MarkerObservation bow_tie;  // corners 1 and 2 swapped: not a quadrilateral
  bow_tie.corners_px = {cv::Point2d(100, 100), cv::Point2d(150, 150), cv::Point2d(150, 100),
                        cv::Point2d(100, 150)};
  EXPECT_FALSE(marker_pose_homography(bow_tie, kMarkerSize, cam).ok);
  EXPECT_TRUE(marker_pose_ippe(bow_tie, kMarkerSize, cam).empty());

  MarkerObservation not_finite;
  not_finite.corners_px = {cv::Point2d(100, 100), cv::Point2d(150, 100),
                           cv::Point2d(150, std::nan("")), cv::Point2d(100, 150)};
  EXPECT_FALSE(marker_pose_homography(not_finite, kMarkerSize, cam).ok);
  EXPECT_TRUE(marker_pose_ippe(not_finite, kMarkerSize, cam).empty());

  MarkerObservation fine;
  fine.corners_px = {cv::Point2d(100, 100), cv::Point2d(150, 100), cv::Point2d(150, 150),
                     cv::Point2d(100, 150)};
  EXPECT_FALSE(marker_pose_homography(fine, 0.0, cam).ok);  // no size
  EXPECT_TRUE(marker_pose_homography(fine, kMarkerSize, cam).ok);
}

TEST(MarkerPose, ReprojectionJacobianMatchesCentralDifferences) {
  // J is wrt [left rotation in C, position in C] through the distorted camera.
  const CameraIntrinsics cam = distorted_camera();
  std::mt19937 rng(15);
  const Eigen::Isometry3d T = random_marker_pose(rng, 0.4, 50 * kDeg, cam);
  const auto c = marker_corners_M(kMarkerSize);
  const std::vector<cv::Point3d> p_O(c.begin(), c.end());
  const std::vector<cv::Point2d> zero(4, cv::Point2d(0, 0));
  const Reprojection rep = reproject(T, p_O, zero, cam);
  constexpr double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::Isometry3d plus = T, minus = T;
    if (k < 3) {
      plus.linear() = Eigen::AngleAxisd(h, Eigen::Vector3d::Unit(k)) * T.linear();
      minus.linear() = Eigen::AngleAxisd(-h, Eigen::Vector3d::Unit(k)) * T.linear();
    } else {
      plus.translation()(k - 3) += h;
      minus.translation()(k - 3) -= h;
    }
    // residual = observed - projected, so the projection derivative is minus its difference.
    const Eigen::VectorXd numeric = -(reproject(plus, p_O, zero, cam).residual_px -
                                      reproject(minus, p_O, zero, cam).residual_px) /
                                    (2 * h);
    EXPECT_LT((numeric - rep.jacobian.col(k)).norm(), 1e-4 * (1.0 + numeric.norm()))
        << "column " << k;
  }
  EXPECT_THROW(reproject(T, p_O, std::vector<cv::Point2d>(3), cam), std::invalid_argument);
  PoseEstimate pose;
  EXPECT_THROW(fill_pose_quality(pose, p_O, zero, std::vector<double>(2, 0.3), cam),
               std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::vision

// The joint cube pose on synthetic corners: the default cube's marker corners projected at known
// poses, with Gaussian corner noise.
#include "core/vision/cube_pose.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/vision/marker_pose.hpp"
#include "tests/support/angles.hpp"
#include "tests/vision/pose_test_helpers.hpp"

namespace cubexr::vision {
namespace {

using cubexr::test::kDeg;
using cubexr::test::kPi;

using namespace pose_test;  // tests/vision/pose_test_helpers.hpp

Eigen::Quaterniond random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

// Angle between a face's normal and the direction from its centre to the camera.
double face_view_angle(const CubeModel& model, const CubeFace& face,
                       const Eigen::Isometry3d& T_C_B) {
  const Eigen::Vector3d centre_C = T_C_B * model.face_centre_B(face);
  const Eigen::Vector3d normal_C = T_C_B.linear() * face.normal_B;
  return std::acos(std::clamp(normal_C.dot(-centre_C.normalized()), -1.0, 1.0));
}

// The markers a detector would report: faces seen within `max_angle` of their normal, wholly
// inside the image, corners with Gaussian noise of `noise_px`.
std::vector<MarkerObservation> observe(const CubeModel& model, const CameraIntrinsics& cam,
                                       const Eigen::Isometry3d& T_C_B, double noise_px,
                                       std::mt19937& rng, double max_angle = 85 * kDeg) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<MarkerObservation> out;
  for (const CubeFace& face : model.faces) {
    if (face_view_angle(model, face, T_C_B) > max_angle) continue;
    std::vector<cv::Point3d> p_C;
    for (const Eigen::Vector3d& c : model.marker_corners_B(face)) {
      const Eigen::Vector3d p = T_C_B * c;
      p_C.emplace_back(p.x(), p.y(), p.z());
    }
    std::vector<cv::Point2d> px;
    project_points(cam, p_C, px);
    MarkerObservation m;
    m.id = face.marker_id;
    m.corner_sigma_px = noise_px > 0 ? noise_px : 0.3;
    bool inside = true;
    for (size_t i = 0; i < 4; ++i) {
      m.corners_px[i] = px[i] + cv::Point2d(noise_px * noise(rng), noise_px * noise(rng));
      inside = inside && px[i].x > 0 && px[i].y > 0 && px[i].x < cam.width - 1 &&
               px[i].y < cam.height - 1;
    }
    if (inside) out.push_back(m);
  }
  return out;
}

// The cube centre on a random ray through the central image region at `distance_m`, randomly
// turned.
Eigen::Isometry3d random_cube_pose(std::mt19937& rng, double distance_m,
                                   const CameraIntrinsics& cam) {
  const Eigen::Vector3d ray = random_central_ray(rng, cam);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = random_rotation(rng).toRotationMatrix();
  T.translation() = distance_m * ray;
  return T;
}

// The cube at `p_C`, turned so that the camera is seen from B along `to_camera_B`.
Eigen::Isometry3d cube_seen_along(const Eigen::Vector3d& p_C, const Eigen::Vector3d& to_camera_B,
                                  double spin_rad = 0.3) {
  const Eigen::Vector3d to_camera_C = -p_C.normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(spin_rad, to_camera_C) *
                Eigen::Quaterniond::FromTwoVectors(to_camera_B.normalized(), to_camera_C))
                   .toRotationMatrix();
  T.translation() = p_C;
  return T;
}

int faces_within(const CubeModel& model, const Eigen::Isometry3d& T_C_B, double angle) {
  int n = 0;
  for (const CubeFace& f : model.faces) n += face_view_angle(model, f, T_C_B) <= angle ? 1 : 0;
  return n;
}

class CubePoseCameras : public ::testing::TestWithParam<bool> {
 protected:
  CameraIntrinsics camera() const { return pose_test::test_camera(GetParam()); }
};

TEST_P(CubePoseCameras, NoiseFreeRandomPosesAreExact) {
  const CameraIntrinsics cam = camera();
  const CubePoseEstimator estimator(CubeModel::default_model(), cam);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> dist(0.3, 1.5);
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Isometry3d truth = random_cube_pose(rng, dist(rng), cam);
    const auto markers = observe(estimator.model(), cam, truth, 0.0, rng, 70 * kDeg);
    if (markers.empty()) continue;
    const PoseEstimate e = estimator.estimate(markers);
    ASSERT_TRUE(e.ok) << "trial " << trial;
    EXPECT_LT(position_error(e, truth), 1e-6) << "trial " << trial;
    EXPECT_LT(angle_error(e, truth), 1e-6) << "trial " << trial;
    EXPECT_EQ(e.corners_used, 4 * static_cast<int>(markers.size()));
  }
}

TEST_P(CubePoseCameras, TwoOrThreeFacesAtHalfAMetre) {
  // 0.05 px corner noise, two or three faces within 65°, 0.5 m, 200 poses. Measured: median
  // 0.085 mm / 0.045°, p95 0.26 mm / 0.083° (ideal camera; 0.089 mm / 0.046° distorted). The
  // issue's target for the joint pose: median <= 0.3 mm, p95 <= 1 mm and <= 0.3°.
  const CameraIntrinsics cam = camera();
  const CubePoseEstimator estimator(CubeModel::default_model(), cam);
  std::mt19937 rng(22);
  std::vector<double> pos, ang;
  while (pos.size() < 200) {
    const Eigen::Isometry3d truth = random_cube_pose(rng, 0.5, cam);
    if (faces_within(estimator.model(), truth, 65 * kDeg) < 2) continue;
    const auto markers = observe(estimator.model(), cam, truth, 0.05, rng);
    const PoseEstimate e = estimator.estimate(markers);
    ASSERT_TRUE(e.ok);
    EXPECT_GE(e.marker_ids.size(), 2u);
    pos.push_back(position_error(e, truth));
    ang.push_back(angle_error(e, truth));
  }
  std::printf("joint, 0.5 m, 0.05 px: median %.4f mm %.4f deg, p95 %.4f mm %.4f deg\n",
              percentile(pos, 0.5) * 1e3, percentile(ang, 0.5) / kDeg, percentile(pos, 0.95) * 1e3,
              percentile(ang, 0.95) / kDeg);
  EXPECT_LE(percentile(pos, 0.5), 0.3e-3);
  EXPECT_LE(percentile(ang, 0.5), 0.1 * kDeg);
  EXPECT_LE(percentile(pos, 0.95), 1e-3);
  EXPECT_LE(percentile(ang, 0.95), 0.3 * kDeg);
}

TEST_P(CubePoseCameras, RandomPosesFromThirtyCentimetresToOneAndAHalfMetres) {
  // Realistic 0.3 px corners, two or more faces within 70°: every pose is found. Measured
  // (ideal camera): median 1.7 mm per metre of distance and 0.39°, worst 7.9 mm/m and 1.6°.
  const CameraIntrinsics cam = camera();
  const CubePoseEstimator estimator(CubeModel::default_model(), cam);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> dist(0.3, 1.5);
  std::vector<double> pos_rel, ang;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Isometry3d truth = random_cube_pose(rng, dist(rng), cam);
    const auto markers = observe(estimator.model(), cam, truth, 0.3, rng, 70 * kDeg);
    if (markers.size() < 2) continue;
    const PoseEstimate e = estimator.estimate(markers);
    ASSERT_TRUE(e.ok) << "trial " << trial;
    pos_rel.push_back(position_error(e, truth) / truth.translation().norm());
    ang.push_back(angle_error(e, truth));
  }
  ASSERT_GT(pos_rel.size(), 100u);
  std::printf(
      "joint, 0.3-1.5 m, 0.3 px, >= 2 faces: median %.4f mm/m %.4f deg, max %.4f mm/m %.4f deg\n",
      percentile(pos_rel, 0.5) * 1e3, percentile(ang, 0.5) / kDeg, percentile(pos_rel, 1.0) * 1e3,
      percentile(ang, 1.0) / kDeg);
  EXPECT_LT(percentile(pos_rel, 1.0), 10e-3);  // 1 % of the distance
  EXPECT_LT(percentile(ang, 1.0), 2 * kDeg);
}

INSTANTIATE_TEST_SUITE_P(IdealAndDistorted, CubePoseCameras, ::testing::Bool(), camera_name);

TEST(CubePose, PriorResolvesThePlanarFlipOfOneFace) {
  // One face (+z, id 4) at 1.4 m, tilted 22°, 0.3 px noise: both IPPE solutions often reproject
  // nearly equally well. Whichever of the truth and the flip the prior points to must be returned.
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900);
  const CubeModel model = CubeModel::default_model();
  const CubePoseEstimator estimator(model, cam);
  const CubeFace& face = *model.face_for_marker(4);
  Eigen::Isometry3d T_B_M = Eigen::Isometry3d::Identity();
  T_B_M.linear() << face.u_B, face.v_B, face.normal_B;
  T_B_M.translation() = model.face_centre_B(face);

  std::mt19937 rng(24);
  std::normal_distribution<double> n(0.0, 1.0);
  constexpr int kTrials = 60;
  int ambiguous = 0, flip_wins_without_prior = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Vector3d tilt_axis = Eigen::Vector3d(n(rng), n(rng), 0).normalized();
    const Eigen::Vector3d to_camera_B =
        Eigen::AngleAxisd(22 * kDeg, tilt_axis) * Eigen::Vector3d::UnitZ();
    const Eigen::Isometry3d truth = cube_seen_along(Eigen::Vector3d(0.05, -0.03, 1.4), to_camera_B);
    std::vector<MarkerObservation> markers = observe(model, cam, truth, 0.3, rng, 70 * kDeg);
    std::erase_if(markers, [](const MarkerObservation& m) { return m.id != 4; });  // one face
    ASSERT_EQ(markers.size(), 1u);

    const std::vector<PoseEstimate> ippe = marker_pose_ippe(markers[0], model.marker_size_m, cam);
    ASSERT_EQ(ippe.size(), 2u);
    // Only the cases where the flip is a real contender.
    if (ippe[1].reprojection_rms_px > 1.3 * ippe[0].reprojection_rms_px) continue;
    const Eigen::Isometry3d a = ippe[0].T_C_B() * T_B_M.inverse();
    const Eigen::Isometry3d b = ippe[1].T_C_B() * T_B_M.inverse();
    const Eigen::Isometry3d& near_truth =
        Eigen::Quaterniond(a.linear()).angularDistance(Eigen::Quaterniond(truth.linear())) <
                Eigen::Quaterniond(b.linear()).angularDistance(Eigen::Quaterniond(truth.linear()))
            ? a
            : b;
    const Eigen::Isometry3d& flip = &near_truth == &a ? b : a;
    ASSERT_LT(
        Eigen::Quaterniond(near_truth.linear()).angularDistance(Eigen::Quaterniond(truth.linear())),
        10 * kDeg);
    ASSERT_GT(Eigen::Quaterniond(flip.linear()).angularDistance(Eigen::Quaterniond(truth.linear())),
              36 * kDeg);
    ++ambiguous;

    const PoseEstimate no_prior = estimator.estimate(markers);
    ASSERT_TRUE(no_prior.ok);
    if (angle_error(no_prior, truth) > 20 * kDeg) ++flip_wins_without_prior;

    // The previous pose, 3° and 1 cm off.
    CubePosePrior previous;
    previous.q_C_B =
        Eigen::Quaterniond(Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitY()) * truth.linear());
    previous.p_C_B = truth.translation() + Eigen::Vector3d(0.01, 0, 0);
    const PoseEstimate with_truth = estimator.estimate(markers, previous);
    ASSERT_TRUE(with_truth.ok);
    EXPECT_LT(angle_error(with_truth, truth), 10 * kDeg) << "trial " << trial;

    // An IMU attitude (orientation only) pointing at the flip.
    CubePosePrior attitude;
    attitude.q_C_B = Eigen::Quaterniond(flip.linear());
    attitude.has_position = false;
    const PoseEstimate with_flip = estimator.estimate(markers, attitude);
    ASSERT_TRUE(with_flip.ok);
    EXPECT_LT(with_flip.q_C_B.angularDistance(Eigen::Quaterniond(flip.linear())), 10 * kDeg)
        << "trial " << trial;
  }
  std::printf("one face: %d ambiguous of %d, flip chosen without prior in %d\n", ambiguous, kTrials,
              flip_wins_without_prior);
  EXPECT_GE(ambiguous, 10);
  EXPECT_GE(flip_wins_without_prior, 1);  // the construction really is ambiguous
}

TEST(CubePose, FacesSeenBeyondSeventyDegreesAreNotUsed) {
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900);
  const CubeModel model = CubeModel::default_model();
  const CubePoseEstimator estimator(model, cam);
  // Camera 12° from +z (id 4) towards +x (id 0): +x is seen at about 78°.
  const Eigen::Vector3d to_camera_B(std::sin(12 * kDeg), 0, std::cos(12 * kDeg));
  const Eigen::Isometry3d truth = cube_seen_along(Eigen::Vector3d(0, 0, 0.5), to_camera_B);
  ASSERT_GT(face_view_angle(model, *model.face_for_marker(0), truth), 74 * kDeg);
  std::mt19937 rng(25);
  const auto markers = observe(model, cam, truth, 0.05, rng);
  ASSERT_EQ(markers.size(), 2u);
  const PoseEstimate e = estimator.estimate(markers);
  ASSERT_TRUE(e.ok);
  EXPECT_EQ(e.marker_ids, std::vector<int>{4});
  EXPECT_EQ(e.corners_used, 4);

  // The 78° face alone: nothing to use.
  const std::vector<MarkerObservation> grazing = {markers[0].id == 0 ? markers[0] : markers[1]};
  EXPECT_FALSE(estimator.estimate(grazing).ok);

  // A looser limit takes it.
  CubePoseParams loose;
  loose.max_view_angle_rad = 85 * kDeg;
  const PoseEstimate with_both = CubePoseEstimator(model, cam, loose).estimate(markers);
  ASSERT_TRUE(with_both.ok);
  EXPECT_EQ(with_both.marker_ids.size(), 2u);
}

TEST(CubePose, MarkersNotOnTheCubeAreIgnored) {
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900);
  const CubePoseEstimator estimator(CubeModel::default_model(), cam);
  std::mt19937 rng(26);
  Eigen::Isometry3d truth;
  std::vector<MarkerObservation> markers;
  do {
    truth = random_cube_pose(rng, 0.6, cam);
    markers = observe(estimator.model(), cam, truth, 0.1, rng, 70 * kDeg);
  } while (markers.size() < 2);
  const PoseEstimate clean = estimator.estimate(markers);
  ASSERT_TRUE(clean.ok);

  std::vector<MarkerObservation> with_strangers = markers;
  MarkerObservation stranger = markers[0];  // a marker of another object, id 17
  stranger.id = 17;
  for (auto& c : stranger.corners_px) c += cv::Point2d(140, -60);
  with_strangers.insert(with_strangers.begin(), stranger);
  MarkerObservation negative = markers[1];
  negative.id = -1;
  with_strangers.push_back(negative);
  const PoseEstimate e = estimator.estimate(with_strangers);
  ASSERT_TRUE(e.ok);
  EXPECT_EQ(e.marker_ids, clean.marker_ids);
  EXPECT_LT((e.p_C_B - clean.p_C_B).norm(), 1e-9);
  EXPECT_LT(e.q_C_B.angularDistance(clean.q_C_B), 1e-9);

  // Strangers only: fewer than 4 usable corners.
  EXPECT_FALSE(estimator.estimate({stranger}).ok);
  EXPECT_FALSE(estimator.estimate({}).ok);
}

TEST(CubePose, GrosslyWrongCornersAreNotAConfidentPose) {
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900);
  const CubePoseEstimator estimator(CubeModel::default_model(), cam);
  std::mt19937 rng(27);
  int cases = 0;
  while (cases < 20) {
    const Eigen::Isometry3d truth = random_cube_pose(rng, 0.6, cam);
    const auto markers = observe(estimator.model(), cam, truth, 0.1, rng, 60 * kDeg);
    if (markers.size() < 2) continue;
    ++cases;
    // One marker 25 px off (a detection on the wrong object with a cube id).
    auto shifted = markers;
    for (auto& c : shifted[1].corners_px) c += cv::Point2d(25, 10);
    const PoseEstimate e = estimator.estimate(shifted);
    EXPECT_TRUE(!e.ok && e.reprojection_rms_px > 3.0) << "case " << cases;

    // Corners read mirrored (0 3 2 1): the square seen from behind.
    auto mirrored = markers;
    std::swap(mirrored[0].corners_px[1], mirrored[0].corners_px[3]);
    const PoseEstimate m = estimator.estimate({mirrored[0]});
    EXPECT_FALSE(m.ok) << "case " << cases;
  }
}

TEST(CubePose, CovarianceMatchesMonteCarloSpread) {
  // 500 noisy trials of one pose (three faces, 0.5 m, 0.3 px): each diagonal of the sample
  // covariance within a factor 1.5 of the predicted one, and the mean NEES ≈ 6 (the error's
  // dimension). Also with unequal corner sigmas per marker (weighted refinement).
  const CameraIntrinsics cam = distorted_camera();
  const CubePoseEstimator estimator(CubeModel::default_model(), cam);
  const Eigen::Isometry3d truth =
      cube_seen_along(Eigen::Vector3d(0.04, 0.02, 0.5), Eigen::Vector3d(1.0, 0.7, 1.3));
  for (const bool unequal : {false, true}) {
    std::mt19937 rng(unequal ? 29 : 28);
    std::normal_distribution<double> n(0.0, 1.0);
    const auto clean = observe(estimator.model(), cam, truth, 0.0, rng);
    ASSERT_EQ(clean.size(), 3u);
    Eigen::Matrix<double, 6, 6> sample = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 6> predicted = Eigen::Matrix<double, 6, 6>::Zero();
    double nees = 0.0;
    constexpr int kTrials = 500;
    for (int trial = 0; trial < kTrials; ++trial) {
      auto markers = clean;
      for (size_t k = 0; k < markers.size(); ++k) {
        const double sigma = unequal ? (k == 0 ? 0.1 : 0.6) : 0.3;
        markers[k].corner_sigma_px = sigma;
        for (auto& c : markers[k].corners_px) c += cv::Point2d(sigma * n(rng), sigma * n(rng));
      }
      const PoseEstimate e = estimator.estimate(markers);
      ASSERT_TRUE(e.ok);
      const Eigen::AngleAxisd d(Eigen::Quaterniond(truth.linear()) * e.q_C_B.conjugate());
      Eigen::Matrix<double, 6, 1> err;
      err << d.angle() * d.axis(), truth.translation() - e.p_C_B;
      sample += err * err.transpose() / kTrials;
      predicted += e.covariance / kTrials;
      nees += err.dot(e.covariance.ldlt().solve(err)) / kTrials;
    }
    std::printf("covariance (%s sigmas): NEES mean %.2f; sample/predicted diagonal:",
                unequal ? "unequal" : "equal", nees);
    for (int i = 0; i < 6; ++i) std::printf(" %.2f", sample(i, i) / predicted(i, i));
    std::printf("\n");
    for (int i = 0; i < 6; ++i) {
      const double ratio = sample(i, i) / predicted(i, i);
      EXPECT_GT(ratio, 1 / 1.5) << "diagonal " << i << (unequal ? " unequal" : "");
      EXPECT_LT(ratio, 1.5) << "diagonal " << i << (unequal ? " unequal" : "");
    }
    // 500 trials: the mean of a χ²(6) has a standard deviation of 0.15.
    EXPECT_GT(nees, 5.3);
    EXPECT_LT(nees, 6.8);
  }
}

TEST(CubePose, MissingSigmaFallsBackToTheDefault) {
  const CameraIntrinsics cam = CameraIntrinsics::ideal(1280, 720, 900);
  CubePoseParams params;
  params.default_corner_sigma_px = 0.2;
  const CubePoseEstimator estimator(CubeModel::default_model(), cam, params);
  const Eigen::Isometry3d truth =
      cube_seen_along(Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d(1.0, 0.7, 1.3));
  std::mt19937 rng(30);
  auto markers = observe(estimator.model(), cam, truth, 0.0, rng);
  for (auto& m : markers) m.corner_sigma_px = 0.4;
  const PoseEstimate a = estimator.estimate(markers);
  for (auto& m : markers) m.corner_sigma_px = 0.0;  // none
  const PoseEstimate b = estimator.estimate(markers);
  ASSERT_TRUE(a.ok && b.ok);
  // Σ scales with σ²: (0.4 / 0.2)² = 4.
  EXPECT_NEAR(a.covariance(5, 5) / b.covariance(5, 5), 4.0, 1e-6);
}

TEST(CubePose, PredictedRoisHoldTheVisibleMarkersOnly) {
  const CameraIntrinsics cam = distorted_camera();
  const CubeModel model = CubeModel::default_model();
  const CubePoseEstimator estimator(model, cam);

  // Straight at +z on the optical axis: the side faces are back faces.
  const Eigen::Isometry3d frontal =
      cube_seen_along(Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d::UnitZ());
  const std::vector<cv::Rect> one = estimator.predicted_rois(frontal);
  ASSERT_EQ(one.size(), 1u);

  std::mt19937 rng(31);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Isometry3d T = trial == 0 ? frontal : random_cube_pose(rng, 0.4, cam);
    const std::vector<cv::Rect> rois = estimator.predicted_rois(T);
    const auto markers = observe(model, cam, T, 0.0, rng, 89.9 * kDeg);
    int front_faces = 0;
    for (const CubeFace& f : model.faces) front_faces += face_view_angle(model, f, T) < 90 * kDeg;
    // Every face here is inside the image, so one ROI per front face and none for back faces.
    ASSERT_EQ(static_cast<int>(markers.size()), front_faces) << "trial " << trial;
    EXPECT_EQ(static_cast<int>(rois.size()), front_faces) << "trial " << trial;
    for (const MarkerObservation& m : markers) {
      const bool contained = std::any_of(rois.begin(), rois.end(), [&](const cv::Rect& r) {
        return std::all_of(m.corners_px.begin(), m.corners_px.end(), [&](const cv::Point2d& c) {
          return r.contains(cv::Point(static_cast<int>(c.x), static_cast<int>(c.y))) &&
                 c.x - r.x > 8 && r.br().x - c.x > 8 && c.y - r.y > 8 && r.br().y - c.y > 8;
        });
      });
      EXPECT_TRUE(contained) << "trial " << trial << " marker " << m.id;
    }
  }

  // Clipped to the image; nothing for a cube behind the camera.
  Eigen::Isometry3d edge = frontal;
  edge.translation() = Eigen::Vector3d(0.33, 0, 0.5);
  for (const cv::Rect& r : estimator.predicted_rois(edge)) {
    EXPECT_EQ(r & cv::Rect(0, 0, cam.width, cam.height), r);
  }
  Eigen::Isometry3d behind = frontal;
  behind.translation() = Eigen::Vector3d(0, 0, -0.5);
  EXPECT_TRUE(estimator.predicted_rois(behind).empty());
}

}  // namespace
}  // namespace cubexr::vision

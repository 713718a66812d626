// Tracking mode in the hand (issue 14): the model-based edge fit of edge_tracker.hpp through
// CubeDetector, on rendered frames with two finger-wide bars across the cube and with motion
// blur, against frame-by-frame detection on the same frames; a wrong prediction must be refused
// or fall back, never give a confident wrong pose.
#include "core/vision/edge_tracker.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/corner_refinement.hpp"
#include "core/vision/cube_detector.hpp"
#include "tests/support/in_hand_frames.hpp"

namespace cubexr::vision {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A random orientation, the cube's centre in the central part of the image at `z_m`.
Eigen::Isometry3d random_pose(std::mt19937_64& rng, double z_m, const CameraIntrinsics& cam) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(u(rng) * cam.width / cam.fx() * z_m,
                                    u(rng) * cam.height / cam.fy() * z_m, z_m);
  return t;
}

double position_error_m(const PoseEstimate& e, const Eigen::Isometry3d& truth) {
  return (e.p_C_B - truth.translation()).norm();
}
double angle_error_rad(const PoseEstimate& e, const Eigen::Isometry3d& truth) {
  return e.q_C_B.angularDistance(Eigen::Quaterniond(truth.linear()));
}

class EdgeTrackerTest : public ::testing::Test {
 protected:
  CameraIntrinsics cam_ = CameraIntrinsics::ideal(1280, 720, 900.0);
  CubeModel cube_ = CubeModel::default_model();
  sim::CubeRenderer renderer_{cube_, cam_};

  sim::RenderParams render_params(uint64_t seed) const {
    sim::RenderParams rp;
    rp.supersample = 3;
    rp.blur_px = 0.6;
    rp.read_noise = 2.0 / 255.0;
    rp.seed = seed;
    return rp;
  }
};

struct Tally {
  int frames = 0, tracked = 0, frame_by_frame = 0, tracked_by_edges = 0;
  double worst_position_m = 0, worst_angle_rad = 0;
};

TEST_F(EdgeTrackerTest, TwoFingersAcrossTheCubeTrackedFromAPredictionTenMillimetresOff) {
  CubeDetector tracking(cube_, cam_);
  CubeDetector frame_by_frame(cube_, cam_);
  std::mt19937_64 rng(140);
  Tally t;
  for (int i = 0; i < 14; ++i) {
    const Eigen::Isometry3d truth = random_pose(rng, 0.5, cam_);
    cv::Mat image = renderer_.render(truth, render_params(static_cast<uint64_t>(i + 1)));
    test_support::draw_finger_bars(image, truth, cam_, cube_.edge_m, rng);
    const Eigen::Isometry3d predicted = test_support::perturbed(truth, 0.010, 3.0 * kDeg, rng);
    ++t.frames;
    if (frame_by_frame.detect(image).pose.ok) ++t.frame_by_frame;
    const CubeDetection& d = tracking.detect(image, predicted);
    if (!d.pose.ok) continue;
    ++t.tracked;
    if (d.path == DetectionPath::kEdgeTracking) ++t.tracked_by_edges;
    t.worst_position_m = std::max(t.worst_position_m, position_error_m(d.pose, truth));
    t.worst_angle_rad = std::max(t.worst_angle_rad, angle_error_rad(d.pose, truth));
  }
  EXPECT_GE(t.tracked, 12);
  EXPECT_GT(t.tracked, t.frame_by_frame + 3);
  // The acceptance's p95 is 5 mm and 1°: here every frame, with margin.
  EXPECT_LT(t.worst_position_m, 0.003);
  EXPECT_LT(t.worst_angle_rad, 1.0 * kDeg);
}

TEST_F(EdgeTrackerTest, MotionBlurUpToTwentyPixelsWithThePredictedVelocities) {
  CubeDetector tracking(cube_, cam_);
  CubeDetector frame_by_frame(cube_, cam_);
  std::mt19937_64 rng(141);
  std::uniform_real_distribution<double> smear(5.0, 20.0);
  Tally t;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Isometry3d truth = random_pose(rng, 0.5, cam_);
    const ExposureMotion motion =
        test_support::motion_with_smear(smear(rng), 0.010, truth, cam_, rng);
    sim::RenderParams rp = render_params(static_cast<uint64_t>(100 + i));
    test_support::apply_motion(rp, motion);
    const cv::Mat image = renderer_.render(truth, rp);
    const Eigen::Isometry3d predicted = test_support::perturbed(truth, 0.010, 3.0 * kDeg, rng);
    ExposureMotion predicted_motion = motion;  // the fusion's velocities, 10 % off
    predicted_motion.v_C_m_s *= 1.1;
    predicted_motion.w_C_rad_s *= 0.9;
    ++t.frames;
    if (frame_by_frame.detect(image).pose.ok) ++t.frame_by_frame;
    const CubeDetection& d = tracking.detect(image, predicted, std::nullopt, predicted_motion);
    if (!d.pose.ok) continue;
    ++t.tracked;
    t.worst_position_m = std::max(t.worst_position_m, position_error_m(d.pose, truth));
    t.worst_angle_rad = std::max(t.worst_angle_rad, angle_error_rad(d.pose, truth));
  }
  EXPECT_GE(t.tracked, 8);
  EXPECT_LT(t.worst_position_m, 0.015);
  EXPECT_LT(t.worst_angle_rad, 3.0 * kDeg);
}

// A prediction 40° off (a diverged fusion): refused, or the full frame's pose; never a pose
// that claims to be right and is not.
TEST_F(EdgeTrackerTest, AWrongPredictionIsRefusedOrFallsBackNeverAConfidentWrongPose) {
  CubeDetector tracking(cube_, cam_);
  std::mt19937_64 rng(142);
  int refused_or_fell_back = 0;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Isometry3d truth = random_pose(rng, 0.5, cam_);
    cv::Mat image = renderer_.render(truth, render_params(static_cast<uint64_t>(200 + i)));
    if (i % 2 == 0) test_support::draw_finger_bars(image, truth, cam_, cube_.edge_m, rng);
    const Eigen::Isometry3d wrong = test_support::perturbed(truth, 0.010, 40.0 * kDeg, rng);
    const CubeDetection& d = tracking.detect(image, wrong);
    if (!d.pose.ok || d.path != DetectionPath::kEdgeTracking) ++refused_or_fell_back;
    if (!d.pose.ok) continue;
    EXPECT_LT(position_error_m(d.pose, truth), 0.005) << i;
    EXPECT_LT(angle_error_rad(d.pose, truth), 2.0 * kDeg) << i;
  }
  EXPECT_GT(refused_or_fell_back, 0);
}

TEST_F(EdgeTrackerTest, CleanFrameTrackedByEdgesWithinAMillimetreAndACovariance) {
  CubeDetector tracking(cube_, cam_);
  std::mt19937_64 rng(143);
  const Eigen::Isometry3d truth = random_pose(rng, 0.5, cam_);
  const cv::Mat image = renderer_.render(truth, render_params(300));
  const CubeDetection& d =
      tracking.detect(image, test_support::perturbed(truth, 0.010, 3.0 * kDeg, rng));
  ASSERT_TRUE(d.pose.ok);
  EXPECT_EQ(d.path, DetectionPath::kEdgeTracking);
  EXPECT_TRUE(d.searched_rois);
  EXPECT_FALSE(d.fell_back_to_full_frame);
  EXPECT_LT(position_error_m(d.pose, truth), 0.001);
  EXPECT_LT(angle_error_rad(d.pose, truth), 0.3 * kDeg);
  // The covariance is a real one: positive definite, its position sigma sub-centimetre.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(d.pose.covariance);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(std::sqrt(d.pose.covariance.bottomRightCorner<3, 3>().trace()), 0.01);
}

// The edges are projected and their normals taken through the full camera model.
TEST_F(EdgeTrackerTest, StrongLensDistortionWithFingers) {
  CameraIntrinsics distorted = CameraIntrinsics::ideal(1280, 720, 900.0);
  distorted.camera_matrix(0, 2) = 652.0;
  distorted.camera_matrix(1, 2) = 351.0;
  distorted.distortion = cv::Vec<double, 5>(-0.25, 0.08, 0.001, -0.0005, 0.0);
  const sim::CubeRenderer renderer(cube_, distorted);
  CubeDetector tracking(cube_, distorted);
  std::mt19937_64 rng(144);
  int tracked = 0;
  for (int i = 0; i < 5; ++i) {
    // Off-centre, where the distortion is strong.
    Eigen::Isometry3d truth = random_pose(rng, 0.5, distorted);
    truth.translation().x() = (i % 2 == 0 ? 0.15 : -0.15);
    cv::Mat image = renderer.render(truth, render_params(static_cast<uint64_t>(400 + i)));
    test_support::draw_finger_bars(image, truth, distorted, cube_.edge_m, rng);
    const CubeDetection& d =
        tracking.detect(image, test_support::perturbed(truth, 0.010, 3.0 * kDeg, rng));
    if (!d.pose.ok) continue;
    ++tracked;
    EXPECT_LT(position_error_m(d.pose, truth), 0.003) << i;
    EXPECT_LT(angle_error_rad(d.pose, truth), 1.0 * kDeg) << i;
  }
  EXPECT_GE(tracked, 4);
}

// Every family: AprilTag's bit grid, the seed marker's outer square (its inside is no grid).
TEST_F(EdgeTrackerTest, OtherMarkerFamiliesTrackedOrRefusedNeverWrong) {
  for (const char* spec : {"apriltag:36h11", "seed:cubexr256"}) {
    CubeModel cube = cube_;
    cube.family = parse_marker_family(spec);
    const sim::CubeRenderer renderer(cube, cam_);
    CubeDetector tracking(cube, cam_);
    std::mt19937_64 rng(145);
    int by_edges = 0;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Isometry3d truth = random_pose(rng, 0.5, cam_);
      const cv::Mat image = renderer.render(truth, render_params(static_cast<uint64_t>(500 + i)));
      const CubeDetection& d =
          tracking.detect(image, test_support::perturbed(truth, 0.010, 3.0 * kDeg, rng));
      if (!d.pose.ok) continue;
      by_edges += d.path == DetectionPath::kEdgeTracking ? 1 : 0;
      EXPECT_LT(position_error_m(d.pose, truth), 0.002) << spec << " " << i;
      EXPECT_LT(angle_error_rad(d.pose, truth), 1.0 * kDeg) << spec << " " << i;
    }
    EXPECT_GE(by_edges, 2) << spec;
  }
}

TEST_F(EdgeTrackerTest, BadInputThrows) {
  EdgeTracker tracker(cube_, cam_);
  const cv::Mat lut = make_linearisation_lut(2.2);
  const std::vector<MarkerObservation> none;
  EXPECT_THROW(tracker.track(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), lut,
                             Eigen::Isometry3d::Identity(), none),
               std::invalid_argument);
  EXPECT_THROW(tracker.track(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), cv::Mat(1, 10, CV_32F),
                             Eigen::Isometry3d::Identity(), none),
               std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::vision

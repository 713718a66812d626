// fusion::WorldAlignment: T_C_W from the cube's camera pose and the accelerometer at rest, for a
// camera with a known tilt; averaging; rejections.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/fusion/world_alignment.hpp"

namespace cubexr::fusion {
namespace {

constexpr double kG = 9.80665;
constexpr double kDeg = std::numbers::pi / 180.0;

// A camera looking along W's +y, pitched down by `pitch` and rolled by `roll` about its optical
// axis: R_W_C's columns are the camera axes in W (x right, y down, z forward).
Eigen::Matrix3d camera_R_W_C(double pitch, double roll) {
  const Eigen::Vector3d z(0, std::cos(pitch), -std::sin(pitch));
  const Eigen::Vector3d x0 = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y0 = z.cross(x0);
  Eigen::Matrix3d R;
  R.col(0) = x0;
  R.col(1) = y0;
  R.col(2) = z;
  return R * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).matrix();
}

Eigen::Isometry3d mount() {
  Eigen::Isometry3d T_B_I = Eigen::Isometry3d::Identity();
  T_B_I.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).matrix();
  T_B_I.translation() = Eigen::Vector3d(0.01, 0.0, -0.02);
  return T_B_I;
}

// The cube in an arbitrary orientation q_W_B; what the camera and the accelerometer report.
struct Reading {
  Eigen::Quaterniond q_C_B;
  Eigen::Vector3d acc_I;
};
Reading reading(const Eigen::Matrix3d& R_W_C, const Eigen::Quaterniond& q_W_B,
                const Eigen::Isometry3d& T_B_I) {
  const Eigen::Matrix3d R_W_I = q_W_B.toRotationMatrix() * T_B_I.rotation();
  Reading r;
  r.q_C_B = Eigen::Quaterniond(R_W_C.transpose() * q_W_B.toRotationMatrix()).normalized();
  r.acc_I = R_W_I.transpose() * Eigen::Vector3d(0, 0, kG);  // specific force at rest
  return r;
}

const Eigen::Quaterniond kCube(Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.3, 1, -0.4).normalized()));

double angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

TEST(WorldAlignment, CameraPitchedDown20DegreesGivesItsTiltAndItsHeading) {
  const Eigen::Matrix3d R_W_C = camera_R_W_C(20 * kDeg, 0.0);
  const Eigen::Isometry3d T_B_I = mount();
  WorldAlignment alignment(T_B_I);
  const Reading r = reading(R_W_C, kCube, T_B_I);
  AlignmentUpdate last = AlignmentUpdate::kAccumulated;
  for (int i = 0; i < alignment.params().min_frames; ++i) {
    EXPECT_FALSE(alignment.ready());
    last = alignment.add(r.q_C_B, r.acc_I);
  }
  EXPECT_EQ(last, AlignmentUpdate::kReady);
  ASSERT_TRUE(alignment.ready());
  // Up in C for a camera looking 20° down: (0, -cos 20°, -sin 20°).
  EXPECT_TRUE(alignment.up_C().isApprox(Eigen::Vector3d(0, -std::cos(20 * kDeg), -std::sin(20 * kDeg)),
                                        1e-12));
  // The camera's x is horizontal here, so W is exactly the world the camera was placed in.
  const Eigen::Isometry3d T_C_W = alignment.T_C_W();
  EXPECT_LT(angle(T_C_W.rotation(), R_W_C.transpose()), 1e-9);
  EXPECT_TRUE(T_C_W.translation().isZero(0.0));
  // Gravity in W is -z: the cube's accelerometer, taken into W through the camera, reads +g z.
  const Eigen::Vector3d f_W =
      T_C_W.rotation().transpose() * (r.q_C_B * (T_B_I.rotation() * r.acc_I));
  EXPECT_TRUE(f_W.isApprox(Eigen::Vector3d(0, 0, kG), 1e-9));
}

TEST(WorldAlignment, RolledCameraKeepsGravityAndTakesTheHorizontalCameraX) {
  const Eigen::Matrix3d R_W_C = camera_R_W_C(-15 * kDeg, 25 * kDeg);
  WorldAlignment alignment(Eigen::Isometry3d::Identity());
  const Reading r = reading(R_W_C, kCube, Eigen::Isometry3d::Identity());
  for (int i = 0; i < 10; ++i) alignment.add(r.q_C_B, r.acc_I);
  ASSERT_TRUE(alignment.ready());
  const Eigen::Matrix3d R_C_W = alignment.T_C_W().rotation();
  // Up agrees with the truth; the rest is a turn about z only.
  EXPECT_TRUE((R_C_W.col(2)).isApprox(R_W_C.transpose().col(2), 1e-9));
  const Eigen::Matrix3d R_Wtrue_W = R_W_C * R_C_W;
  EXPECT_TRUE((R_Wtrue_W * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitZ(), 1e-9));
  // W's x is the camera's x projected onto the horizontal plane.
  const Eigen::Vector3d up = R_C_W.col(2);
  const Eigen::Vector3d expected_x = (Eigen::Vector3d::UnitX() - up.x() * up).normalized();
  EXPECT_TRUE(R_C_W.col(0).isApprox(expected_x, 1e-12));
  EXPECT_NEAR(R_C_W.determinant(), 1.0, 1e-12);
}

TEST(WorldAlignment, CameraXNearlyVerticalUsesTheOpticalAxis) {
  // Rolled by 90°: the camera's x points straight down.
  const Eigen::Matrix3d R_W_C = camera_R_W_C(0.0, 90 * kDeg);
  const Eigen::Isometry3d T_C_W = world_from_up_C(R_W_C.transpose() * Eigen::Vector3d::UnitZ());
  const Eigen::Matrix3d R_C_W = T_C_W.rotation();
  EXPECT_NEAR(R_C_W.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((R_C_W.transpose() * R_C_W).isIdentity(1e-12));
  // x = the optical axis (horizontal for this camera).
  EXPECT_TRUE(R_C_W.col(0).isApprox(Eigen::Vector3d::UnitZ(), 1e-9));
}

TEST(WorldAlignment, AveragingFramesBeatsOneFrameOfCameraNoise) {
  const Eigen::Matrix3d R_W_C = camera_R_W_C(30 * kDeg, -5 * kDeg);
  const Eigen::Isometry3d T_B_I = mount();
  const Reading r = reading(R_W_C, kCube, T_B_I);
  const Eigen::Vector3d up_true = R_W_C.transpose().col(2);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.7 * kDeg);  // a marker tracker's rotation noise
  std::normal_distribution<double> an(0.0, 0.02);       // accelerometer mean noise, m/s²
  WorldAlignment::Params p;
  p.min_frames = 60;
  WorldAlignment alignment(T_B_I, p);
  double worst_single = 0.0;
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector3d d(n(rng), n(rng), n(rng));
    const Eigen::Quaterniond q_noise(Eigen::AngleAxisd(d.norm(), d.normalized()));
    const Eigen::Quaterniond q = (q_noise * r.q_C_B).normalized();
    const Eigen::Vector3d acc = r.acc_I + Eigen::Vector3d(an(rng), an(rng), an(rng));
    const Eigen::Vector3d single = up_in_camera(q, acc, T_B_I);
    worst_single = std::max(worst_single, std::acos(std::min(1.0, single.dot(up_true))));
    const AlignmentUpdate u = alignment.add(q, acc);
    ASSERT_TRUE(u == AlignmentUpdate::kAccumulated || u == AlignmentUpdate::kReady) << to_string(u);
  }
  ASSERT_TRUE(alignment.ready());
  const double error = std::acos(std::min(1.0, alignment.up_C().dot(up_true)));
  // 0.7° per axis on 60 frames: the tilt error of the mean is ~0.13°; allow 0.35°.
  EXPECT_LT(error, 0.35 * kDeg) << "single-frame worst " << worst_single / kDeg << "°";
  EXPECT_GT(worst_single, error);
  EXPECT_GT(alignment.max_deviation_rad(), 0.0);
}

TEST(WorldAlignment, RejectsMotionAndRestartsWhenTheCubeTurns) {
  const Eigen::Matrix3d R_W_C = camera_R_W_C(10 * kDeg, 0.0);
  WorldAlignment alignment(Eigen::Isometry3d::Identity());
  const Reading r = reading(R_W_C, kCube, Eigen::Isometry3d::Identity());
  // A specific force of 1.3 g is not gravity.
  EXPECT_EQ(alignment.add(r.q_C_B, 1.3 * r.acc_I), AlignmentUpdate::kRejectedGravity);
  EXPECT_EQ(alignment.frames(), 0);
  EXPECT_EQ(alignment.add(Eigen::Quaterniond(0, 0, 0, 0), r.acc_I), AlignmentUpdate::kRejectedInvalid);
  EXPECT_EQ(alignment.add(r.q_C_B, Eigen::Vector3d(NAN, 0, 0)), AlignmentUpdate::kRejectedInvalid);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(alignment.add(r.q_C_B, r.acc_I), AlignmentUpdate::kAccumulated);
  EXPECT_EQ(alignment.frames(), 5);
  // The camera now reports the cube tilted by 10° more, while the accelerometer mean still says
  // the old up (it lags): the up directions disagree, the average restarts.
  const Eigen::Quaterniond tilted =
      (Eigen::Quaterniond(Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitX())) * r.q_C_B).normalized();
  EXPECT_EQ(alignment.add(tilted, r.acc_I), AlignmentUpdate::kRestarted);
  EXPECT_EQ(alignment.frames(), 1);
  EXPECT_FALSE(alignment.ready());
  alignment.reset();
  EXPECT_EQ(alignment.frames(), 0);
  EXPECT_TRUE(alignment.up_C().isZero());
  EXPECT_THROW(WorldAlignment(Eigen::Isometry3d::Identity(), WorldAlignmentParams{9.8, 1.0, 0, 0.05}),
               std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::fusion

#include "tools/puzzletime/logic/pose_match.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tools/puzzletime/logic/grip_click.hpp"
#include "tools/puzzletime/logic/rotation_axes.hpp"

namespace cubexr::puzzletime {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * kDeg, axis.normalized()));
}

TEST(PoseMatch, AngleBetweenIsTheFullRotationAngleWithoutSymmetry) {
  const Eigen::Quaterniond a = about(Eigen::Vector3d(1, 2, 3), 40.0);
  for (double deg : {0.0, 0.5, 12.0, 90.0, 179.0, 180.0}) {
    const Eigen::Quaterniond b = a * about(Eigen::Vector3d(-1, 0.5, 2), deg);
    EXPECT_NEAR(angle_between_deg(a, b), deg, 1e-9) << deg;
    EXPECT_NEAR(angle_between_deg(b, a), deg, 1e-9) << deg;
    Eigen::Quaterniond minus_b = b;
    minus_b.coeffs() = -minus_b.coeffs();  // the same attitude
    EXPECT_NEAR(angle_between_deg(a, minus_b), deg, 1e-9) << deg;
  }
  // A quarter turn about a face normal maps the cube onto itself geometrically, but its faces
  // differ: it is a 90 deg error, not 0.
  EXPECT_NEAR(
      angle_between_deg(Eigen::Quaterniond::Identity(), about(Eigen::Vector3d::UnitZ(), 90)), 90.0,
      1e-9);
}

TEST(PoseMatch, TheNeutralPoseIsTakenOutInTheBodyFrame) {
  // The player holds the cube tilted and turned; the target "yaw +90" is about the cube's own up.
  const Eigen::Quaterniond q_neutral = about(Eigen::Vector3d(0.3, -1, 0.2), 35.0);
  const Eigen::Quaterniond target = rotation_from_angles(90, 0, 0);
  const Eigen::Quaterniond q = q_neutral * target;
  EXPECT_NEAR(angle_between_deg(relative_to_neutral(q_neutral, q), target), 0.0, 1e-9);
  EXPECT_NEAR(
      angle_between_deg(relative_to_neutral(q_neutral, q_neutral), Eigen::Quaterniond::Identity()),
      0.0, 1e-9);
  // The same rotation applied in the world frame instead is not the target.
  EXPECT_GT(angle_between_deg(relative_to_neutral(q_neutral, target * q_neutral), target), 5.0);
}

TEST(PoseMatch, RotationAxesAreIntrinsicYawPitchRollAboutBodyZXY) {
  EXPECT_NEAR(
      angle_between_deg(rotation_from_angles(90, 0, 0), about(Eigen::Vector3d::UnitZ(), 90)), 0.0,
      1e-9);
  EXPECT_NEAR(
      angle_between_deg(rotation_from_angles(0, 90, 0), about(Eigen::Vector3d::UnitX(), 90)), 0.0,
      1e-9);
  EXPECT_NEAR(
      angle_between_deg(rotation_from_angles(0, 0, -45), about(Eigen::Vector3d::UnitY(), -45)), 0.0,
      1e-9);
  const Eigen::Quaterniond chain = about(Eigen::Vector3d::UnitZ(), 30) *
                                   about(Eigen::Vector3d::UnitX(), 20) *
                                   about(Eigen::Vector3d::UnitY(), 10);
  EXPECT_NEAR(angle_between_deg(rotation_from_angles(30, 20, 10), chain), 0.0, 1e-9);
  EXPECT_EQ(axis_from_name("pitch"), Axis::kPitch);
  EXPECT_FALSE(axis_from_name("spin").has_value());
}

TEST(PoseMatch, InsideAtTheToleranceOutsideJustBeyond) {
  const Eigen::Quaterniond target = rotation_from_angles(90, 0, 45);
  const Eigen::Vector3d off_axis = Eigen::Vector3d(0.4, -0.7, 0.2).normalized();
  for (double tol : {30.0, 18.0, 12.0}) {
    for (double margin : {0.01, 0.5}) {
      PoseMatcher fresh_in, fresh_out;
      const double err_in = angle_between_deg(target, target * about(off_axis, tol - margin));
      const double err_out = angle_between_deg(target, target * about(off_axis, tol + margin));
      EXPECT_TRUE(fresh_in.update(err_in, tol)) << tol << " -" << margin;
      EXPECT_FALSE(fresh_out.update(err_out, tol)) << tol << " +" << margin;
    }
  }
}

TEST(PoseMatch, HysteresisKeepsAPoseInsideThroughTheJoltOfAGrip) {
  PoseMatcher m(PoseMatcher::Params{3.0});
  EXPECT_FALSE(m.update(13.0, 12.0));  // not yet in
  EXPECT_TRUE(m.update(11.9, 12.0));   // in
  EXPECT_TRUE(m.update(14.5, 12.0));   // jolted by the squeeze: still in
  EXPECT_FALSE(m.update(15.1, 12.0));  // out
  EXPECT_FALSE(m.update(14.0, 12.0));  // must come back within 12 again
  EXPECT_TRUE(m.update(12.0, 12.0));
  m.reset();
  EXPECT_FALSE(m.inside());
  EXPECT_FALSE(m.update(13.0, 12.0));
}

TEST(GripClick, PressesAboveAndReleasesBelowItsThresholds) {
  GripClickDetector d(GripClickDetector::Params{20.0, 12.0});
  EXPECT_FALSE(d.update(15.0));  // a relaxed hold
  EXPECT_TRUE(d.update(21.0));
  EXPECT_TRUE(d.update(13.0));  // tremor of the squeeze
  EXPECT_FALSE(d.update(11.0));
  EXPECT_FALSE(d.update(19.0));
}

}  // namespace
}  // namespace cubexr::puzzletime

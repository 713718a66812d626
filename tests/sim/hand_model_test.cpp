// The gripping hand: its variants, its grip frame, that it covers markers and more as the grip
// force rises, the depth test against the cube, and the synthetic camera drawing it with the
// grip force it is given.
#include "core/sim/hand_model.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "core/sim/cube_renderer.hpp"
#include "core/sim/motion.hpp"
#include "core/sim/synthetic_camera.hpp"

namespace cubexr::sim {
namespace {

using vision::CameraIntrinsics;
using vision::CubeModel;

Eigen::Isometry3d pose(double z, const Eigen::Matrix3d& R) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0, 0, z);
  return T;
}

// Three faces towards the camera.
Eigen::Matrix3d oblique() {
  return (Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

RenderParams clean() {
  RenderParams p;
  p.read_noise = 0;
  return p;
}

double total_cover(const std::vector<CubeRenderer::VisibleMarker>& markers, size_t faces) {
  double sum = 0;
  for (const auto& m : markers) sum += m.covered_fraction;
  return sum + static_cast<double>(faces - markers.size());  // wholly covered ones count as 1
}

TEST(HandModel, VariantsSpanTheRangeAndAreDeterministic) {
  double min_w = 1, max_w = 0;
  bool sides[4] = {false, false, false, false};
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    const HandModel::Params p = HandModel::variant(seed);
    EXPECT_GE(p.finger_width_m, 0.015);
    EXPECT_LE(p.finger_width_m, 0.020);
    EXPECT_GT(p.thumb_width_m, p.finger_width_m);
    EXPECT_GE(p.fingers, 2);
    EXPECT_LE(p.fingers, 4);
    min_w = std::min(min_w, p.finger_width_m);
    max_w = std::max(max_w, p.finger_width_m);
    sides[static_cast<int>(p.thumb_side)] = true;
    EXPECT_EQ(HandModel::variant(seed).finger_width_m, p.finger_width_m);
  }
  EXPECT_LT(min_w, 0.016);
  EXPECT_GT(max_w, 0.019);
  for (bool seen : sides) EXPECT_TRUE(seen);
  // Same parameters, same shape.
  const HandModel::Params p = HandModel::variant(3);
  const HandModel a(p, 0.06, Eigen::Matrix3d::Identity()), b(p, 0.06, Eigen::Matrix3d::Identity());
  const HandShape sa = a.shape(7.0), sb = b.shape(7.0);
  ASSERT_EQ(sa.capsules_B.size(), sb.capsules_B.size());
  for (size_t i = 0; i < sa.capsules_B.size(); ++i) {
    EXPECT_EQ(sa.capsules_B[i].a, sb.capsules_B[i].a);
    EXPECT_EQ(sa.capsules_B[i].radius_m, sb.capsules_B[i].radius_m);
  }
}

TEST(HandModel, GripFrameIsACubeRotationWithThePalmDown) {
  for (int side = 0; side < 4; ++side) {
    for (const Eigen::Matrix3d& R_C_B : {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), oblique()}) {
      const Eigen::Matrix3d R_B_G =
          HandModel::grip_frame_B(R_C_B, static_cast<HandModel::ThumbSide>(side));
      EXPECT_NEAR(R_B_G.determinant(), 1.0, 1e-12);
      EXPECT_NEAR((R_B_G.transpose() * R_B_G - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
      EXPECT_NEAR(R_B_G.cwiseAbs().sum(), 3.0, 1e-12);  // a signed permutation
      // Gz (the palm's outward side) points up in the camera (-y), as near as a face can.
      EXPECT_LT((R_C_B * R_B_G.col(2)).y(), -0.5);
    }
  }
  // Thumb to the right of an unrotated cube: Gx = camera x.
  const Eigen::Matrix3d R_B_G =
      HandModel::grip_frame_B(Eigen::Matrix3d::Identity(), HandModel::ThumbSide::kRight);
  EXPECT_EQ(R_B_G.col(0), Eigen::Vector3d::UnitX());
}

TEST(HandModel, SqueezingFlattensAndSpreadsThePads) {
  const HandModel hand(HandModel::Params{}, 0.06, Eigen::Matrix3d::Identity());
  EXPECT_EQ(hand.squeeze(-3.0), 0.0);
  EXPECT_NEAR(hand.squeeze(10.0), 0.5, 1e-12);
  EXPECT_LT(hand.squeeze(1000.0), 1.0);
  const HandShape relaxed = hand.shape(0.0), firm = hand.shape(40.0);
  ASSERT_EQ(relaxed.capsules_B.size(), firm.capsules_B.size());
  // Default: 3 fingers x 3 phalanges, the thumb's 2, the palm's 3.
  EXPECT_EQ(relaxed.capsules_B.size(), 14u);
  EXPECT_GT(firm.capsules_B[0].radius_m, relaxed.capsules_B[0].radius_m);
  // The outer fingers farther apart, the finger pads closer to the -Gx face (x = -0.03).
  EXPECT_GT(std::abs(firm.capsules_B[6].b.y() - firm.capsules_B[0].b.y()),
            std::abs(relaxed.capsules_B[6].b.y() - relaxed.capsules_B[0].b.y()));
  EXPECT_GT(firm.capsules_B[1].a.x(), relaxed.capsules_B[1].a.x());
  EXPECT_LT(firm.capsules_B[1].a.x() + firm.capsules_B[1].radius_m, -0.03 + 0.003);
}

TEST(HandModel, CoversMarkersAndMoreWithMoreForce) {
  const CubeModel model = CubeModel::default_model();
  const CubeRenderer renderer(model, CameraIntrinsics::ideal(320, 240, 300));
  const Eigen::Isometry3d T_C_B = pose(0.45, oblique());
  const size_t faces = renderer.visible_markers(T_C_B).size();
  ASSERT_EQ(faces, 3u);
  int strictly_more = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const HandModel::Params params = HandModel::variant(seed);
    const HandModel hand(params, model.edge_m,
                         HandModel::grip_frame_B(T_C_B.linear(), params.thumb_side));
    RenderParams p = clean();
    double previous = -1;
    for (double force_n : {0.0, 5.0, 40.0}) {
      p.hand = hand.shape(force_n);
      const double cover = total_cover(renderer.visible_markers(T_C_B, p), faces);
      EXPECT_GE(cover, previous - 1e-9) << "variant " << seed << " at " << force_n << " N";
      if (force_n == 0.0) {
        EXPECT_GT(cover, 0.05) << "variant " << seed;
      }
      if (force_n == 40.0 && cover > previous + 0.02) ++strictly_more;
      previous = cover;
    }
  }
  EXPECT_GE(strictly_more, 6);
  // The image agrees: fingers towards the camera change more pixels when squeezing.
  HandModel::Params towards = HandModel::variant(1);
  towards.thumb_side = HandModel::ThumbSide::kAwayFromCamera;
  const HandModel hand(towards, model.edge_m,
                       HandModel::grip_frame_B(T_C_B.linear(), towards.thumb_side));
  const cv::Mat bare = renderer.render(T_C_B, clean());
  const auto changed = [&](double force_n) {
    RenderParams p = clean();
    p.hand = hand.shape(force_n);
    cv::Mat diff;
    cv::absdiff(renderer.render(T_C_B, p), bare, diff);
    return cv::countNonZero(diff > 10);
  };
  const int relaxed = changed(0.0), firm = changed(40.0);
  EXPECT_GT(relaxed, 500);
  EXPECT_GT(firm, relaxed);
}

TEST(HandModel, TheCubeHidesAFingerBehindIt) {
  const CubeModel model = CubeModel::default_model();
  const CubeRenderer renderer(model, CameraIntrinsics::ideal(320, 240, 300));
  const Eigen::Isometry3d T_C_B = pose(0.4, Eigen::Matrix3d::Identity());  // -z face... +z away
  const cv::Mat bare = renderer.render(T_C_B, clean());
  // A finger across the back of the cube (B +z is away from the camera here), inside its
  // silhouette: hidden.
  RenderParams behind = clean();
  behind.hand.capsules_B = {{Eigen::Vector3d(-0.02, 0.0, 0.04), Eigen::Vector3d(0.02, 0.0, 0.04), 0.008}};
  EXPECT_EQ(cv::norm(renderer.render(T_C_B, behind), bare, cv::NORM_INF), 0.0);
  EXPECT_EQ(renderer.visible_markers(T_C_B, behind).front().covered_fraction, 0.0);
  // The same finger across the front face: drawn, over the marker.
  RenderParams front = clean();
  front.hand.capsules_B = {{Eigen::Vector3d(-0.02, 0.0, -0.04), Eigen::Vector3d(0.02, 0.0, -0.04), 0.008}};
  const cv::Mat covered = renderer.render(T_C_B, front);
  EXPECT_GT(cv::norm(covered, bare, cv::NORM_INF), 50.0);
  const auto truth = renderer.visible_markers(T_C_B, front);
  ASSERT_EQ(truth.size(), 1u);
  // 16 mm of the marker's 40 mm height (the camera's perspective widens it a little).
  EXPECT_NEAR(truth.front().covered_fraction, 0.4, 0.1);
  for (bool corner : truth.front().corner_covered) EXPECT_FALSE(corner);
  // A finger half behind, half beside the cube: only the part beside it shows.
  RenderParams beside = clean();
  beside.hand.capsules_B = {{Eigen::Vector3d(0.0, 0.0, 0.04), Eigen::Vector3d(0.08, 0.0, 0.04), 0.008}};
  const cv::Mat half = renderer.render(T_C_B, beside);
  // The cube spans x in [-0.03, 0.03] m at 0.37-0.43 m: pixels 160 +- 24 (front face) at f = 300.
  EXPECT_EQ(cv::norm(half(cv::Rect(140, 100, 40, 40)), bare(cv::Rect(140, 100, 40, 40)), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(half(cv::Rect(195, 110, 20, 20)), bare(cv::Rect(195, 110, 20, 20)), cv::NORM_INF), 30.0);
}

TEST(HandModel, RefusesBadParameters) {
  HandModel::Params p;
  p.finger_width_m = 0.0;
  EXPECT_THROW(HandModel(p, 0.06, Eigen::Matrix3d::Identity()), std::invalid_argument);
  p = HandModel::Params{};
  p.fingers = 5;
  EXPECT_THROW(HandModel(p, 0.06, Eigen::Matrix3d::Identity()), std::invalid_argument);
  p = HandModel::Params{};
  EXPECT_THROW(HandModel(p, 0.0, Eigen::Matrix3d::Identity()), std::invalid_argument);
  EXPECT_THROW(HandModel(p, 0.06, 2.0 * Eigen::Matrix3d::Identity()), std::invalid_argument);
  RenderParams bad;
  bad.hand.capsules_B = {{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), 0.0}};
  const CubeRenderer renderer(CubeModel::default_model(), CameraIntrinsics::ideal(64, 48, 60));
  EXPECT_THROW(renderer.render(pose(0.4, Eigen::Matrix3d::Identity()), bad), std::invalid_argument);
}

TEST(HandModel, TheSyntheticCameraDrawsItAtTheGripForce) {
  const CubeModel model = CubeModel::default_model();
  const std::shared_ptr<const Motion> motion = make_motion("rest", 1);
  SyntheticCameraParams cp;
  cp.start_host_ns = 0;
  cp.render.read_noise = 0;
  cp.hand = HandModel::variant(2);
  cp.hand->thumb_side = HandModel::ThumbSide::kAwayFromCamera;  // fingers towards the camera
  cp.grip_force_n = [](double t_s) { return t_s < 0.5 ? 0.0 : 40.0; };
  SyntheticCamera camera(CubeRenderer(model, CameraIntrinsics::ideal(320, 240, 300)), motion, cp);
  ASSERT_TRUE(camera.hand().has_value());
  const RenderParams early = camera.render_params(0), late = camera.render_params(30);
  ASSERT_FALSE(early.hand.capsules_B.empty());
  EXPECT_GT(late.hand.capsules_B[0].radius_m, early.hand.capsules_B[0].radius_m);
  // The frame is what render_params says, and the ground truth accounts for the hand.
  vision::Frame frame;
  ASSERT_TRUE(camera.read(frame));
  EXPECT_EQ(cv::norm(frame.image, camera.renderer().render(camera.T_C_B(0), early), cv::NORM_INF), 0.0);
  double cover = 0;
  for (const auto& m : camera.renderer().visible_markers(camera.T_C_B(0), early)) cover += m.covered_fraction;
  EXPECT_GT(cover, 0.1);
}

}  // namespace
}  // namespace cubexr::sim

// The rolling shutter: a cube moving sideways has its vertical edges sheared by the readout (the
// lower rows see it later), the global shutter keeps them vertical, and the ground-truth corners
// are where each corner's row saw them.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/sim/cube_renderer.hpp"

namespace cubexr::sim {
namespace {

using vision::CameraIntrinsics;
using vision::CubeModel;

// Sub-pixel column where row y first crosses half way from the background to the face, scanning
// right from from_x.
double edge_x(const cv::Mat& image, int y, int from_x, int to_x) {
  const double low = image.at<uchar>(y, from_x), high = image.at<uchar>(y, to_x);
  const double half = 0.5 * (low + high);
  for (int x = from_x; x < to_x; ++x) {
    const double a = image.at<uchar>(y, x), b = image.at<uchar>(y, x + 1);
    if (a < half && b >= half) return x + (half - a) / (b - a);
  }
  return -1;
}

TEST(RollingShutter, ShearsAMovingVerticalEdge) {
  const int height = 240;
  const CubeRenderer renderer(CubeModel::default_model(), CameraIntrinsics::ideal(320, height, 300));
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  T_C_B.translation() = Eigen::Vector3d(0, 0, 0.4);
  RenderParams p;
  p.read_noise = 0;
  p.gamma = 1.0;
  p.v_C_m_s = Eigen::Vector3d(0.5, 0, 0);
  // The front face (z = 0.37 m) spans rows 120 +- 24; its left edge at x = 135.7 px.
  const int top = 102, bottom = 138;
  const cv::Mat global = renderer.render(T_C_B, p);
  EXPECT_NEAR(edge_x(global, top, 125, 141), edge_x(global, bottom, 125, 141), 0.05);
  EXPECT_NEAR(edge_x(global, 120, 125, 141), 160 - 0.03 / 0.37 * 300, 0.15);

  p.readout_s = 0.030;
  p.readout_bands = height;  // one pose per row: the shear is exact
  const cv::Mat rolling = renderer.render(T_C_B, p);
  // Row y is read (y + 0.5) / 240 - 0.5 readouts after the middle: 36 rows apart -> 4.5 ms, the
  // cube 2.25 mm further right -> 1.82 px at 0.37 m.
  const double expected = 0.5 * 0.030 * (bottom - top) / height * 300 / 0.37;
  const double shear = edge_x(rolling, bottom, 125, 141) - edge_x(rolling, top, 125, 141);
  EXPECT_NEAR(shear, expected, 0.15 * expected);
  // The middle row is at T_C_B's time.
  EXPECT_NEAR(edge_x(rolling, 120, 125, 141), edge_x(global, 120, 125, 141), 0.1);

  // The ground truth follows: the marker's bottom corners (OpenCV order 3, 2) lie to the right
  // of its top ones (0, 1) by the shear over their rows.
  const auto truth = renderer.visible_markers(T_C_B, p);
  const auto still = renderer.visible_markers(T_C_B, RenderParams{});
  ASSERT_EQ(truth.size(), 1u);
  ASSERT_EQ(still.size(), 1u);
  for (size_t i = 0; i < 4; ++i) {
    const cv::Point2d c = still[0].corners_px[i];
    const double dt = 0.030 * ((c.y + 0.5) / height - 0.5);
    const double dx = 0.5 * dt * 300 / 0.37;
    EXPECT_NEAR(truth[0].corners_px[i].x - c.x, dx, 0.05 * std::abs(dx) + 0.01) << i;
    EXPECT_NEAR(truth[0].corners_px[i].y, c.y, 1e-9);
  }
  // Without motion the readout changes nothing.
  p.v_C_m_s.setZero();
  EXPECT_EQ(cv::norm(renderer.render(T_C_B, p), [&] {
    RenderParams q = p;
    q.readout_s = 0;
    return renderer.render(T_C_B, q);
  }(), cv::NORM_INF), 0.0);
  p.readout_bands = 0;
  EXPECT_THROW(renderer.render(T_C_B, p), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::sim

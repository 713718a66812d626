// The edge bias (issue 14): corners and poses without being told the camera's tone curve or
// sharpening, on frames of the renderer's camera pipeline (core/sim/camera_pipeline.hpp) at
// 0.5 m, 1280x720, f = 900 px; the pattern edges it measures; the outer quad moved by it; the
// frame's estimate standing in for a marker that cannot measure its own.
#include "core/vision/edge_bias.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "core/sim/cube_renderer.hpp"
#include "core/vision/corner_refinement.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/marker_image.hpp"

namespace cubexr::vision {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d three_faces_pose(double spin_rad, double x_m, double y_m) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(spin_rad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(2.4, Eigen::Vector3d(1, -1, 0).normalized()))
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(x_m, y_m, 0.5);
  return t;
}

struct Camera {
  const char* name;
  sim::ToneCurve tone;
  double sharpen_amount;  // unsharp mask on the encoded image, radius 1.5 px
};

class EdgeBiasTest : public ::testing::Test {
 protected:
  CameraIntrinsics cam_ = CameraIntrinsics::ideal(1280, 720, 900.0);
  CubeModel cube_ = CubeModel::default_model();
  sim::CubeRenderer renderer_{cube_, cam_};

  cv::Mat render(const Eigen::Isometry3d& T_C_B, const Camera& c, uint64_t seed) const {
    sim::RenderParams rp;
    rp.blur_px = 0.6;
    sim::CameraPipelineParams pipeline;
    pipeline.tone = c.tone;
    pipeline.sharpen_amount = c.sharpen_amount;
    pipeline.sharpen_radius_px = 1.5;
    pipeline.read_noise = 2.0 / 255.0;
    rp.camera = pipeline;
    rp.seed = seed;
    return renderer_.render(T_C_B, rp);
  }
};

double position_error_m(const CubeDetection& d, const Eigen::Isometry3d& truth) {
  return d.pose.ok ? (d.pose.p_C_B - truth.translation()).norm() : 1e9;
}

// Issue 14's bounds for every tone curve, with and without sharpening, at default settings (the
// linearisation assumes gamma 2.2), on poses with three faces in view (all seen at ~55°): each
// frame within the p95 bound (1 mm, 0.3°). Where the fixed-gamma refinement is millimetres off
// (linear; gamma 2.2 and sRGB sharpened) the correction takes most of it away.
TEST_F(EdgeBiasTest, PosesAreUnbiasedForAnyToneCurveWithAndWithoutSharpening) {
  const Camera cameras[] = {{"linear", sim::ToneCurve::linear(), 0.0},
                            {"linear+sharpening", sim::ToneCurve::linear(), 0.8},
                            {"gamma 2.2", sim::ToneCurve::power(2.2), 0.0},
                            {"gamma 2.2+sharpening", sim::ToneCurve::power(2.2), 0.8},
                            {"sRGB", sim::ToneCurve::srgb(), 0.0},
                            {"sRGB+sharpening", sim::ToneCurve::srgb(), 0.8}};
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> spin(0, 2 * std::numbers::pi), lateral(-0.06, 0.06);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 2; ++i) {
    const double s = spin(rng), x = lateral(rng), y = lateral(rng);
    poses.push_back(three_faces_pose(s, x, y));
  }

  uint64_t seed = 1;
  for (const Camera& c : cameras) {
    CubeDetector detector(cube_, cam_);
    CubeDetectorParams fixed_params;
    fixed_params.edge_bias.enabled = false;
    CubeDetector fixed_gamma(cube_, cam_, fixed_params);
    double sum_mm = 0, fixed_sum_mm = 0;
    for (const Eigen::Isometry3d& truth : poses) {
      const cv::Mat image = render(truth, c, seed++);
      const CubeDetection& d = detector.detect(image);
      ASSERT_TRUE(d.pose.ok) << c.name;
      EXPECT_TRUE(detector.edge_bias().frame_estimate().valid) << c.name;
      const double error_mm = position_error_m(d, truth) * 1e3;
      EXPECT_LT(error_mm, 1.0) << c.name;
      EXPECT_LT(d.pose.q_C_B.angularDistance(Eigen::Quaterniond(truth.linear())), 0.3 * kDeg)
          << c.name;
      sum_mm += error_mm;
      fixed_sum_mm += position_error_m(fixed_gamma.detect(image), truth) * 1e3;
    }
    if (fixed_sum_mm > 2 * 1.5) {
      EXPECT_LT(sum_mm, fixed_sum_mm / 4) << c.name;
    }
  }
}

// What the estimate says: a linear camera linearised as gamma 2.2 makes black grow (the edges
// move towards white); sharpening makes it shrink; the right curve without sharpening, nothing.
// The running per-camera estimate follows the frames'.
TEST_F(EdgeBiasTest, TheEstimateHasTheSignOfTheToneCurvesError) {
  const Eigen::Isometry3d truth = three_faces_pose(1.0, 0.01, -0.02);
  const auto bias_of = [&](const Camera& c) {
    CubeDetector detector(cube_, cam_);
    for (uint64_t seed = 1; seed <= 2; ++seed) detector.detect(render(truth, c, seed));
    EXPECT_TRUE(detector.edge_bias().running_estimate().valid) << c.name;
    EXPECT_NEAR(detector.edge_bias().running_estimate().bias_px,
                detector.edge_bias().frame_estimate().bias_px, 0.05)
        << c.name;
    return detector.edge_bias().frame_estimate().bias_px;
  };
  EXPECT_GT(bias_of({"linear", sim::ToneCurve::linear(), 0.0}), 0.2);
  EXPECT_NEAR(bias_of({"gamma 2.2", sim::ToneCurve::power(2.2), 0.0}), 0.0, 0.03);
  EXPECT_LT(bias_of({"gamma 2.2+sharpening", sim::ToneCurve::power(2.2), 0.8}), -0.1);
}

// The override: markers.gamma set to the camera's still gives the pose, with or without the
// correction (which then finds next to nothing to remove).
TEST_F(EdgeBiasTest, TheCamerasGammaAsAnOverrideStillWorks) {
  const Eigen::Isometry3d truth = three_faces_pose(2.0, -0.02, 0.01);
  const cv::Mat linear_image = render(truth, {"linear", sim::ToneCurve::linear(), 0.0}, 5);
  for (const bool correct : {true, false}) {
    CubeDetectorParams params;
    params.markers.gamma = 1.0;
    params.edge_bias.enabled = correct;
    CubeDetector detector(cube_, cam_, params);
    const CubeDetection& d = detector.detect(linear_image);
    ASSERT_TRUE(d.pose.ok) << correct;
    EXPECT_LT(position_error_m(d, truth), 0.3e-3) << correct;
    if (correct) {
      EXPECT_NEAR(detector.edge_bias().frame_estimate().bias_px, 0.0, 0.05);
    }
  }
}

// Through a lens with distortion: the crossings are measured in the image as it is and fitted in
// the undistorted one, the outer edges moved there and distorted back.
TEST_F(EdgeBiasTest, WorksThroughLensDistortion) {
  CameraIntrinsics lens = cam_;
  lens.distortion = cv::Vec<double, 5>(-0.25, 0.08, 0.0005, -0.0005, 0.0);
  const sim::CubeRenderer renderer(cube_, lens);
  const Eigen::Isometry3d truth = three_faces_pose(0.7, 0.09, 0.05);  // off-centre: more bending
  sim::RenderParams rp;
  rp.blur_px = 0.6;
  sim::CameraPipelineParams pipeline;
  pipeline.tone = sim::ToneCurve::linear();
  pipeline.read_noise = 2.0 / 255.0;
  rp.camera = pipeline;
  rp.seed = 21;
  const cv::Mat image = renderer.render(truth, rp);
  CubeDetector corrected(cube_, lens);
  CubeDetectorParams fixed_params;
  fixed_params.edge_bias.enabled = false;
  CubeDetector fixed_gamma(cube_, lens, fixed_params);
  const CubeDetection& d = corrected.detect(image);
  ASSERT_TRUE(d.pose.ok);
  EXPECT_LT(position_error_m(d, truth), 0.5e-3);
  EXPECT_GT(position_error_m(fixed_gamma.detect(image), truth), 2e-3);
}

TEST(MarkerPatternEdges, EveryBlackWhiteCellPairOnceWithItsWhiteSide) {
  const MarkerFamily family = parse_marker_family("aruco:DICT_4X4_50");
  const int n = family.cells();
  const cv::Mat cells = marker_image(family, 7, 1);
  int expected = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j + 1 < n; ++j) {
      expected += (cells.at<uchar>(i, j) != cells.at<uchar>(i, j + 1));
      expected += (cells.at<uchar>(j, i) != cells.at<uchar>(j + 1, i));
    }
  }
  const std::vector<PatternEdge> edges = marker_pattern_edges(family, 7);
  int covered = 0;  // cell pairs, as edges of the same polarity along a line are merged
  for (const PatternEdge& e : edges) {
    EXPECT_GT(e.c, 0);  // the outer square's own edges are not pattern edges
    EXPECT_LT(e.c, n);
    for (double t = e.from + 0.5; t < e.to; t += 1.0) {
      ++covered;
      // The cell on the white side, half a cell from the edge, is white; the other black.
      const double off = 0.5 * e.white_side;
      const int wx = static_cast<int>(std::floor(e.constant_x ? e.c + off : t));
      const int wy = static_cast<int>(std::floor(e.constant_x ? t : e.c + off));
      const int bx = static_cast<int>(std::floor(e.constant_x ? e.c - off : t));
      const int by = static_cast<int>(std::floor(e.constant_x ? t : e.c - off));
      EXPECT_EQ(cells.at<uchar>(wy, wx), 255);
      EXPECT_EQ(cells.at<uchar>(by, bx), 0);
    }
  }
  EXPECT_EQ(covered, expected);
  EXPECT_LT(edges.size(), static_cast<size_t>(expected));  // some runs are merged
  EXPECT_EQ(marker_pattern_edges(parse_marker_family("seed:cubexr256"), 3).size(), 4u);
  EXPECT_FALSE(marker_pattern_edges(parse_marker_family("apriltag:36h11"), 0).empty());
  EXPECT_THROW(marker_pattern_edges(family, 50), std::invalid_argument);
  EXPECT_THROW(marker_pattern_edges(parse_marker_family("seed:cubexr256"), 256),
               std::invalid_argument);
}

TEST(RemoveEdgeBias, MovesEachSideInwardsByTheBias) {
  std::array<cv::Point2d, 4> square = {
      cv::Point2d(100, 100), cv::Point2d(160, 100), cv::Point2d(160, 160), cv::Point2d(100, 160)};
  remove_edge_bias(square, 0.25, nullptr);
  EXPECT_NEAR(square[0].x, 100.25, 1e-9);
  EXPECT_NEAR(square[0].y, 100.25, 1e-9);
  EXPECT_NEAR(square[2].x, 159.75, 1e-9);
  EXPECT_NEAR(square[2].y, 159.75, 1e-9);
  remove_edge_bias(square, -0.25, nullptr);  // towards black: the square grows back
  EXPECT_NEAR(square[1].x, 160.0, 1e-9);
  EXPECT_NEAR(square[1].y, 100.0, 1e-9);
}

// A marker that cannot measure its own bias (here: an id outside the family) takes the frame's,
// which comes from the others.
TEST_F(EdgeBiasTest, AMarkerWithoutItsOwnEstimateTakesTheFrames) {
  const Eigen::Isometry3d truth = three_faces_pose(0.5, 0.0, 0.0);
  const cv::Mat image = render(truth, {"linear", sim::ToneCurve::linear(), 0.0}, 9);
  CubeDetectorParams params;
  params.edge_bias.enabled = false;  // refined corners, not yet corrected
  CubeDetector detector(cube_, cam_, params);
  std::vector<MarkerObservation> markers = detector.detect(image).markers;
  ASSERT_GE(markers.size(), 2u);
  MarkerObservation stranger = markers.front();
  stranger.id = 1000;
  markers.push_back(stranger);

  EdgeBiasCorrector corrector(cube_.family, &cam_);
  const cv::Mat lut = make_linearisation_lut(2.2);
  corrector.begin_frame();
  for (const MarkerObservation& m : markers) corrector.measure(image, m, lut);
  const std::array<cv::Point2d, 4> before = markers.back().corners_px;
  corrector.apply(markers);
  ASSERT_TRUE(corrector.frame_estimate().valid);
  EXPECT_GT(corrector.frame_estimate().bias_px, 0.2);
  std::array<cv::Point2d, 4> expected = before;
  remove_edge_bias(expected, corrector.frame_estimate().bias_px, &cam_);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(markers.back().corners_px[i].x, expected[i].x, 1e-9);
    EXPECT_NEAR(markers.back().corners_px[i].y, expected[i].y, 1e-9);
  }
}

TEST(EdgeBiasCorrector, BadParamsAreNamed) {
  EdgeBiasParams p;
  p.running_weight = 0;
  try {
    EdgeBiasCorrector c(CubeModel::default_model().family, nullptr, p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("running_weight"), std::string::npos);
  }
}

}  // namespace
}  // namespace cubexr::vision

// A series' pixel polylines: gaps, clipping, thinning, dashes.
#include "core/plot/series_path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace cubexr::plot {
namespace {

constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

AxisMap unit_map() {
  return AxisMap{0.0, 10.0, 0.0, 1.0, cv::Size(101, 51)};
}

SeriesPathParams solid() {
  SeriesPathParams p;
  p.shift = 0;  // whole pixels: easy to check
  return p;
}

TEST(SeriesPath, MapsDataToPixelCentres) {
  const std::vector<double> t{0.0, 10.0}, v{0.0, 1.0};
  std::vector<std::vector<cv::Point>> runs;
  series_path(t, v, unit_map(), solid(), runs);
  ASSERT_EQ(runs.size(), 1u);
  ASSERT_EQ(runs[0].size(), 2u);
  EXPECT_EQ(runs[0][0], cv::Point(0, 50));   // t0, lo: bottom left
  EXPECT_EQ(runs[0][1], cv::Point(100, 0));  // t1, hi: top right
}

TEST(SeriesPath, NaNBreaksTheLineAndALoneSampleIsADot) {
  const std::vector<double> t{0, 1, 2, 3, 4, 5, 6};
  const std::vector<double> v{0.5, 0.5, kMissing, 0.5, kMissing, 0.5, 0.5};
  std::vector<std::vector<cv::Point>> runs;
  series_path(t, v, unit_map(), solid(), runs);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].size(), 2u);
  ASSERT_EQ(runs[1].size(), 2u);  // the lone sample at t = 3
  EXPECT_EQ(runs[1][0], runs[1][1]);
  EXPECT_EQ(runs[1][0].x, 30);
  EXPECT_EQ(runs[2].size(), 2u);
}

TEST(SeriesPath, ClipsToTheAreaAndSurvivesHugeValues) {
  const std::vector<double> t{0.0, 5.0, 10.0};
  const std::vector<double> v{0.5, 1e12, 0.5};
  std::vector<std::vector<cv::Point>> runs;
  series_path(t, v, unit_map(), solid(), runs);
  ASSERT_EQ(runs.size(), 2u);  // up to the top border, then down from it
  for (const auto& run : runs) {
    for (const cv::Point& p : run) {
      EXPECT_GE(p.y, -2);
      EXPECT_LE(p.y, 52);
    }
  }
  // The slope of the visible part is the data's: the run leaves the area almost where it started.
  EXPECT_NEAR(runs[0].back().x, 0.0, 1.0);
}

TEST(SeriesPath, ThinningKeepsABudgetAndTheGaps) {
  const int n = 100000;
  std::vector<double> t(n), v(n);
  for (int i = 0; i < n; ++i) {
    t[i] = 10.0 * i / (n - 1);
    v[i] = 0.5;
  }
  v[n / 2 + 3] = kMissing;  // one NaN, not on a kept sample
  SeriesPathParams p = solid();
  p.max_points = 1000;
  std::vector<std::vector<cv::Point>> runs;
  series_path(t, v, unit_map(), p, runs);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_LE(runs[0].size() + runs[1].size(), 1000u);
}

TEST(SeriesPath, DashesAlternate) {
  const std::vector<double> t{0.0, 10.0}, v{0.5, 0.5};
  SeriesPathParams p = solid();
  p.dashed = true;
  p.dash_on_px = 6.0;
  p.dash_off_px = 4.0;
  std::vector<std::vector<cv::Point>> runs;
  series_path(t, v, unit_map(), p, runs);
  ASSERT_EQ(runs.size(), 10u);  // 100 px / (6 + 4)
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ASSERT_EQ(runs[i].size(), 2u);
    EXPECT_EQ(runs[i][0].x, static_cast<int>(10 * i));
    EXPECT_EQ(runs[i][1].x, static_cast<int>(10 * i + 6));
  }
}

}  // namespace
}  // namespace cubexr::plot

// The time-series plot: layout, where the series land (and do not), gaps, dashes, limits, errors,
// PNG writing, and the redraw time a live window needs.
#include "core/plot/time_series_plot.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace cubexr::plot {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

std::filesystem::path temp_png(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("cubexr_tsplot_" + std::to_string(::getpid()) + "_" + name + ".png");
}

// CUBEXR_KEEP_PLOTS=1 keeps the PNGs in the temporary directory, to look at them.
void remove_unless_kept(const std::filesystem::path& path) {
  if (std::getenv("CUBEXR_KEEP_PLOTS") == nullptr) std::filesystem::remove(path);
}

Series make_series(const std::string& label, Rgb colour, int n, double t_end, double (*f)(double)) {
  Series s;
  s.label = label;
  s.colour = colour;
  for (int i = 0; i < n; ++i) {
    const double t = t_end * i / (n - 1);
    s.t_s.push_back(t);
    s.value.push_back(f(t));
  }
  return s;
}

double sine(double t) {
  return std::sin(2.0 * kPi * t / 5.0);
}
double ramp(double t) {
  return 0.1 * t;
}
double quarter(double) {
  return 0.25;
}

// How much of `colour` a pixel holds when it is `colour` blended over white (anti-aliasing: a
// line's rim is a light blend, its core nearly the colour): the blend weight in 0..1, or 0 when the
// pixel is not such a blend (another colour, a grid line of another hue).
double alpha_of(const cv::Vec3b& px, Rgb colour) {
  const double c[3] = {255.0 - colour.b, 255.0 - colour.g, 255.0 - colour.r};
  const double p[3] = {255.0 - px[0], 255.0 - px[1], 255.0 - px[2]};
  const double a =
      (c[0] * p[0] + c[1] * p[1] + c[2] * p[2]) / (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  for (int k = 0; k < 3; ++k) {
    if (std::abs(p[k] - a * c[k]) > 12.0) return 0.0;
  }
  return std::clamp(a, 0.0, 1.0);
}

bool is_colour(const cv::Vec3b& px, Rgb colour, double min_alpha = 0.4) {
  return alpha_of(px, colour) >= min_alpha;
}

int count_colour(const cv::Mat& image, const cv::Rect& rect, Rgb colour) {
  int count = 0;
  for (int r = rect.y; r < rect.y + rect.height; ++r) {
    for (int c = rect.x; c < rect.x + rect.width; ++c)
      count += is_colour(image.at<cv::Vec3b>(r, c), colour);
  }
  return count;
}

// The row of a line crossing `column` of `area`: the centroid of its colour's weight.
double line_row(const cv::Mat& image, const cv::Rect& area, int column, Rgb colour) {
  double sum = 0.0, weight = 0.0;
  for (int r = area.y; r < area.y + area.height; ++r) {
    const double a = alpha_of(image.at<cv::Vec3b>(r, column), colour);
    if (a < 0.2) continue;
    sum += a * r;
    weight += a;
  }
  return weight > 0.0 ? sum / weight : -1.0;
}

TimeSeriesPlotParams with_thickness(int px) {
  TimeSeriesPlotParams params;
  params.line_thickness_px = px;
  return params;
}

int column_of(double t, double t0, double t1, const cv::Rect& area) {
  return area.x + static_cast<int>(std::lround((t - t0) / (t1 - t0) * (area.width - 1)));
}

TEST(TimeSeriesPlot, ImageSizeIsHeaderPanelsAndAxis) {
  std::vector<Panel> panels(2);
  panels[0].series.push_back(make_series("a", kBlue, 50, 10.0, sine));
  panels[1].series.push_back(make_series("b", kRed, 50, 10.0, ramp));
  TimeSeriesPlotParams params;
  params.title = "a header";
  const cv::Mat image = render_time_series(panels, params);
  EXPECT_EQ(image.type(), CV_8UC3);
  EXPECT_EQ(image.cols, 1100);
  EXPECT_EQ(image.rows, kHeaderHeightPx + 2 * 190 + kTimeAxisHeightPx);
  EXPECT_EQ(image.rows, image_height_px(2, params));

  params.title.clear();  // no header
  params.width_px = 640;
  params.panel_height_px = 120;
  const cv::Mat bare = render_time_series(panels, params);
  EXPECT_EQ(bare.cols, 640);
  EXPECT_EQ(bare.rows, 2 * 120 + kTimeAxisHeightPx);
  // The data areas are inside their panels and inside the image.
  for (std::size_t p = 0; p < 2; ++p) {
    const cv::Rect area = plot_area(p, params);
    EXPECT_GE(area.y, static_cast<int>(p) * 120);
    EXPECT_LE(area.y + area.height, static_cast<int>(p + 1) * 120);
    EXPECT_LE(area.x + area.width, 640);
  }
}

TEST(TimeSeriesPlot, SeriesColourOnlyInItsOwnPanel) {
  std::vector<Panel> panels(2);
  panels[0].title = "sine";
  panels[0].series.push_back(make_series("sine", kRed, 500, 10.0, sine));
  panels[1].title = "ramp";
  panels[1].series.push_back(make_series("ramp", kBlue, 500, 10.0, ramp));
  for (const int thickness : {1, 2}) {
    SCOPED_TRACE("thickness " + std::to_string(thickness));
    const cv::Mat image = render_time_series(panels, with_thickness(thickness));
    const cv::Rect a0 = plot_area(0), a1 = plot_area(1);
    // A line ~1000 px long (longer along the sine's slopes), at least one pixel across.
    EXPECT_GT(count_colour(image, a0, kRed), 1000);
    EXPECT_EQ(count_colour(image, a1, kRed), 0);
    EXPECT_GT(count_colour(image, a1, kBlue), 1000);
    EXPECT_EQ(count_colour(image, a0, kBlue), 0);
    // The sine spans its panel: red near the top and near the bottom rows (5 % margin).
    EXPECT_GT(count_colour(image, cv::Rect(a0.x, a0.y, a0.width, a0.height / 8), kRed), 0);
    EXPECT_GT(count_colour(image, cv::Rect(a0.x, a0.y + a0.height * 7 / 8, a0.width, a0.height / 8),
                           kRed),
              0);
  }
}

TEST(TimeSeriesPlot, NaNGapLeavesNoPixelsInItsTimeRange) {
  Series s = make_series("tracked", kGreen, 1001, 10.0, sine);
  for (std::size_t i = 0; i < s.t_s.size(); ++i) {
    if (s.t_s[i] > 4.0 && s.t_s[i] < 6.0) s.value[i] = kNaN;
  }
  const std::vector<Panel> panels{Panel{"gap", "m", {s}, std::nullopt}};
  for (const int thickness : {1, 2}) {
    SCOPED_TRACE("thickness " + std::to_string(thickness));
    const cv::Mat image = render_time_series(panels, with_thickness(thickness));
    const cv::Rect area = plot_area(0);
    // The line ends at the last finite samples (t = 4.0 and 6.0); 2 px of line width on either
    // side.
    const int gap_from = column_of(4.0, 0.0, 10.0, area) + 3;
    const int gap_to = column_of(6.0, 0.0, 10.0, area) - 3;
    ASSERT_GT(gap_to - gap_from, 150);
    EXPECT_EQ(
        count_colour(image, cv::Rect(gap_from, area.y, gap_to - gap_from, area.height), kGreen), 0);
    // ~390 columns on either side, each crossed by the line.
    EXPECT_GT(
        count_colour(image, cv::Rect(area.x, area.y, gap_from - 10 - area.x, area.height), kGreen),
        380);
    EXPECT_GT(
        count_colour(image,
                     cv::Rect(gap_to + 10, area.y, area.x + area.width - gap_to - 10, area.height),
                     kGreen),
        380);
  }
}

TEST(TimeSeriesPlot, FixedYRangePutsAValueAtItsRow) {
  Panel panel{
      "fixed", "N", {make_series("quarter", kPurple, 100, 10.0, quarter)}, std::pair{0.0, 1.0}};
  for (const int thickness : {1, 2}) {
    SCOPED_TRACE("thickness " + std::to_string(thickness));
    const cv::Mat image = render_time_series({panel}, with_thickness(thickness));
    const cv::Rect area = plot_area(0);
    const double expected_row = area.y + (1.0 - 0.25) * (area.height - 1);
    for (const int column : {area.x + 50, area.x + area.width / 2, area.x + area.width - 50}) {
      EXPECT_NEAR(line_row(image, area, column, kPurple), expected_row, 2.0) << "column " << column;
    }
  }
}

TEST(TimeSeriesPlot, DefaultYRangeHasAFivePercentMargin) {
  // A ramp 0..1: the lowest value 5 % of the span above the bottom row, the highest below the top.
  Panel panel{"ramp", "", {make_series("ramp", kRed, 200, 10.0, ramp)}, std::nullopt};
  const cv::Mat image = render_time_series({panel});
  const cv::Rect area = plot_area(0);
  const double px_per_unit = (area.height - 1) / 1.1;
  EXPECT_NEAR(line_row(image, area, area.x + 2, kRed), area.y + 1.05 * px_per_unit, 2.0);
  EXPECT_NEAR(line_row(image, area, area.x + area.width - 3, kRed), area.y + 0.05 * px_per_unit,
              2.0);
}

TEST(TimeSeriesPlot, DashedSeriesHasGapsAlongItsLine) {
  Series truth = make_series("truth", kBlack, 100, 10.0, quarter);
  truth.dashed = true;
  Series estimate = make_series("estimate", kOrange, 100, 10.0, quarter);
  std::vector<Panel> panels{Panel{"dashed", "", {truth}, std::pair{0.0, 1.0}},
                            Panel{"solid", "", {estimate}, std::pair{0.0, 1.0}}};
  const cv::Mat image = render_time_series(panels);
  // Along the row of the line: count the runs of line pixels.
  auto runs_along = [&](std::size_t p, Rgb colour) {
    const cv::Rect area = plot_area(p);
    const int row = area.y + static_cast<int>(std::lround(0.75 * (area.height - 1)));
    int runs = 0;
    bool in_line = false;
    for (int c = area.x + 2; c < area.x + area.width - 2; ++c) {
      const bool on = is_colour(image.at<cv::Vec3b>(row, c), colour, 0.3);
      runs += on && !in_line;
      in_line = on;
    }
    return runs;
  };
  EXPECT_GT(runs_along(0, kBlack), 50);  // ~1000 px at a 12 px pattern
  EXPECT_EQ(runs_along(1, kOrange), 1);
}

TEST(TimeSeriesPlot, LegendSwatchesInTheTitleStrip) {
  Series truth = make_series("true", kGreen, 50, 10.0, ramp);
  truth.dashed = true;
  const std::vector<Panel> panels{
      Panel{"legend", "m", {make_series("estimated", kRed, 50, 10.0, ramp), truth}, std::nullopt}};
  const cv::Mat image = render_time_series(panels);
  const cv::Rect area = plot_area(0);
  const cv::Rect strip(area.x, area.y - kPanelTopPx, area.width, kPanelTopPx);
  EXPECT_GT(count_colour(image, strip, kRed), 15);  // a 22 px swatch, 2 px thick
  EXPECT_GT(count_colour(image, strip, kGreen), 10);
  // The legend is right-aligned: nothing of it in the strip's left half, where the title is.
  const cv::Rect left_half(strip.x, strip.y, strip.width / 2, strip.height);
  EXPECT_EQ(count_colour(image, left_half, kRed) + count_colour(image, left_half, kGreen), 0);
}

TEST(TimeSeriesPlot, MismatchedSizesThrowNamingPanelAndSeries) {
  Series bad = make_series("estimated z", kBlue, 10, 1.0, sine);
  bad.value.pop_back();
  const std::vector<Panel> panels{Panel{"position z", "m", {bad}, std::nullopt}};
  try {
    render_time_series(panels);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("position z"));
    EXPECT_THAT(e.what(), HasSubstr("estimated z"));
    EXPECT_THAT(e.what(), HasSubstr("10"));
    EXPECT_THAT(e.what(), HasSubstr("9"));
  }
  EXPECT_THROW(render_time_series({}), std::invalid_argument);
  const std::vector<Panel> reversed{Panel{"reversed", "", {}, std::pair{1.0, 0.0}}};
  EXPECT_THROW(render_time_series(reversed), std::invalid_argument);
}

TEST(TimeSeriesPlot, PanelWithoutFiniteValuesStillDraws) {
  Series lost = make_series("lost", kRed, 20, 10.0, sine);
  std::fill(lost.value.begin(), lost.value.end(), kNaN);
  std::vector<Panel> panels{
      Panel{"tracked", "m", {make_series("ok", kBlue, 20, 10.0, sine)}, std::nullopt},
      Panel{"untracked", "m", {lost}, std::nullopt}, Panel{"empty", "", {}, std::nullopt}};
  cv::Mat image;
  ASSERT_NO_THROW(image = render_time_series(panels));
  for (std::size_t p = 1; p < 3; ++p) {
    const cv::Rect area = plot_area(p);
    EXPECT_EQ(count_colour(image, area, kRed), 0);
    // The frame is there, and the grey "no data" in the middle.
    EXPECT_LT(image.at<cv::Vec3b>(area.y, area.x + area.width / 2)[0], 200);
    const cv::Rect middle(area.x + area.width / 2 - 40, area.y + area.height / 2 - 10, 80, 20);
    EXPECT_GT(count_colour(image, middle, Rgb{150, 150, 150}), 20);
  }
}

TEST(TimeSeriesPlot, ThinnedSeriesKeepsItsGap) {
  const int n = 200000;
  Series s = make_series("dense", kRed, n, 10.0, sine);
  // One lost sample at t = 5.5 s (off the grid lines), between the kept ones: the samples kept
  // are every 400th (200000 / 500), so the line breaks from sample 109600 to 110400.
  const int lost = 110007;
  s.value[lost] = kNaN;
  TimeSeriesPlotParams params;
  params.max_points_per_series = 500;
  const cv::Mat image = render_time_series({Panel{"dense", "", {s}, std::nullopt}}, params);
  const cv::Rect area = plot_area(0, params);
  // The gap spans two thinned steps (40 ms, ~4 px): the column in its middle is free.
  const int gap_column = column_of(s.t_s[110000], 0.0, 10.0, area);
  int red = 0;
  for (int r = area.y; r < area.y + area.height; ++r)
    red += is_colour(image.at<cv::Vec3b>(r, gap_column), kRed, 0.2);
  EXPECT_EQ(red, 0);
  // Without the NaN the column is crossed.
  s.value[lost] = sine(s.t_s[lost]);
  const cv::Mat whole = render_time_series({Panel{"dense", "", {s}, std::nullopt}}, params);
  red = 0;
  for (int r = area.y; r < area.y + area.height; ++r)
    red += is_colour(whole.at<cv::Vec3b>(r, gap_column), kRed, 0.2);
  EXPECT_GT(red, 0);
  EXPECT_GT(count_colour(image, area, kRed), 1000);
}

TEST(TimeSeriesPlot, WritePngRoundTrip) {
  const std::vector<Panel> panels{
      Panel{"sine", "m", {make_series("sine", kRed, 300, 10.0, sine)}, std::nullopt}};
  const cv::Mat image = render_time_series(panels);
  const std::filesystem::path path = temp_png("round_trip");
  write_png(path.string(), image);
  const cv::Mat read = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(read.empty());
  ASSERT_EQ(read.size(), image.size());
  EXPECT_EQ(cv::norm(read, image, cv::NORM_INF), 0.0);  // PNG is lossless
  remove_unless_kept(path);

  const std::filesystem::path direct = temp_png("plot_time_series");
  plot_time_series(direct.string(), panels);
  EXPECT_EQ(cv::norm(cv::imread(direct.string(), cv::IMREAD_COLOR), image, cv::NORM_INF), 0.0);
  remove_unless_kept(direct);
}

TEST(TimeSeriesPlot, UnwritablePathThrowsNamingIt) {
  const std::vector<Panel> panels{
      Panel{"sine", "", {make_series("sine", kRed, 30, 1.0, sine)}, std::nullopt}};
  const std::string path = "/nonexistent-cubexr-dir/plot.png";
  try {
    plot_time_series(path, panels);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ": cannot write PNG"));
  }
  try {
    write_png(temp_png("empty").string(), cv::Mat());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("empty"));
  }
}

}  // namespace
}  // namespace cubexr::plot

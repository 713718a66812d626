// Time-series plots: stacked panels sharing one time axis, each with its own y axis, grid and
// legend, for `cubexr demo` (estimated vs true trajectory, grip force) and the studio's live view.
//
// Image layout, top to bottom (all panels the same height, the data area inset in each):
//   header        kHeaderHeightPx when params.title is not empty, else nothing
//   panel i       params.panel_height_px: a strip with the title (left) and the legend (right),
//                 then the data area (plot_area()) with the y tick labels and the unit on its left
//   time axis     kTimeAxisHeightPx: the time tick labels and params.time_label
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/plot/colour.hpp"
#include "core/plot/png_writer.hpp"

namespace cubexr::plot {

struct Series {
  std::string label;          // legend text
  std::vector<double> t_s;    // x values (seconds), ascending
  std::vector<double> value;  // same size as t_s; NaN = gap (the line breaks, e.g. while untracked)
  Rgb colour{};
  bool dashed = false;  // e.g. the ground truth
};

struct Panel {
  std::string title;  // drawn top-left inside the panel, e.g. "position x"
  std::string unit;   // y axis label, e.g. "m"
  std::vector<Series> series;
  // Fixed limits (lo < hi); default: from the data, 5 % margin.
  std::optional<std::pair<double, double>> y_range;
};

struct TimeSeriesPlotParams {
  int width_px = 1100;        // the image width (>= 300)
  int panel_height_px = 190;  // each panel, title strip included (>= 80)
  std::string title;          // image header (one line); empty: no header
  std::string time_label = "t [s]";
  int max_points_per_series = 4000;  // evenly thinned beyond (keep gaps); >= 2
  // Series lines, anti-aliased. 1 keeps an estimate and its dashed truth apart and redraws 4
  // panels x 2 series x 2000 points in ~2 ms; 2 is bolder, for slides, and ~7x slower (OpenCV
  // fills a polygon per segment for thick lines).
  int line_thickness_px = 1;
};

// Layout, for callers that map pixels back to data (a cursor in the studio) and for tests.
constexpr int kHeaderHeightPx = 32;
constexpr int kTimeAxisHeightPx = 44;
constexpr int kPlotLeftPx = 84;  // y tick labels and the unit, left of the data area
constexpr int kPlotRightPx = 16;
constexpr int kPanelTopPx = 24;  // the title and legend strip above the data area
constexpr int kPanelBottomPx = 8;

// The image height for `panel_count` panels.
int image_height_px(std::size_t panel_count, const TimeSeriesPlotParams& params = {});

// The data area of panel `panel_index`: its left column is the earliest time of all the data, its
// right column the latest; its top row the panel's y upper limit, its bottom row the lower limit.
cv::Rect plot_area(std::size_t panel_index, const TimeSeriesPlotParams& params = {});

// All panels share one time axis (the union of the data's time range, no margin); "nice" ticks
// (1-2-5 steps) with labels on both axes, light grid, legend per panel (colour swatch + label;
// dashed swatch for dashed series); series drawn in order (put the truth first to see the estimate
// over it). Returns a BGR CV_8UC3 image of params.width_px x image_height_px(). Throws
// std::invalid_argument naming the panel and series when t_s and value differ in size, when there
// is no panel, and for a y_range without lo < hi or params out of range. A panel with no finite
// value still draws (axes, "no data").
cv::Mat render_time_series(const std::vector<Panel>& panels,
                           const TimeSeriesPlotParams& params = {});

// render + write (write_png: core/plot/png_writer.hpp; throws std::runtime_error naming the path).
void plot_time_series(const std::string& png_path, const std::vector<Panel>& panels,
                      const TimeSeriesPlotParams& params = {});

}  // namespace cubexr::plot

// One series' line as pixel polylines: thinned to a point budget, broken at gaps (NaN), clipped
// to the plot area, and optionally cut into dashes. Drawing is then one cv::polylines call.
#pragma once

#include <opencv2/core.hpp>
#include <span>
#include <vector>

namespace cubexr::plot {

// Data -> pixel coordinates of a plot area of `size` (x right, y down, pixel centres): t0 on the
// left column, t1 on the right one, y_hi on the top row, y_lo on the bottom one.
struct AxisMap {
  double t0 = 0.0, t1 = 1.0;
  double y_lo = 0.0, y_hi = 1.0;
  cv::Size size;

  double x(double t) const { return (t - t0) / (t1 - t0) * (size.width - 1); }
  double y(double v) const { return (y_hi - v) / (y_hi - y_lo) * (size.height - 1); }
};

struct SeriesPathParams {
  int max_points =
      4000;  // samples used, evenly thinned beyond; a thinned-out NaN still breaks the line
  bool dashed = false;
  double dash_on_px = 7.0;   // drawn length of a dash
  double dash_off_px = 5.0;  // the gap after it
  int shift = 2;  // fixed-point bits of the output (cv::polylines' shift): sub-pixel lines
};

// Replaces `runs` with the visible polylines of the series (t_s and value of the same size), in
// fixed point with params.shift fractional bits, in the area's coordinates. An isolated sample
// between gaps becomes a run of two equal points (a dot).
void series_path(std::span<const double> t_s, std::span<const double> value, const AxisMap& map,
                 const SeriesPathParams& params, std::vector<std::vector<cv::Point>>& runs);

}  // namespace cubexr::plot

#include "core/plot/time_series_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/plot/nice_ticks.hpp"
#include "core/plot/series_path.hpp"
#include "core/plot/text.hpp"

namespace cubexr::plot {

namespace {

const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kGridColour(232, 232, 232);
const cv::Scalar kFrameColour(110, 110, 110);
const cv::Scalar kLabelColour(40, 40, 40);
const cv::Scalar kNoDataColour(150, 150, 150);
constexpr double kHeaderScale = 0.6;
constexpr double kTitleScale = 0.5;
constexpr double kLabelScale = 0.42;
constexpr int kShift = 2;               // sub-pixel bits of the series' polylines
constexpr int kMinYTickSpacingPx = 30;  // three label heights: the column stays airy
constexpr int kMinXTickSpacingPx = 90;
constexpr int kLabelGapPx = 14;  // at least this much white between two time labels
constexpr int kSwatchPx = 22;
constexpr int kSwatchGapPx = 5;

struct Range {
  double lo = 0.0, hi = 1.0;
};

struct Ticks {
  double step = 1.0;
  std::vector<double> values;
};

std::string panel_name(std::size_t index, const Panel& panel) {
  return "panel " + std::to_string(index) + " \"" + panel.title + "\"";
}

void validate(const std::vector<Panel>& panels, const TimeSeriesPlotParams& params) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("render_time_series: " + what);
  };
  if (panels.empty()) fail("no panel to draw");
  if (params.width_px < 300) fail("width_px " + std::to_string(params.width_px) + " is below 300");
  if (params.panel_height_px < 80) {
    fail("panel_height_px " + std::to_string(params.panel_height_px) + " is below 80");
  }
  if (params.max_points_per_series < 2) fail("max_points_per_series is below 2");
  if (params.line_thickness_px < 1 || params.line_thickness_px > 10)
    fail("line_thickness_px is not in 1..10");
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    if (panel.y_range &&
        !(panel.y_range->first < panel.y_range->second && std::isfinite(panel.y_range->first) &&
          std::isfinite(panel.y_range->second))) {
      fail(panel_name(p, panel) + ": y_range needs finite lo < hi");
    }
    for (const Series& s : panel.series) {
      if (s.t_s.size() != s.value.size()) {
        fail(panel_name(p, panel) + " series \"" + s.label + "\": t_s has " +
             std::to_string(s.t_s.size()) + " values but value has " +
             std::to_string(s.value.size()));
      }
    }
  }
}

Range time_range(const std::vector<Panel>& panels) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Panel& panel : panels) {
    for (const Series& s : panel.series) {
      // Ascending: the ends suffice, but a NaN time at an end must not hide the rest.
      for (const double t : s.t_s) {
        if (!std::isfinite(t)) continue;
        lo = std::min(lo, t);
        hi = std::max(hi, t);
      }
    }
  }
  if (!(hi >= lo)) return {0.0, 1.0};
  if (hi == lo) return {lo - 0.5, hi + 0.5};  // one instant: a second around it
  return {lo, hi};
}

// The panel's limits; `has_data` tells whether any value is finite.
Range value_range(const Panel& panel, bool& has_data) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Series& s : panel.series) {
    for (const double v : s.value) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  has_data = hi >= lo;
  if (panel.y_range) return {panel.y_range->first, panel.y_range->second};
  if (!has_data) return {-1.0, 1.0};
  if (hi == lo) {  // a constant: 5 % of its size around it (1 around zero)
    const double pad = lo != 0.0 ? 0.05 * std::abs(lo) : 1.0;
    return {lo - pad, hi + pad};
  }
  const double margin = 0.05 * (hi - lo);
  return {lo - margin, hi + margin};
}

Ticks value_ticks(Range range, int height_px) {
  Ticks ticks;
  ticks.step = nice_step(range.hi - range.lo, std::max(2, height_px / kMinYTickSpacingPx));
  ticks.values = tick_values(range.lo, range.hi, ticks.step);
  return ticks;
}

// The time step grows until the widest label fits between two ticks.
Ticks time_ticks(Range range, int width_px) {
  Ticks ticks;
  const double span = range.hi - range.lo;
  ticks.step = nice_step(span, std::max(2, width_px / kMinXTickSpacingPx));
  for (int attempt = 0; attempt < 30; ++attempt) {
    ticks.values = tick_values(range.lo, range.hi, ticks.step);
    int widest = 0;
    for (const double t : ticks.values) {
      widest = std::max(widest, text_size(format_tick(t, ticks.step), kLabelScale).width);
    }
    if (ticks.step / span * (width_px - 1) >= widest + kLabelGapPx) break;
    ticks.step = next_nice_step(ticks.step);
  }
  return ticks;
}

int round_px(double v) {
  return static_cast<int>(std::lround(v));
}

void draw_legend_entry(cv::Mat& image, const Series& s, cv::Point left_middle, int thickness) {
  const cv::Scalar colour = to_bgr(s.colour);
  const int x = left_middle.x, y = left_middle.y;
  if (s.dashed) {
    for (const auto& [from, to] : {std::pair{0, 6}, std::pair{9, 14}, std::pair{17, kSwatchPx}}) {
      cv::line(image, {x + from, y}, {x + to, y}, colour, thickness, cv::LINE_AA);
    }
  } else {
    cv::line(image, {x, y}, {x + kSwatchPx, y}, colour, thickness, cv::LINE_AA);
  }
  draw_text(image, s.label, {x + kSwatchPx + kSwatchGapPx, y}, HAlign::kLeft, VAlign::kMiddle,
            kLabelScale, kLabelColour);
}

int legend_entry_width(const Series& s) {
  return kSwatchPx + kSwatchGapPx + text_size(s.label, kLabelScale).width;
}

// The legend on one line, right-aligned in the title strip. When that line would reach the title,
// a boxed column in the data area's top-right corner instead (over the data, but readable).
void draw_legend(cv::Mat& image, const Panel& panel, const cv::Rect& area, int strip_centre_y,
                 int title_end_x, int thickness) {
  if (panel.series.empty()) return;
  constexpr int kEntryGap = 18, kTitleGap = 30;
  int total = -kEntryGap, widest = 0;
  for (const Series& s : panel.series) {
    total += legend_entry_width(s) + kEntryGap;
    widest = std::max(widest, legend_entry_width(s));
  }
  const int right = area.x + area.width;
  if (right - total >= title_end_x + kTitleGap) {
    int x = right - total;
    for (const Series& s : panel.series) {
      draw_legend_entry(image, s, {x, strip_centre_y}, thickness);
      x += legend_entry_width(s) + kEntryGap;
    }
    return;
  }
  constexpr int kRowPx = 17, kPadding = 6, kInset = 4;
  const int rows = std::min<int>(static_cast<int>(panel.series.size()),
                                 (area.height - 2 * kInset - 2 * kPadding) / kRowPx);
  const cv::Rect box(right - kInset - widest - 2 * kPadding, area.y + kInset, widest + 2 * kPadding,
                     rows * kRowPx + 2 * kPadding - 4);
  cv::rectangle(image, box, kBackground, cv::FILLED);
  cv::rectangle(image, box, kFrameColour);
  for (int i = 0; i < rows; ++i) {
    draw_legend_entry(image, panel.series[i], {box.x + kPadding, box.y + kPadding + 6 + i * kRowPx},
                      thickness);
  }
}

void draw_panel(cv::Mat& image, const Panel& panel, const cv::Rect& area, Range time,
                const Ticks& t_ticks, const TimeSeriesPlotParams& params,
                std::vector<std::vector<cv::Point>>& runs) {
  bool has_data = false;
  const Range y = value_range(panel, has_data);
  const AxisMap map{time.lo, time.hi, y.lo, y.hi, area.size()};
  const Ticks y_ticks = value_ticks(y, area.height);

  // Grid first, so the data draw over it.
  for (const double t : t_ticks.values) {
    const int x = area.x + round_px(map.x(t));
    cv::line(image, {x, area.y}, {x, area.y + area.height - 1}, kGridColour);
    cv::line(image, {x, area.y + area.height}, {x, area.y + area.height + 3}, kFrameColour);
  }
  for (const double v : y_ticks.values) {
    const int row = area.y + round_px(map.y(v));
    cv::line(image, {area.x, row}, {area.x + area.width - 1, row}, kGridColour);
    cv::line(image, {area.x - 4, row}, {area.x - 1, row}, kFrameColour);
    draw_text(image, format_tick(v, y_ticks.step), {area.x - 7, row}, HAlign::kRight,
              VAlign::kMiddle, kLabelScale, kLabelColour);
  }

  cv::Mat roi = image(area);  // the data stay inside their area
  SeriesPathParams path_params;
  path_params.max_points = params.max_points_per_series;
  path_params.shift = kShift;
  for (const Series& s : panel.series) {
    path_params.dashed = s.dashed;
    series_path(s.t_s, s.value, map, path_params, runs);
    if (!runs.empty())
      cv::polylines(roi, runs, false, to_bgr(s.colour), params.line_thickness_px, cv::LINE_AA,
                    kShift);
  }
  if (!has_data) {
    draw_text(image, "no data", {area.x + area.width / 2, area.y + area.height / 2},
              HAlign::kCentre, VAlign::kMiddle, kTitleScale, kNoDataColour);
  }
  cv::rectangle(image, area, kFrameColour);

  if (!panel.unit.empty()) {
    draw_text_vertical(image, panel.unit, {14, area.y + area.height / 2}, kLabelScale,
                       kLabelColour);
  }
  const int strip_centre = area.y - kPanelTopPx / 2 - 1;
  draw_text(image, panel.title, {area.x, strip_centre}, HAlign::kLeft, VAlign::kMiddle, kTitleScale,
            kLabelColour);
  const int title_end =
      panel.title.empty() ? area.x : area.x + text_size(panel.title, kTitleScale).width;
  // The swatch at least 2 px, so its colour reads even next to text.
  draw_legend(image, panel, area, strip_centre, title_end, std::max(2, params.line_thickness_px));
}

}  // namespace

int image_height_px(std::size_t panel_count, const TimeSeriesPlotParams& params) {
  const int header = params.title.empty() ? 0 : kHeaderHeightPx;
  return header + static_cast<int>(panel_count) * params.panel_height_px + kTimeAxisHeightPx;
}

cv::Rect plot_area(std::size_t panel_index, const TimeSeriesPlotParams& params) {
  const int header = params.title.empty() ? 0 : kHeaderHeightPx;
  const int top = header + static_cast<int>(panel_index) * params.panel_height_px;
  return cv::Rect(kPlotLeftPx, top + kPanelTopPx, params.width_px - kPlotLeftPx - kPlotRightPx,
                  params.panel_height_px - kPanelTopPx - kPanelBottomPx);
}

cv::Mat render_time_series(const std::vector<Panel>& panels, const TimeSeriesPlotParams& params) {
  validate(panels, params);
  cv::Mat image(image_height_px(panels.size(), params), params.width_px, CV_8UC3, kBackground);
  if (!params.title.empty()) {
    draw_text(image, params.title, {10, kHeaderHeightPx / 2}, HAlign::kLeft, VAlign::kMiddle,
              kHeaderScale, kLabelColour);
  }
  const Range time = time_range(panels);
  const cv::Rect first_area = plot_area(0, params);
  const Ticks t_ticks = time_ticks(time, first_area.width);
  std::vector<std::vector<cv::Point>> runs;  // reused by all series
  for (std::size_t p = 0; p < panels.size(); ++p) {
    draw_panel(image, panels[p], plot_area(p, params), time, t_ticks, params, runs);
  }

  // The shared time axis under the last panel.
  const cv::Rect last_area = plot_area(panels.size() - 1, params);
  const int axis_top = last_area.y + last_area.height + kPanelBottomPx;
  for (const double t : t_ticks.values) {
    const std::string label = format_tick(t, t_ticks.step);
    const int width = text_size(label, kLabelScale).width;
    const double column =
        first_area.x + (t - time.lo) / (time.hi - time.lo) * (first_area.width - 1);
    // Centred on the tick, but kept inside the image at both ends.
    const int x = std::clamp(round_px(column) - width / 2, 2, params.width_px - width - 2);
    draw_text(image, label, {x, axis_top + 4}, HAlign::kLeft, VAlign::kTop, kLabelScale,
              kLabelColour);
  }
  draw_text(image, params.time_label, {first_area.x + first_area.width / 2, axis_top + 32},
            HAlign::kCentre, VAlign::kMiddle, kLabelScale, kLabelColour);
  return image;
}

void plot_time_series(const std::string& png_path, const std::vector<Panel>& panels,
                      const TimeSeriesPlotParams& params) {
  write_png(png_path, render_time_series(panels, params));
}

}  // namespace cubexr::plot

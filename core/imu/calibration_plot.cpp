#include "core/imu/calibration_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/plot/png_writer.hpp"
#include "core/plot/text.hpp"

namespace cubexr::imu {

namespace {

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrey(200, 200, 200);
const cv::Scalar kRaw(40, 40, 220);         // BGR: red
const cv::Scalar kCalibrated(40, 160, 40);  // green
const cv::Scalar kAxisColours[3] = {cv::Scalar(40, 40, 220), cv::Scalar(40, 160, 40),
                                    cv::Scalar(200, 90, 20)};

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

// The plot library's: PNG writing with the path in its errors, and anti-aliased Hershey text.
using plot::draw_text;
using plot::write_png;

// Renders with `render`, naming `png_path` in its errors as the PNG writers always did.
template <typename Render>
cv::Mat with_path(const std::string& png_path, Render render) {
  try {
    return render();
  } catch (const std::runtime_error& error) {
    throw std::runtime_error(png_path + ": " + error.what());
  }
}

}  // namespace

cv::Mat render_mag_calibration(const std::vector<Eigen::Vector3d>& raw_uT,
                               const MagCalibration& calibration, const MagPlotParams& params) {
  if (raw_uT.empty()) throw std::runtime_error("no magnetometer samples to plot");
  const int panel = std::max(params.panel_px, 200);
  const int header = 60;
  cv::Mat image(panel + header, 3 * panel, CV_8UC3, kWhite);

  std::vector<Eigen::Vector3d> calibrated;
  calibrated.reserve(raw_uT.size());
  double range = 1.0;
  for (const Eigen::Vector3d& raw : raw_uT) {
    calibrated.push_back(calibration.apply(raw));
    range = std::max({range, raw.cwiseAbs().maxCoeff(), calibrated.back().cwiseAbs().maxCoeff()});
  }
  range *= 1.1;
  const std::size_t stride = std::max<std::size_t>(
      1, raw_uT.size() / static_cast<std::size_t>(std::max(params.max_points, 1)));

  const int planes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const char* names = "xyz";
  const int margin = 36;
  const double px_per_uT = (panel - 2 * margin) / (2.0 * range);
  for (int p = 0; p < 3; ++p) {
    const cv::Point centre(p * panel + panel / 2, header + panel / 2);
    auto to_px = [&](double u, double v) {
      return cv::Point(centre.x + static_cast<int>(std::lround(u * px_per_uT)),
                       centre.y - static_cast<int>(std::lround(v * px_per_uT)));
    };
    // Axes through the origin with ticks at +-range/2 (rounded to 10 uT).
    const double tick = std::max(10.0, 10.0 * std::round(range / 2.0 / 10.0));
    cv::line(image, to_px(-range, 0), to_px(range, 0), kBlack, 1, cv::LINE_AA);
    cv::line(image, to_px(0, -range), to_px(0, range), kBlack, 1, cv::LINE_AA);
    for (const double t : {-tick, tick}) {
      cv::line(image, to_px(t, 0) + cv::Point(0, -4), to_px(t, 0) + cv::Point(0, 4), kBlack);
      cv::line(image, to_px(0, t) + cv::Point(-4, 0), to_px(0, t) + cv::Point(4, 0), kBlack);
      draw_text(image, format("%.0f", t), to_px(t, 0) + cv::Point(-12, 18), 0.4);
      draw_text(image, format("%.0f", t), to_px(0, t) + cv::Point(6, 4), 0.4);
    }
    const int a = planes[p][0];
    const int b = planes[p][1];
    draw_text(image, std::string(1, names[a]) + " [uT]", to_px(range, 0) + cv::Point(-60, -8),
              0.45);
    draw_text(image, std::string(1, names[b]) + " [uT]", to_px(0, range) + cv::Point(6, 14), 0.45);
    draw_text(image, std::string("plane ") + names[a] + "-" + names[b],
              cv::Point(p * panel + 10, header + 18), 0.5);
    // The ideal result: a circle of the field norm about the origin.
    cv::circle(image, centre, static_cast<int>(std::lround(calibration.field_norm_uT * px_per_uT)),
               kGrey, 1, cv::LINE_AA);
    for (std::size_t i = 0; i < raw_uT.size(); i += stride) {
      cv::circle(image, to_px(raw_uT[i](a), raw_uT[i](b)), 1, kRaw, cv::FILLED);
      cv::circle(image, to_px(calibrated[i](a), calibrated[i](b)), 1, kCalibrated, cv::FILLED);
    }
    if (p > 0) {
      cv::line(image, cv::Point(p * panel, header), cv::Point(p * panel, header + panel), kGrey);
    }
  }
  // Title and legend.
  draw_text(image, params.title, cv::Point(10, 22), 0.6);
  const FieldNormStats before = field_norm_stats(raw_uT);
  cv::circle(image, cv::Point(20, 44), 4, kRaw, cv::FILLED);
  draw_text(image, "raw (|m| std " + format("%.2f", before.std_uT) + " uT)", cv::Point(30, 49));
  cv::circle(image, cv::Point(330, 44), 4, kCalibrated, cv::FILLED);
  draw_text(image,
            std::string("calibrated, ") + to_string(calibration.method) + " (|m| " +
                format("%.1f", calibration.field_norm_uT) + " uT, std " +
                format("%.2f", calibration.residual_uT) + " uT, coverage " +
                format("%.0f", 100.0 * calibration.coverage) + " %)",
            cv::Point(340, 49));
  return image;
}

void plot_mag_calibration(const std::string& png_path, const std::vector<Eigen::Vector3d>& raw_uT,
                          const MagCalibration& calibration, const MagPlotParams& params) {
  write_png(png_path, with_path(png_path, [&] {
              return render_mag_calibration(raw_uT, calibration, params);
            }));
}

cv::Mat render_allan_deviation(const std::vector<AllanDeviation>& axes,
                               const AllanPlotParams& params) {
  double tau_lo = INFINITY, tau_hi = 0.0, dev_lo = INFINITY, dev_hi = 0.0;
  for (const AllanDeviation& a : axes) {
    for (std::size_t i = 0; i < a.tau_s.size(); ++i) {
      const double d = a.adev[i] * params.display_scale;
      if (!(d > 0.0) || !(a.tau_s[i] > 0.0)) continue;
      tau_lo = std::min(tau_lo, a.tau_s[i]);
      tau_hi = std::max(tau_hi, a.tau_s[i]);
      dev_lo = std::min(dev_lo, d);
      dev_hi = std::max(dev_hi, d);
    }
  }
  if (!(tau_hi > 0.0)) throw std::runtime_error("no Allan deviation to plot");
  // Whole decades around the data.
  const double x0 = std::floor(std::log10(tau_lo)),
               x1 = std::max(std::ceil(std::log10(tau_hi)), x0 + 1);
  const double y0 = std::floor(std::log10(dev_lo)),
               y1 = std::max(std::ceil(std::log10(dev_hi)), y0 + 1);
  const int w = std::max(params.width_px, 400), h = std::max(params.height_px, 300);
  const int left = 80, right = 20, top = 100, bottom = 50;
  cv::Mat image(h, w, CV_8UC3, kWhite);
  auto to_px = [&](double tau, double dev) {
    const double u = (std::log10(tau) - x0) / (x1 - x0);
    const double v = (std::log10(dev) - y0) / (y1 - y0);
    return cv::Point(left + static_cast<int>(std::lround(u * (w - left - right))),
                     h - bottom - static_cast<int>(std::lround(v * (h - top - bottom))));
  };
  for (double e = x0; e <= x1 + 1e-9; e += 1.0) {
    const double tau = std::pow(10.0, e);
    cv::line(image, to_px(tau, std::pow(10.0, y0)), to_px(tau, std::pow(10.0, y1)), kGrey);
    draw_text(image, format("%g", tau), to_px(tau, std::pow(10.0, y0)) + cv::Point(-12, 18), 0.4);
  }
  for (double e = y0; e <= y1 + 1e-9; e += 1.0) {
    const double dev = std::pow(10.0, e);
    cv::line(image, to_px(std::pow(10.0, x0), dev), to_px(std::pow(10.0, x1), dev), kGrey);
    draw_text(image, format("%.0e", dev), to_px(std::pow(10.0, x0), dev) + cv::Point(-62, 4), 0.4);
  }
  cv::rectangle(image, to_px(std::pow(10.0, x0), std::pow(10.0, y1)),
                to_px(std::pow(10.0, x1), std::pow(10.0, y0)), kBlack);
  draw_text(image, "tau [s]", cv::Point(w / 2 - 20, h - 12), 0.5);
  draw_text(image, "adev [" + params.unit + "]", cv::Point(8, top - 16), 0.5);
  draw_text(image, params.title, cv::Point(left, 22), 0.6);

  const char* names = "xyz";
  for (std::size_t k = 0; k < axes.size() && k < 3; ++k) {
    const AllanDeviation& a = axes[k];
    const cv::Scalar& colour = kAxisColours[k];
    for (std::size_t i = 1; i < a.tau_s.size(); ++i) {
      if (!(a.adev[i - 1] > 0.0) || !(a.adev[i] > 0.0)) continue;
      cv::line(image, to_px(a.tau_s[i - 1], a.adev[i - 1] * params.display_scale),
               to_px(a.tau_s[i], a.adev[i] * params.display_scale), colour, 2, cv::LINE_AA);
    }
    // ARW: the slope -1/2 line N / sqrt(tau), dashed, and its value at tau = 1 s.
    const double arw = a.angle_random_walk * params.display_scale;
    if (arw > 0.0) {
      const int dashes = 24;
      for (int d = 0; d < dashes; d += 2) {
        const double e0 = x0 + (x1 - x0) * d / dashes, e1 = x0 + (x1 - x0) * (d + 1) / dashes;
        const double t0 = std::pow(10.0, e0), t1 = std::pow(10.0, e1);
        const double d_hi = std::pow(10.0, y1), d_lo = std::pow(10.0, y0);
        if (arw / std::sqrt(t0) > d_hi || arw / std::sqrt(t1) < d_lo) continue;  // outside
        cv::line(image, to_px(t0, arw / std::sqrt(t0)), to_px(t1, arw / std::sqrt(t1)), colour, 1,
                 cv::LINE_AA);
      }
      if (x0 <= 0.0 && x1 >= 0.0)
        cv::drawMarker(image, to_px(1.0, arw), colour, cv::MARKER_SQUARE, 10, 2);
    }
    // Bias instability: the minimum, marked; B = min / 0.664.
    const double bi = a.bias_instability * params.display_scale;
    if (bi > 0.0 && a.bias_instability_tau_s > 0.0) {
      cv::drawMarker(image, to_px(a.bias_instability_tau_s, bi * 0.664), colour,
                     cv::MARKER_TRIANGLE_UP, 12, 2);
    }
    draw_text(image,
              std::string(1, names[k]) + ": ARW (square, tau=1 s) " + format("%.3g", arw) + " " +
                  params.unit + "/rtHz, bias instability (triangle) " + format("%.3g", bi) + " " +
                  params.unit + " at tau " + format("%.3g", a.bias_instability_tau_s) + " s",
              cv::Point(left, 40 + 14 * static_cast<int>(k)), 0.4, colour);
  }
  return image;
}

void plot_allan_deviation(const std::string& png_path, const std::vector<AllanDeviation>& axes,
                          const AllanPlotParams& params) {
  write_png(png_path, with_path(png_path, [&] { return render_allan_deviation(axes, params); }));
}

}  // namespace cubexr::imu

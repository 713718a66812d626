#include "core/plot/series_path.hpp"

#include <algorithm>
#include <cmath>

namespace cubexr::plot {

namespace {

bool finite(const cv::Point2d& p) {
  return std::isfinite(p.x) && std::isfinite(p.y);
}

// Liang-Barsky clipping of the segment a-b to a rectangle; false when nothing of it is inside.
// `a_moved`: the start was outside (the visible part starts on the border).
struct Clipper {
  double x_min, x_max, y_min, y_max;

  bool inside(const cv::Point2d& p) const {
    return p.x >= x_min && p.x <= x_max && p.y >= y_min && p.y <= y_max;
  }

  bool clip(cv::Point2d& a, cv::Point2d& b, bool& a_moved) const {
    const cv::Point2d d = b - a;
    const double p[4] = {-d.x, d.x, -d.y, d.y};
    const double q[4] = {a.x - x_min, x_max - a.x, a.y - y_min, y_max - a.y};
    double t0 = 0.0, t1 = 1.0;
    for (int k = 0; k < 4; ++k) {
      if (p[k] == 0.0) {
        if (q[k] < 0.0) return false;  // parallel to this border and outside it
        continue;
      }
      const double r = q[k] / p[k];
      if (p[k] < 0.0)
        t0 = std::max(t0, r);
      else
        t1 = std::min(t1, r);
    }
    if (t0 > t1) return false;
    a_moved = t0 > 0.0;
    const cv::Point2d start = a;
    if (t0 > 0.0) a = start + t0 * d;
    if (t1 < 1.0) b = start + t1 * d;
    return true;
  }
};

// Collects polylines, cutting them into dashes when asked. The dash pattern restarts with each run
// (after a gap the line starts with a dash, as a pen would).
class RunBuilder {
 public:
  RunBuilder(const SeriesPathParams& params, std::vector<std::vector<cv::Point>>& runs)
      : params_(params), runs_(runs), scale_(static_cast<double>(1 << params.shift)) {}

  bool active() const { return active_; }

  void begin(const cv::Point2d& p) {
    end();
    active_ = true;
    drawn_any_length_ = false;
    on_ = true;
    remaining_ = params_.dash_on_px;
    last_ = p;
    piece_.push_back(to_fixed(p));
  }

  void extend(const cv::Point2d& q) {
    if (!params_.dashed) {
      piece_.push_back(to_fixed(q));
      last_ = q;
      drawn_any_length_ = true;
      return;
    }
    double left = cv::norm(q - last_);
    if (left <= 0.0) return;
    drawn_any_length_ = true;
    const cv::Point2d direction = (q - last_) / left;
    while (left > remaining_) {
      last_ += remaining_ * direction;
      left -= remaining_;
      piece_.push_back(to_fixed(last_));  // the end of a dash, or the start of the next one
      if (on_) flush();
      on_ = !on_;
      remaining_ = on_ ? params_.dash_on_px : params_.dash_off_px;
    }
    remaining_ -= left;
    last_ = q;
    if (on_) piece_.push_back(to_fixed(q));
  }

  void end() {
    if (!active_) return;
    if (on_) flush();
    piece_.clear();
    active_ = false;
  }

 private:
  cv::Point to_fixed(const cv::Point2d& p) const {
    return cv::Point(static_cast<int>(std::lround(p.x * scale_)),
                     static_cast<int>(std::lround(p.y * scale_)));
  }

  void flush() {
    if (piece_.size() == 1) {
      // A lone sample (between gaps) is a dot; the point a dash would start at a run's end is not.
      if (!drawn_any_length_) runs_.push_back({piece_[0], piece_[0]});
    } else if (piece_.size() > 1) {
      runs_.push_back(piece_);
    }
    piece_.clear();
  }

  const SeriesPathParams& params_;
  std::vector<std::vector<cv::Point>>& runs_;
  const double scale_;
  std::vector<cv::Point> piece_;
  cv::Point2d last_;
  bool active_ = false;
  bool drawn_any_length_ = false;
  bool on_ = true;
  double remaining_ = 0.0;
};

}  // namespace

void series_path(std::span<const double> t_s, std::span<const double> value, const AxisMap& map,
                 const SeriesPathParams& params, std::vector<std::vector<cv::Point>>& runs) {
  runs.clear();
  const std::size_t n = std::min(t_s.size(), value.size());
  const std::size_t budget = static_cast<std::size_t>(std::max(params.max_points, 2));
  const std::size_t stride = n > budget ? (n + budget - 1) / budget : 1;
  // A little beyond the area, so a thick line on the border is drawn whole (the caller draws into
  // the area's ROI, which crops it).
  const Clipper clipper{-2.0, map.size.width + 1.0, -2.0, map.size.height + 1.0};
  RunBuilder builder(params, runs);
  bool has_previous = false;
  cv::Point2d previous;
  for (std::size_t i = 0; i < n; i += stride) {
    bool gap = false;
    for (std::size_t j = i; j < std::min(i + stride, n) && !gap; ++j) {
      gap = !std::isfinite(value[j]) || !std::isfinite(t_s[j]);
    }
    const cv::Point2d p(map.x(t_s[i]), map.y(value[i]));
    if (gap || !finite(p)) {
      builder.end();
      has_previous = false;
      continue;
    }
    if (!has_previous) {
      if (clipper.inside(p)) builder.begin(p);
    } else {
      cv::Point2d a = previous, b = p;
      bool a_moved = false;
      if (clipper.clip(a, b, a_moved)) {
        if (a_moved || !builder.active()) builder.begin(a);
        builder.extend(b);
      } else {
        builder.end();
      }
    }
    previous = p;
    has_previous = true;
  }
  builder.end();
}

}  // namespace cubexr::plot

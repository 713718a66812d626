// The studio's plot memory: rows of K values over time, the oldest dropped once they are more
// than a window older than the newest, and turned into plot series on demand.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <string>

#include "core/plot/time_series_plot.hpp"

namespace cubexr::tools::studio {

template <std::size_t K>
class RollingHistory {
 public:
  using Values = std::array<double, K>;
  explicit RollingHistory(double window_s = 10.0) : window_s_(window_s) {}

  // Rows in time order; an older row than the newest is dropped (a reordered input).
  void add(double t_s, const Values& values) {
    if (!rows_.empty() && t_s < rows_.back().t_s) return;
    rows_.push_back({t_s, values});
    while (!rows_.empty() && rows_.front().t_s < t_s - window_s_) rows_.pop_front();
  }
  // A gap in every value (the lines break).
  void add_gap(double t_s) {
    Values nan;
    nan.fill(std::numeric_limits<double>::quiet_NaN());
    add(t_s, nan);
  }
  void clear() { rows_.clear(); }
  bool empty() const { return rows_.empty(); }
  std::size_t size() const { return rows_.size(); }
  const Values& latest() const { return rows_.back().values; }
  double latest_t_s() const { return rows_.empty() ? 0.0 : rows_.back().t_s; }

  // The mean of value k's finite values (NaN when none).
  double mean(std::size_t k) const {
    double sum = 0.0;
    std::size_t n = 0;
    for (const Row& r : rows_) {
      if (std::isfinite(r.values[k])) {
        sum += r.values[k];
        ++n;
      }
    }
    return n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
  }

  // Value k of every row minus `offset` as a plot series, time relative to `t0_s`.
  plot::Series series(std::size_t k, std::string label, plot::Rgb colour, double t0_s,
                      bool dashed = false, double offset = 0.0) const {
    plot::Series s;
    s.label = std::move(label);
    s.colour = colour;
    s.dashed = dashed;
    s.t_s.reserve(rows_.size());
    s.value.reserve(rows_.size());
    for (const Row& r : rows_) {
      s.t_s.push_back(r.t_s - t0_s);
      s.value.push_back(r.values[k] - offset);
    }
    return s;
  }

 private:
  struct Row {
    double t_s;
    Values values;
  };
  double window_s_;
  std::deque<Row> rows_;
};

}  // namespace cubexr::tools::studio

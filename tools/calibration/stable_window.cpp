#include "tools/calibration/stable_window.hpp"

#include <algorithm>

namespace cubexr::tools::calibration {

void StableWindow::add(int64_t t_ns, double volts) {
  samples_.emplace_back(t_ns, volts);
  const auto span_ns = static_cast<int64_t>(seconds_ * 1e9);
  // Keep one sample at or before t - span so the window covers the whole span.
  while (samples_.size() > 2 && samples_[1].first <= t_ns - span_ns) samples_.pop_front();
}

bool StableWindow::full() const {
  return samples_.size() >= 2 &&
         samples_.back().first - samples_.front().first >= static_cast<int64_t>(seconds_ * 1e9);
}

double StableWindow::mean() const {
  double sum = 0;
  for (const auto& s : samples_) sum += s.second;
  return samples_.empty() ? 0.0 : sum / static_cast<double>(samples_.size());
}

double StableWindow::tolerance(double level_v) {
  return std::max(0.02, 0.02 * level_v);
}

bool StableWindow::stable() const {
  if (!full()) return false;
  double lo = samples_.front().second, hi = lo;
  for (const auto& s : samples_) {
    lo = std::min(lo, s.second);
    hi = std::max(hi, s.second);
  }
  return hi - lo <= tolerance(mean());
}

double StableWindow::stable_fraction() const {
  if (stable()) return 1.0;
  if (samples_.empty()) return 0.0;
  // Back from the newest while the run stays within the tolerance of its running mean.
  double lo = samples_.back().second, hi = lo, sum = 0.0;
  std::size_t count = 0;
  int64_t oldest_ns = samples_.back().first;
  for (auto it = samples_.rbegin(); it != samples_.rend(); ++it) {
    const double next_lo = std::min(lo, it->second), next_hi = std::max(hi, it->second);
    if (next_hi - next_lo > tolerance((sum + it->second) / static_cast<double>(count + 1))) break;
    lo = next_lo;
    hi = next_hi;
    sum += it->second;
    ++count;
    oldest_ns = it->first;
  }
  const double span_s = 1e-9 * static_cast<double>(samples_.back().first - oldest_ns);
  return std::clamp(span_s / seconds_, 0.0, 1.0);
}

}  // namespace cubexr::tools::calibration

#include "core/plot/nice_ticks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cubexr::plot {

namespace {

// Tolerance, in steps, for values that land on a multiple up to rounding.
constexpr double kEps = 1e-9;
constexpr int kMaxTicks = 1000;

}  // namespace

double nice_step(double span, int max_intervals) {
  if (!(span > 0.0) || !std::isfinite(span)) return 1.0;
  const double raw = span / std::max(max_intervals, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * magnitude >= raw * (1.0 - kEps)) return m * magnitude;
  }
  return 10.0 * magnitude;
}

double next_nice_step(double step) {
  if (!(step > 0.0) || !std::isfinite(step)) return 1.0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(step) + kEps));
  const double mantissa = std::round(step / magnitude);
  if (mantissa < 1.5) return 2.0 * magnitude;
  if (mantissa < 3.5) return 5.0 * magnitude;
  return 10.0 * magnitude;
}

std::vector<double> tick_values(double lo, double hi, double step) {
  std::vector<double> values;
  if (!(step > 0.0) || !std::isfinite(lo) || !std::isfinite(hi) || hi < lo) return values;
  const double first = std::ceil(lo / step - kEps);
  const double last = std::floor(hi / step + kEps);
  for (double k = first; k <= last && values.size() < kMaxTicks; k += 1.0) {
    const double v = k * step;
    values.push_back(std::abs(v) < step * kEps ? 0.0 : v);
  }
  return values;
}

std::string format_tick(double value, double step) {
  char text[32];
  const int decimals =
      step > 0.0 ? std::max(0, -static_cast<int>(std::floor(std::log10(step) + kEps))) : 0;
  if (std::abs(value) >= 1e6 || decimals > 6) {
    // As many significant digits as tell this tick from its neighbours (1000500 at step 500:
    // "1.0005e+06", not "1e+06").
    const double magnitude = std::floor(std::log10(std::max(std::abs(value), step)));
    const int digits =
        std::clamp(static_cast<int>(magnitude - std::floor(std::log10(step) + kEps)) + 1, 1, 15);
    std::snprintf(text, sizeof text, "%.*g", digits, value);
  } else {
    std::snprintf(text, sizeof text, "%.*f", decimals, value);
  }
  return text;
}

}  // namespace cubexr::plot

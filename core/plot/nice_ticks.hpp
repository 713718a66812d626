// Axis ticks at "nice" values: multiples of a step of 1, 2 or 5 times a power of ten, which people
// read and interpolate between without effort (0, 0.2, 0.4 rather than 0, 0.23, 0.46).
#pragma once

#include <string>
#include <vector>

namespace cubexr::plot {

// The smallest nice step that cuts `span` into at most `max_intervals` intervals (>= 1). A span
// that is not positive and finite gets 1.
double nice_step(double span, int max_intervals);

// The nice step after `step` (1 -> 2 -> 5 -> 10 times the power of ten).
double next_nice_step(double step);

// The multiples of `step` within [lo, hi] (a tolerance of 1e-9 steps at both ends), ascending;
// at most 1000 of them. -0 is written as 0.
std::vector<double> tick_values(double lo, double hi, double step);

// A tick label with just the decimals the step needs (0.25 at step 0.05: "0.25"; 120 at step 10:
// "120"); the exponent form ("2.5e+06") from 1e6 on and for steps below 1e-6.
std::string format_tick(double value, double step);

}  // namespace cubexr::plot

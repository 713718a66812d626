#include "tools/calibration/force_calibration_run.hpp"

#include <cmath>
#include <stdexcept>

#include "tools/calibration/force_calibration_plot.hpp"
#include "tools/calibration/text_format.hpp"

namespace cubexr::tools::calibration {

namespace {

const ForceCalibrationRun::Params& checked(const ForceCalibrationRun::Params& params) {
  for (const int c : params.channels) {
    if (c < 0 || c > 2)
      throw std::invalid_argument(formatted("force channel %d: expected 0, 1 or 2", c));
  }
  for (const double w : params.weights_n) {
    if (!(w >= 0.0 && std::isfinite(w))) {
      throw std::invalid_argument(formatted("expected loads >= 0 N, got %g", w));
    }
  }
  if (!(params.stable_s > 0.0) || !(params.weight_timeout_s > 0.0)) {
    throw std::invalid_argument("stable_s and weight_timeout_s must be positive");
  }
  return params;
}

// The figures of one channel's fit and of each of its readings through it.
void fit_lines(int channel, const force::FsrFit& fit, const force::FsrDivider& divider,
               const std::vector<ForceCalibrationRun::Reading>& readings,
               std::vector<std::string>& lines) {
  lines.push_back(formatted(
      "channel %d: k = %.1f Ohm (R at 1 N), n = %.4f, zero above %.0f Ohm, residual %.4f (rms ln "
      "R, %zu readings, %zu loads)",
      channel, fit.params.k_ohm, fit.params.exponent, fit.params.zero_ohm, fit.residual, fit.points,
      fit.forces));
  const force::FsrCalibration model(fit.params);
  for (const ForceCalibrationRun::Reading& r : readings) {
    if (r.channel != channel) continue;
    const double resistance = divider.resistance_ohm(r.volts);
    const double f = model.force_n(resistance);
    std::string line =
        formatted("  load %7.3f N: %.4f V, ", r.force_n, r.volts) +
        (std::isinf(resistance) ? std::string("open") : formatted("%.0f Ohm", resistance)) +
        formatted(" -> %7.3f N", f);
    if (r.force_n > 0) line += formatted(" (%+.1f %%)", 100.0 * (f - r.force_n) / r.force_n);
    lines.push_back(line);
  }
}

}  // namespace

ForceCalibrationRun::ForceCalibrationRun(const Params& params)
    : params_(checked(params)), divider_(params.divider), window_(params.stable_s) {
  for (const int channel : params_.channels) {
    for (const double weight : params_.weights_n) {
      steps_.push_back(
          Step{channel, weight, formatted("place %g N on channel %d", weight, channel)});
    }
  }
  progress_.steps = steps_.size();
  // Room for the longest advice, so that add() does not grow it.
  progress_.advice.reserve(128);
  describe_step();
}

const ForceCalibrationRun::Step* ForceCalibrationRun::current_step() const {
  return step_ < steps_.size() ? &steps_[step_] : nullptr;
}

void ForceCalibrationRun::confirm() {
  // Readings from before the weight was placed do not count.
  window_.clear();
  confirmed_ = true;
  step_started_ = false;
  describe_step();
}

void ForceCalibrationRun::describe_step() {
  progress_.step = step_;
  progress_.fraction = 0.0;
  progress_.done = step_ >= steps_.size();
  if (progress_.done) {
    progress_.advice.assign("all weights recorded");
  } else if (params_.wait_for_confirm && !confirmed_) {
    format_into(progress_.advice, "%s, then confirm", steps_[step_].prompt.c_str());
  } else {
    format_into(progress_.advice, "%s; waiting for a stable reading", steps_[step_].prompt.c_str());
  }
}

const Progress& ForceCalibrationRun::add(const protocol::ForceSample& sample) {
  progress_.event.clear();
  if (!started_) {
    started_ = true;
    first_ns_ = sample.host_time_ns;
  }
  progress_.elapsed_s = 1e-9 * static_cast<double>(sample.host_time_ns - first_ns_);
  const Step* step = current_step();
  if (step == nullptr || progress_.time_up) return progress_;
  if (params_.wait_for_confirm && !confirmed_) return progress_;
  if (sample.channel != step->channel || !std::isfinite(sample.volts)) return progress_;
  if (!step_started_) {
    step_started_ = true;
    step_start_ns_ = sample.host_time_ns;
  }
  if (1e-9 * static_cast<double>(sample.host_time_ns - step_start_ns_) > params_.weight_timeout_s) {
    failure_ = formatted("channel %d, %g N: no stable reading within %g s", step->channel,
                         step->weight_n, params_.weight_timeout_s);
    progress_.time_up = true;
    progress_.advice.assign(failure_);
    return progress_;
  }
  window_.add(sample.host_time_ns, sample.volts);
  progress_.fraction = window_.stable_fraction();
  if (!window_.stable()) {
    format_into(progress_.advice, "%s and hold it still: settling %.1f V", step->prompt.c_str(),
                sample.volts);
    return progress_;
  }
  const double mean = window_.mean();
  // Without confirmation the previous weight's level is still "stable": wait for the change.
  if (!params_.wait_for_confirm && previous_v_ &&
      std::abs(mean - *previous_v_) <= StableWindow::tolerance(std::max(mean, *previous_v_))) {
    progress_.fraction = 0.0;
    format_into(progress_.advice, "%s: the reading has not changed yet", step->prompt.c_str());
    return progress_;
  }
  accept(mean);
  return progress_;
}

void ForceCalibrationRun::accept(double mean_v) {
  const Step& step = steps_[step_];
  readings_.push_back(Reading{step.channel, step.weight_n, mean_v});
  format_into(progress_.event, "  channel %d, %g N: %.4f V", step.channel, step.weight_n, mean_v);
  previous_v_ = mean_v;
  ++step_;
  const Step* next = current_step();
  if (next == nullptr || next->channel != step.channel) {
    previous_v_.reset();  // a new channel starts unloaded
    if (params_.channels.size() > 1) {
      progress_.event += formatted("\nremove the weight from channel %d", step.channel);
    }
  } else if (next->weight_n == step.weight_n) {
    previous_v_.reset();  // the same weight twice in a row is a repeat: its level need not change
  }
  window_.clear();
  confirmed_ = false;
  step_started_ = false;
  describe_step();
}

Result ForceCalibrationRun::finish(force::ForceCalibration& calibration) const {
  Result result;
  if (!failure_.empty()) {
    result.error = failure_;
    return result;
  }
  force::ForceCalibration fitted_calibration = calibration;
  std::vector<ForcePlotChannel> plotted;
  for (const int channel : params_.channels) {
    std::vector<force::FsrCalibrationPoint> points;
    for (const Reading& r : readings_) {
      if (r.channel == channel) points.push_back({r.force_n, divider_.resistance_ohm(r.volts)});
    }
    if (points.empty()) {
      if (params_.skip_missing_channels) continue;
      result.error = formatted("channel %d: no readings", channel);
      return result;
    }
    force::FsrFit fit;
    try {
      fit = force::fit_fsr_calibration(points, params_.fit);
    } catch (const force::FsrFitError& error) {
      result.error = formatted("channel %d: %s", channel, error.what());
      return result;
    }
    fit_lines(channel, fit, divider_, readings_, result.lines);
    fitted_calibration.channels[static_cast<std::size_t>(channel)] =
        force::ForceChannelCalibration{fit.params, fit.residual};
    plotted.push_back(ForcePlotChannel{channel, std::move(points), fit.params});
  }
  if (plotted.empty()) {
    result.error = "no readings of channels 0..2";
    return result;
  }
  calibration = fitted_calibration;
  result.plot = render_force_calibration(plotted);
  result.ok = true;
  return result;
}

}  // namespace cubexr::tools::calibration

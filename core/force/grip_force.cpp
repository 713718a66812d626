#include "core/force/grip_force.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cubexr::force {

namespace {

void check(const GripForce::Params& p) {
  if (!(p.tau_s >= 0.0 && std::isfinite(p.tau_s))) {
    throw std::invalid_argument("GripForce: tau_s must be >= 0");
  }
  if (!(p.full_scale_n > 0.0 && std::isfinite(p.full_scale_n))) {
    throw std::invalid_argument("GripForce: full_scale_n must be > 0");
  }
  if (!(p.release_threshold >= 0.0 && p.release_threshold < p.press_threshold &&
        p.press_threshold < 1.0)) {
    throw std::invalid_argument("GripForce: expected 0 <= release_threshold < press_threshold < 1");
  }
  if (!(p.timeout_s > 0.0 && std::isfinite(p.timeout_s))) {
    throw std::invalid_argument("GripForce: timeout_s must be > 0");
  }
  if (!(p.max_excess_v >= 0.0 && std::isfinite(p.max_excess_v))) {
    throw std::invalid_argument("GripForce: max_excess_v must be >= 0");
  }
}

std::array<FsrCalibration, kForceChannels> make_calibrations(
    const std::array<FsrCalibration::Params, kForceChannels>& params) {
  return {FsrCalibration(params[0]), FsrCalibration(params[1]), FsrCalibration(params[2])};
}

}  // namespace

GripForce::GripForce(const Params& params, const FsrDivider::Params& divider,
                     const std::array<FsrCalibration::Params, kForceChannels>& calibrations)
    : params_(params), divider_(divider), calibrations_(make_calibrations(calibrations)) {
  check(params);
}

GripForce::GripForce(const Params& params)
    : GripForce(params, FsrDivider::Params{},
                {FsrCalibration::Params{}, FsrCalibration::Params{}, FsrCalibration::Params{}}) {}

void GripForce::set_divider(const FsrDivider::Params& divider) {
  divider_ = FsrDivider(divider);
}

void GripForce::set_calibration(int channel, const FsrCalibration::Params& calibration) {
  if (channel < 0 || channel >= kForceChannels) {
    throw std::out_of_range("GripForce: force channel " + std::to_string(channel) + " not in 0..2");
  }
  calibrations_[static_cast<std::size_t>(channel)] = FsrCalibration(calibration);
}

const FsrCalibration& GripForce::calibration(int channel) const {
  if (channel < 0 || channel >= kForceChannels) {
    throw std::out_of_range("GripForce: force channel " + std::to_string(channel) + " not in 0..2");
  }
  return calibrations_[static_cast<std::size_t>(channel)];
}

GripForce::Update GripForce::update(const protocol::ForceSample& sample) {
  if (sample.channel == kForceChannels) {  // the auxiliary analog input: not a force
    ++ignored_;
    return Update::kIgnored;
  }
  const double vcc = divider_.params().vcc_v;
  if (sample.channel > kForceChannels || !(sample.volts >= 0.0) ||
      !(sample.volts <= vcc + params_.max_excess_v)) {
    ++rejected_;
    return Update::kRejected;
  }
  Channel& ch = channels_[sample.channel];
  if (ch.seen && sample.host_time_ns < ch.last_ns) {
    ++rejected_;  // out of order: the low-pass needs non-decreasing time
    return Update::kRejected;
  }
  const double force =
      calibrations_[sample.channel].force_n(divider_.resistance_ohm(std::min(sample.volts, vcc)));
  const bool restart =
      !ch.seen || 1e-9 * static_cast<double>(sample.host_time_ns - ch.last_ns) > params_.timeout_s;
  if (restart || params_.tau_s == 0.0) {
    ch.force_n = force;  // no history worth filtering against
  } else {
    // First order low-pass, exact for a step held over dt: alpha = 1 - exp(-dt / tau).
    const double dt = 1e-9 * static_cast<double>(sample.host_time_ns - ch.last_ns);
    ch.force_n += (1.0 - std::exp(-dt / params_.tau_s)) * (force - ch.force_n);
  }
  ch.seen = true;
  ch.last_ns = sample.host_time_ns;
  evaluate(sample.host_time_ns);
  return Update::kAccepted;
}

const GripForceOutput& GripForce::evaluate(int64_t now_ns) {
  const int64_t now = evaluated_ ? std::max(now_ns, output_.time_ns) : now_ns;
  const auto timeout_ns = static_cast<int64_t>(params_.timeout_s * 1e9);
  double sum = 0.0;
  bool stale = false;
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const Channel& ch = channels_[c];
    const bool channel_stale = !ch.seen || now - ch.last_ns > timeout_ns;
    output_.channel_stale[c] = channel_stale;
    output_.channel_force_n[c] = channel_stale ? 0.0 : ch.force_n;
    sum += output_.channel_force_n[c];
    stale = stale || channel_stale;
  }
  const double squeeze = std::clamp(sum / params_.full_scale_n, 0.0, 1.0);
  bool click = output_.click;
  if (!click && squeeze >= params_.press_threshold) click = true;
  if (click && squeeze <= params_.release_threshold) click = false;
  if (click != output_.click) output_.click_change_ns = now;
  if (click != output_.click || squeeze != output_.squeeze) output_.last_change_ns = now;
  output_.grip_force_n = sum;
  output_.squeeze = squeeze;
  output_.click = click;
  output_.force_above_click =
      click ? std::clamp((squeeze - params_.press_threshold) / (1.0 - params_.press_threshold), 0.0,
                         1.0)
            : 0.0;
  output_.stale = stale;
  output_.time_ns = now;
  evaluated_ = true;
  return output_;
}

}  // namespace cubexr::force

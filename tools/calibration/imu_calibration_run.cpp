#include "tools/calibration/imu_calibration_run.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <exception>
#include <numbers>
#include <string>

#include "core/imu/calibration_plot.hpp"
#include "core/imu/gyro_calibration.hpp"
#include "tools/calibration/text_format.hpp"

namespace cubexr::tools::calibration {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kG = imu::kStandardGravityM_s2;

Eigen::Vector3d vec(const double (&v)[3]) {
  return {v[0], v[1], v[2]};
}

constexpr const char* kTurnEveryWay =
    "turn the cube slowly through every direction (each face up, and around it), away from "
    "magnets and steel, and record again";

// Empty when the fit describes the Earth's field; else what was wrong, with the figures, and
// what to do.
std::string mag_fit_problem(const imu::MagFitAssessment& a, const imu::MagPlausibility& limits) {
  if (!(a.radius_uT >= limits.min_field_uT && a.radius_uT <= limits.max_field_uT)) {
    return formatted(
        "the fitted field is %.2f uT, outside the Earth's %.0f-%.0f uT: the readings do not "
        "trace the field's sphere (the cube barely turned, or a magnet is near); %s",
        a.radius_uT, limits.min_field_uT, limits.max_field_uT, kTurnEveryWay);
  }
  if (!(a.spread_ratio >= limits.min_spread_ratio)) {
    return formatted(
        "the readings spread only %.0f %% of the fitted field's %.1f uT in their narrowest "
        "direction (at least %.0f %%; every direction gives 58 %%): the cube turned about too "
        "few axes; %s",
        100.0 * a.spread_ratio, a.radius_uT, 100.0 * limits.min_spread_ratio, kTurnEveryWay);
  }
  if (!(a.coverage >= limits.min_coverage)) {
    return formatted(
        "the readings point in %.0f %% of the directions about the fitted centre (at least "
        "%.0f %%); %s",
        100.0 * a.coverage, 100.0 * limits.min_coverage, kTurnEveryWay);
  }
  return {};
}

}  // namespace

const char* to_string(ImuSensor sensor) {
  switch (sensor) {
    case ImuSensor::kGyro:
      return "gyro";
    case ImuSensor::kMag:
      return "mag";
    case ImuSensor::kAccel:
      return "accel";
  }
  return "?";
}

std::optional<ImuSensor> parse_imu_sensor(std::string_view name) {
  for (const ImuSensor s : {ImuSensor::kGyro, ImuSensor::kMag, ImuSensor::kAccel}) {
    if (name == to_string(s)) return s;
  }
  return std::nullopt;
}

ImuCalibrationRun::ImuCalibrationRun(const Params& params)
    : params_(params),
      mag_lo_(Eigen::Vector3d::Constant(INFINITY)),
      mag_hi_(Eigen::Vector3d::Constant(-INFINITY)) {
  // Room for the longest advice, so that add() does not grow it.
  progress_.advice.reserve(96);
  progress_.event.reserve(64);
}

double ImuCalibrationRun::time_limit_s() const {
  if (params_.time_limit_s > 0.0) return params_.time_limit_s;
  switch (params_.sensor) {
    case ImuSensor::kGyro:
      return 4.0 * params_.rest_goal_s + 10.0;
    case ImuSensor::kMag:
      return 30.0;
    case ImuSensor::kAccel:
      return 180.0;
  }
  return 0.0;
}

void ImuCalibrationRun::store(double t_s, const Eigen::Vector3d& gyr, const Eigen::Vector3d& acc,
                              const Eigen::Vector3d* mag) {
  t_s_.push_back(t_s);
  gyr_rad_s_.push_back(gyr);
  acc_m_s2_.push_back(acc);
  if (mag != nullptr) {
    mag_uT_.push_back(*mag);
    mag_acc_m_s2_.push_back(acc);
  }
}

void ImuCalibrationRun::add_recorded(const imu::ImuCsvRow& row) {
  const bool mag_valid = row.mag_uT.allFinite() && row.mag_uT.norm() > 0.0;
  store(row.t_s, row.gyr_rad_s, row.acc_m_s2, mag_valid ? &row.mag_uT : nullptr);
}

const Progress& ImuCalibrationRun::add(const protocol::ImuSample& s) {
  if (!started_) {
    started_ = true;
    first_ns_ = s.host_time_ns;
  }
  const double t = 1e-9 * static_cast<double>(s.host_time_ns - first_ns_);
  const double dt = t_s_.empty() ? 0.0 : t - last_t_;
  last_t_ = t;
  const Eigen::Vector3d gyr = vec(s.gyr_rad_s);
  const Eigen::Vector3d acc = vec(s.acc_m_s2);
  const Eigen::Vector3d mag = vec(s.mag_uT);
  const bool is_mag = params_.sensor == ImuSensor::kMag;
  store(t, gyr, acc, is_mag && s.mag_valid ? &mag : nullptr);
  progress_.event.clear();
  progress_.elapsed_s = t;
  switch (params_.sensor) {
    case ImuSensor::kGyro:
      update_gyro(gyr, acc, dt);
      break;
    case ImuSensor::kMag:
      update_mag(s.mag_valid, t);
      break;
    case ImuSensor::kAccel:
      update_accel(gyr, acc, dt);
      break;
  }
  progress_.fraction = std::clamp(progress_.fraction, 0.0, 1.0);
  progress_.time_up = !progress_.done && t >= time_limit_s();
  return progress_;
}

void ImuCalibrationRun::update_gyro(const Eigen::Vector3d& gyr, const Eigen::Vector3d& acc,
                                    double dt) {
  rest_.update(gyr, acc, dt);
  progress_.fraction = rest_.rest_duration_s() / params_.rest_goal_s;
  progress_.advice.assign(rest_.is_rest() ? "at rest" : "keep the cube still");
  progress_.done = rest_.rest_duration_s() >= params_.rest_goal_s;
}

void ImuCalibrationRun::update_mag(bool new_reading, double t) {
  if (new_reading) {
    const Eigen::Vector3d& mag = mag_uT_.back();
    mag_lo_ = mag_lo_.cwiseMin(mag);
    mag_hi_ = mag_hi_.cwiseMax(mag);
    // Coverage about the running mid-range centre (the hard iron dominates the offset).
    const Eigen::Vector3d centre = 0.5 * (mag_lo_ + mag_hi_);
    coverage_.add(mag - centre);
    if (params_.mag_rebin_every > 0 && mag_uT_.size() % params_.mag_rebin_every == 0) {
      coverage_.reset();
      for (const Eigen::Vector3d& m : mag_uT_) coverage_.add(m - centre);
    }
  }
  // About a centre inside the noise of a still cube every direction is "covered": nothing counts
  // until the readings span at least the weakest Earth field's diameter on some axis.
  const bool spans_field =
      (mag_hi_ - mag_lo_).maxCoeff() >= 2.0 * imu::MagPlausibility{}.min_field_uT;
  const double coverage = spans_field ? coverage_.coverage() : 0.0;
  progress_.fraction = coverage / params_.coverage_goal;
  format_into(progress_.advice, "orientation coverage %d %% (turn the cube every way)",
              static_cast<int>(100 * coverage));
  progress_.done = coverage >= params_.coverage_goal && t >= params_.mag_min_s;
}

void ImuCalibrationRun::update_accel(const Eigen::Vector3d& gyr, const Eigen::Vector3d& acc,
                                     double dt) {
  if (positions_.update(gyr, acc, dt)) {
    format_into(progress_.event, "position %zu recorded", positions_.acc_means_m_s2().size());
  }
  const int faces = positions_.faces_done();
  progress_.fraction = faces / 6.0;
  format_into(progress_.advice, "%d/6 faces up%s", faces,
              positions_.at_rest() ? " (hold still)" : " (put it down on the next face)");
  progress_.done = faces == 6;
}

Result ImuCalibrationRun::finish(imu::ImuCalibration& cal) const {
  if (t_s_.empty()) return Result{false, "no samples received", {}, {}};
  switch (params_.sensor) {
    case ImuSensor::kGyro:
      return finish_gyro(cal);
    case ImuSensor::kMag:
      return finish_mag(cal);
    case ImuSensor::kAccel:
      return finish_accel(cal);
  }
  return {};
}

Result ImuCalibrationRun::finish_gyro(imu::ImuCalibration& cal) const {
  Result result;
  const std::vector<imu::RestPeriod> rests = imu::find_rest_periods(t_s_, gyr_rad_s_, acc_m_s2_);
  if (rests.empty()) {
    result.error = "no rest period found (keep the cube still)";
    return result;
  }
  const imu::RestPeriod* longest = &rests.front();
  for (const imu::RestPeriod& r : rests) {
    if (r.duration_s > longest->duration_s) longest = &r;
  }
  const imu::GyroBias bias = imu::gyro_bias_from_rest(gyr_rad_s_, longest->begin, longest->end);
  const Eigen::Vector3d before = cal.has_gyro ? cal.gyro_bias_rad_s : Eigen::Vector3d::Zero();
  const Eigen::Vector3d after_deg = bias.bias_rad_s * kRadToDeg;
  result.lines.push_back(
      formatted("gyro: rest %.1f s (%zu samples)", longest->duration_s, bias.samples));
  result.lines.push_back(formatted("  bias before  [deg/s]: %9.4f %9.4f %9.4f%s",
                                   before.x() * kRadToDeg, before.y() * kRadToDeg,
                                   before.z() * kRadToDeg, cal.has_gyro ? "" : " (none)"));
  result.lines.push_back(formatted("  bias after   [deg/s]: %9.4f %9.4f %9.4f  (+- %.4f)",
                                   after_deg.x(), after_deg.y(), after_deg.z(),
                                   bias.std_error_rad_s.maxCoeff() * kRadToDeg));
  // At rest the calibrated rate should read zero: with the old bias it reads this much.
  result.lines.push_back(
      formatted("  rest |w| with the old bias: %.4f deg/s, with the new: %.4f deg/s",
                (bias.bias_rad_s - before).norm() * kRadToDeg, 0.0));
  cal.has_gyro = true;
  cal.gyro_bias_rad_s = bias.bias_rad_s;

  // Allan deviation of the rest period (the rate must be uniform: use the mean interval).
  const std::size_t n = longest->end - longest->begin;
  if (n >= 64) {
    const double span = t_s_[longest->end - 1] - t_s_[longest->begin];
    const double rate_hz = static_cast<double>(n - 1) / span;
    const std::vector<Eigen::Vector3d> rest_samples(
        gyr_rad_s_.begin() + static_cast<std::ptrdiff_t>(longest->begin),
        gyr_rad_s_.begin() + static_cast<std::ptrdiff_t>(longest->end));
    std::vector<imu::AllanDeviation> axes;
    for (int axis = 0; axis < 3; ++axis) {
      axes.push_back(imu::allan_deviation(rest_samples, axis, rate_hz));
      result.lines.push_back(
          formatted("  %c: ARW %.4f deg/s/sqrt(Hz), bias instability %.4f deg/s (tau %.1f s)",
                    "xyz"[axis], axes.back().angle_random_walk * kRadToDeg,
                    axes.back().bias_instability * kRadToDeg, axes.back().bias_instability_tau_s));
    }
    result.plot = imu::render_allan_deviation(axes);
  }
  result.ok = true;
  return result;
}

Result ImuCalibrationRun::finish_mag(imu::ImuCalibration& cal) const {
  Result result;
  if (mag_uT_.size() < 50) {
    result.error = "too few magnetometer samples (" + std::to_string(mag_uT_.size()) + ")";
    return result;
  }
  const imu::MagFitMethod method = params_.mag_method;
  imu::MagCalibration fit;
  try {
    fit = imu::fit_mag(method, mag_uT_, imu::MagFitParams{params_.field_uT});
  } catch (const std::exception& error) {
    result.error = error.what();
    return result;
  }
  const std::string problem =
      mag_fit_problem(imu::assess_mag_fit(mag_uT_, fit), imu::MagPlausibility{});
  if (!problem.empty()) {
    result.error = "magnetometer calibration refused: " + problem;
    return result;
  }
  // Soft iron stored SPD; Merayo's triangular factor splits into SPD x rotation (A = R P).
  const imu::PolarDecomposition polar = imu::polar_decomposition(fit.soft_iron);
  Eigen::Matrix3d alignment = polar.rotation;
  const imu::FieldNormStats before = imu::field_norm_stats(mag_uT_);
  const imu::FieldNormStats previous =
      cal.has_mag ? imu::field_norm_stats(mag_uT_, cal.mag_hard_iron_uT, cal.mag_soft_iron)
                  : before;
  result.lines.push_back(formatted("mag (%s): %zu samples, orientation coverage %.0f %%",
                                   imu::to_string(method), fit.samples, 100.0 * fit.coverage));
  result.lines.push_back(formatted(
      "  residual (std of |m|) before: %.3f uT (raw)%s, after: %.3f uT", before.std_uT,
      cal.has_mag ? (", " + std::to_string(previous.std_uT) + " uT (previous file)").c_str() : "",
      fit.residual_uT));
  result.lines.push_back(formatted("  hard iron [uT]: %8.3f %8.3f %8.3f, field norm %.2f uT",
                                   fit.hard_iron_uT.x(), fit.hard_iron_uT.y(), fit.hard_iron_uT.z(),
                                   fit.field_norm_uT));
  // The dip-angle alignment needs a calibrated accelerometer: an uncalibrated one (+-80 mg
  // bias, 3 % scale) tilts gravity by up to ~5 deg, more than the misalignment sought.
  if (params_.align && !cal.has_accel) {
    result.lines.push_back(
        "  alignment to the IMU not estimated: calibrate the accelerometer first");
  } else if (params_.align) {
    std::vector<Eigen::Vector3d> accel;
    std::vector<Eigen::Vector3d> calibrated;
    for (std::size_t i = 0; i < mag_uT_.size(); ++i) {
      accel.push_back(cal.apply_accel(mag_acc_m_s2_[i]));
      calibrated.push_back(polar.spd * (mag_uT_[i] - fit.hard_iron_uT));
    }
    try {
      const imu::MagAlignment a = imu::estimate_mag_alignment(accel, calibrated);
      alignment = a.R_I_M;
      result.lines.push_back(
          formatted("  alignment to the IMU: %.2f deg, dip %.2f deg, dip spread %.2f -> %.2f deg",
                    Eigen::AngleAxisd(a.R_I_M).angle() * kRadToDeg, a.dip_rad * kRadToDeg,
                    a.residual_before_rad * kRadToDeg, a.residual_rad * kRadToDeg));
    } catch (const std::exception& error) {
      result.lines.push_back(formatted("  alignment not estimated (%s)", error.what()));
    }
  }
  cal.has_mag = true;
  cal.mag_hard_iron_uT = fit.hard_iron_uT;
  cal.mag_soft_iron = 0.5 * (polar.spd + polar.spd.transpose());
  cal.mag_alignment_R_I_M = alignment;
  cal.mag_field_norm_uT = fit.field_norm_uT;
  cal.mag_residual_uT = fit.residual_uT;
  result.plot = imu::render_mag_calibration(mag_uT_, fit);
  result.ok = true;
  return result;
}

Result ImuCalibrationRun::finish_accel(imu::ImuCalibration& cal) const {
  Result result;
  imu::AccelPositionCollector positions;
  for (std::size_t i = 0; i < t_s_.size(); ++i) {
    const double dt = i == 0 ? 0.0 : t_s_[i] - t_s_[i - 1];
    positions.update(gyr_rad_s_[i], acc_m_s2_[i], dt);
  }
  const std::vector<Eigen::Vector3d>& means = positions.acc_means_m_s2();
  imu::AccelCalibration fit;
  try {
    fit = positions.faces_done() == 6 ? imu::calibrate_accel_six_position(means)
                                      : imu::calibrate_accel_sphere(means);
  } catch (const std::exception& error) {
    result.error = std::string(error.what()) + " (" + std::to_string(means.size()) +
                   " rest positions, " + std::to_string(positions.faces_done()) + "/6 faces)";
    return result;
  }
  double before_sq = 0.0;
  for (const Eigen::Vector3d& m : means) before_sq += std::pow(cal.apply_accel(m).norm() - kG, 2);
  const Eigen::Matrix3d k = fit.sensor_matrix();
  const Eigen::Vector3d bias_mg = fit.bias_m_s2 / kG * 1e3;
  result.lines.push_back(
      formatted("accel: %zu rest positions (%d/6 faces)", means.size(), positions.faces_done()));
  result.lines.push_back(
      formatted("  bias [mg]: %8.2f %8.2f %8.2f", bias_mg.x(), bias_mg.y(), bias_mg.z()));
  result.lines.push_back(formatted("  scale error [%%]: %7.3f %7.3f %7.3f", 100 * (k(0, 0) - 1),
                                   100 * (k(1, 1) - 1), 100 * (k(2, 2) - 1)));
  result.lines.push_back(
      formatted("  | |a| - g | rms over the positions: before %.2f mg, after %.2f mg",
                std::sqrt(before_sq / static_cast<double>(means.size())) / kG * 1e3,
                fit.residual_m_s2 / kG * 1e3));
  cal.has_accel = true;
  cal.accel_bias_m_s2 = fit.bias_m_s2;
  cal.accel_correction = fit.correction;
  result.ok = true;
  return result;
}

}  // namespace cubexr::tools::calibration

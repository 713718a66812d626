// `cubexr calibrate gyro|mag|accel`: calibrate one sensor of a cube, live (a real or simulated
// cube through protocol::DeviceClient) or from a recording (--input FILE.csv), save it in the
// device's calibration file ($XDG_DATA_HOME/cubexr/devices/<id>.json), print before/after
// figures and write a PNG plot (magnetometer: raw vs calibrated planes; gyroscope: Allan
// deviation).
//
// Live progress (stderr): gyroscope = rest time, magnetometer = orientation coverage,
// accelerometer = face-up positions done (each new rest orientation is detected).
//
// Exit codes (tools/commands.hpp): 0 saved; 1 not enough data to calibrate; 2 device not found or
// not answering; 3 bound to another host; 4 bad arguments, unreadable input or calibration file.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "core/imu/accel_calibration.hpp"
#include "core/imu/calibration_plot.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/imu/gyro_calibration.hpp"
#include "core/imu/imu_csv.hpp"
#include "core/imu/mag_calibration.hpp"
#include "core/imu/rest_detector.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/device_id.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"

namespace cubexr::tools {

void register_calibrate(CLI::App& app);

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kG = 9.80665;

struct CalibrateOptions {
  std::string sensor;
  std::string device;
  std::string input;
  std::string plot;
  std::string out;
  std::string method = "ellipsoid";
  double seconds = 0.0;  // 0: the sensor's default
  double coverage = 0.85;
  double field_uT = 0.0;
  bool no_align = false;
  std::vector<std::string> targets;
  bool only_targets = false;
  double connect_timeout_s = 3.0;
};

// The samples of a calibration run, whatever their source.
struct Samples {
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> gyr_rad_s;
  std::vector<Eigen::Vector3d> acc_m_s2;
  std::vector<Eigen::Vector3d> mag_uT;      // only valid readings
  std::vector<Eigen::Vector3d> mag_acc_m_s2;  // the accelerometer at each of those
};

[[noreturn]] void fail(int code, const std::string& message) {
  std::cerr << "cubexr calibrate: " << message << "\n";
  throw CLI::RuntimeError(code);
}

void progress_bar(const char* what, double fraction, const std::string& detail) {
  const int width = 30;
  const int filled = static_cast<int>(std::lround(std::clamp(fraction, 0.0, 1.0) * width));
  std::fprintf(stderr, "\r%-14s [%s%s] %3d%%  %s   ", what, std::string(filled, '#').c_str(),
               std::string(width - filled, '.').c_str(),
               static_cast<int>(std::lround(100.0 * std::clamp(fraction, 0.0, 1.0))),
               detail.c_str());
  std::fflush(stderr);
}

Samples read_input(const std::string& path) {
  Samples samples;
  std::vector<imu::ImuCsvRow> rows;
  try {
    rows = imu::read_imu_csv(path);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  for (const imu::ImuCsvRow& row : rows) {
    samples.t_s.push_back(row.t_s);
    samples.gyr_rad_s.push_back(row.gyr_rad_s);
    samples.acc_m_s2.push_back(row.acc_m_s2);
    if (row.mag_uT.allFinite() && row.mag_uT.norm() > 0.0) {
      samples.mag_uT.push_back(row.mag_uT);
      samples.mag_acc_m_s2.push_back(row.acc_m_s2);
    }
  }
  return samples;
}

// Streams from the device until the sensor's goal is reached, the time is up or Ctrl-C.
Samples record_live(const CalibrateOptions& options, std::string& device_id) {
  std::unique_ptr<protocol::DeviceClient> client = connect_device(
      "calibrate", options.device, options.targets, options.only_targets,
      options.connect_timeout_s);
  // The file is named by the id the device reports (--device may be an endpoint).
  if (!client->stats().device.id.empty()) device_id = client->stats().device.id;
  client->start(protocol::StreamMode::kNormal);
  install_interrupt_handler();

  const bool is_gyro = options.sensor == "gyro";
  const bool is_mag = options.sensor == "mag";
  const double limit_s =
      options.seconds > 0.0 ? options.seconds : (is_gyro ? 30.0 : is_mag ? 30.0 : 180.0);
  // Gyro: rest time wanted (and at most 4x that in total); others: the time limit.
  const double gyro_rest_goal_s = limit_s;
  const double total_limit_s = is_gyro ? 4.0 * limit_s + 10.0 : limit_s;

  Samples samples;
  imu::RestDetector rest;
  imu::AccelPositionCollector positions;
  imu::SphereCoverage coverage;
  Eigen::Vector3d mag_lo = Eigen::Vector3d::Constant(INFINITY);
  Eigen::Vector3d mag_hi = Eigen::Vector3d::Constant(-INFINITY);
  int64_t first_ns = 0;
  double last_t = 0.0;
  double last_print_t = -1.0;
  int last_percent = -1;
  std::string last_detail;
  const bool is_tty = ::isatty(::fileno(stderr)) != 0;
  bool done = false;
  const auto wall_start = std::chrono::steady_clock::now();
  while (!done && !interrupted()) {
    protocol::ImuSample s;
    if (!client->pop_imu(s)) {
      if (std::chrono::steady_clock::now() - wall_start >
          std::chrono::duration<double>(total_limit_s + options.connect_timeout_s + 5.0)) {
        break;  // the stream stopped
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    if (first_ns == 0) first_ns = s.host_time_ns;
    const double t = 1e-9 * static_cast<double>(s.host_time_ns - first_ns);
    const double dt = samples.t_s.empty() ? 0.0 : t - last_t;
    last_t = t;
    const Eigen::Vector3d gyr(s.gyr_rad_s[0], s.gyr_rad_s[1], s.gyr_rad_s[2]);
    const Eigen::Vector3d acc(s.acc_m_s2[0], s.acc_m_s2[1], s.acc_m_s2[2]);
    samples.t_s.push_back(t);
    samples.gyr_rad_s.push_back(gyr);
    samples.acc_m_s2.push_back(acc);
    double fraction = 0.0;
    std::string detail;
    if (is_gyro) {
      rest.update(gyr, acc, dt);
      fraction = rest.rest_duration_s() / gyro_rest_goal_s;
      detail = rest.is_rest() ? "at rest" : "keep the cube still";
      done = rest.rest_duration_s() >= gyro_rest_goal_s;
    } else if (is_mag) {
      if (s.mag_valid) {
        const Eigen::Vector3d mag(s.mag_uT[0], s.mag_uT[1], s.mag_uT[2]);
        samples.mag_uT.push_back(mag);
        samples.mag_acc_m_s2.push_back(acc);
        mag_lo = mag_lo.cwiseMin(mag);
        mag_hi = mag_hi.cwiseMax(mag);
        // Coverage about the running mid-range centre (the hard iron dominates the offset).
        coverage.add(mag - 0.5 * (mag_lo + mag_hi));
        if (samples.mag_uT.size() % 500 == 0) {
          // Re-bin with the better centre so early samples, binned about a poor one, count right.
          coverage.reset();
          for (const Eigen::Vector3d& m : samples.mag_uT) coverage.add(m - 0.5 * (mag_lo + mag_hi));
        }
      }
      fraction = coverage.coverage() / options.coverage;
      detail = "orientation coverage " + std::to_string(static_cast<int>(100 * coverage.coverage())) +
               " % (turn the cube every way)";
      done = coverage.coverage() >= options.coverage && t >= 10.0;
    } else {
      if (positions.update(gyr, acc, dt)) std::fprintf(stderr, "\n  position %zu recorded\n", positions.acc_means_m_s2().size());
      fraction = positions.faces_done() / 6.0;
      detail = std::to_string(positions.faces_done()) + "/6 faces up" +
               (positions.at_rest() ? " (hold still)" : " (put it down on the next face)");
      done = positions.faces_done() == 6;
    }
    // Redraw at 10 Hz on a terminal; in a log only when the percentage or the advice changes.
    const int percent = static_cast<int>(100.0 * std::clamp(fraction, 0.0, 1.0));
    if (done || (is_tty ? t - last_print_t >= 0.1 : (percent != last_percent || detail != last_detail))) {
      progress_bar(options.sensor.c_str(), fraction, detail);
      if (!is_tty) std::fprintf(stderr, "\n");
      last_print_t = t;
      last_percent = percent;
      last_detail = detail;
    }
    if (t >= total_limit_s) break;
  }
  std::fprintf(stderr, "\n");
  client->stop();
  return samples;
}

// "A4:CF:12:F0:E1:D2" and "a4cf12f0e1d2" name the same file.
std::string file_id(const std::string& device_id) {
  const std::optional<uint64_t> id = protocol::parse_device_id(device_id);
  return id ? protocol::format_device_id(*id) : device_id;
}

std::filesystem::path default_plot_path(const std::filesystem::path& out, const std::string& sensor) {
  std::filesystem::path plot = out;
  plot.replace_extension();
  return plot.string() + "-" + sensor + ".png";
}

void calibrate_gyro(const Samples& samples, imu::ImuCalibration& cal, const std::filesystem::path& plot) {
  const std::vector<imu::RestPeriod> rests =
      imu::find_rest_periods(samples.t_s, samples.gyr_rad_s, samples.acc_m_s2);
  if (rests.empty()) fail(1, "no rest period found (keep the cube still)");
  const imu::RestPeriod* longest = &rests.front();
  for (const imu::RestPeriod& r : rests) {
    if (r.duration_s > longest->duration_s) longest = &r;
  }
  const imu::GyroBias bias = imu::gyro_bias_from_rest(samples.gyr_rad_s, longest->begin, longest->end);
  const Eigen::Vector3d before = cal.has_gyro ? cal.gyro_bias_rad_s : Eigen::Vector3d::Zero();
  std::printf("gyro: rest %.1f s (%zu samples)\n", longest->duration_s, bias.samples);
  std::printf("  bias before  [deg/s]: %9.4f %9.4f %9.4f%s\n", before.x() * kRadToDeg,
              before.y() * kRadToDeg, before.z() * kRadToDeg, cal.has_gyro ? "" : " (none)");
  std::printf("  bias after   [deg/s]: %9.4f %9.4f %9.4f  (+- %.4f)\n", bias.bias_rad_s.x() * kRadToDeg,
              bias.bias_rad_s.y() * kRadToDeg, bias.bias_rad_s.z() * kRadToDeg,
              bias.std_error_rad_s.maxCoeff() * kRadToDeg);
  // At rest the calibrated rate should read zero: with the old bias it reads this much.
  std::printf("  rest |w| with the old bias: %.4f deg/s, with the new: %.4f deg/s\n",
              (bias.bias_rad_s - before).norm() * kRadToDeg, 0.0);
  cal.has_gyro = true;
  cal.gyro_bias_rad_s = bias.bias_rad_s;

  // Allan deviation of the rest period (the rate must be uniform: use the mean interval).
  const std::size_t n = longest->end - longest->begin;
  if (n >= 64) {
    const double span = samples.t_s[longest->end - 1] - samples.t_s[longest->begin];
    const double rate_hz = static_cast<double>(n - 1) / span;
    const std::vector<Eigen::Vector3d> rest_samples(
        samples.gyr_rad_s.begin() + static_cast<std::ptrdiff_t>(longest->begin),
        samples.gyr_rad_s.begin() + static_cast<std::ptrdiff_t>(longest->end));
    std::vector<imu::AllanDeviation> axes;
    for (int axis = 0; axis < 3; ++axis) {
      axes.push_back(imu::allan_deviation(rest_samples, axis, rate_hz));
      std::printf("  %c: ARW %.4f deg/s/sqrt(Hz), bias instability %.4f deg/s (tau %.1f s)\n",
                  "xyz"[axis], axes.back().angle_random_walk * kRadToDeg,
                  axes.back().bias_instability * kRadToDeg, axes.back().bias_instability_tau_s);
    }
    imu::plot_allan_deviation(plot.string(), axes);
    std::printf("  plot: %s\n", plot.c_str());
  }
}

void calibrate_mag(const Samples& samples, const CalibrateOptions& options,
                   imu::ImuCalibration& cal, const std::filesystem::path& plot) {
  if (samples.mag_uT.size() < 50) fail(1, "too few magnetometer samples (" + std::to_string(samples.mag_uT.size()) + ")");
  const imu::MagFitMethod method = options.method == "merayo"   ? imu::MagFitMethod::kMerayo
                                   : options.method == "minmax" ? imu::MagFitMethod::kMinMax
                                                                : imu::MagFitMethod::kEllipsoid;
  imu::MagCalibration fit;
  try {
    fit = imu::fit_mag(method, samples.mag_uT, imu::MagFitParams{options.field_uT});
  } catch (const std::exception& error) {
    fail(1, error.what());
  }
  // Soft iron stored SPD; Merayo's triangular factor splits into SPD x rotation (A = R P).
  const imu::PolarDecomposition polar = imu::polar_decomposition(fit.soft_iron);
  Eigen::Matrix3d alignment = polar.rotation;
  const imu::FieldNormStats before = imu::field_norm_stats(samples.mag_uT);
  const imu::FieldNormStats previous =
      cal.has_mag ? imu::field_norm_stats(samples.mag_uT, cal.mag_hard_iron_uT, cal.mag_soft_iron)
                  : before;
  std::printf("mag (%s): %zu samples, orientation coverage %.0f %%\n", imu::to_string(method),
              fit.samples, 100.0 * fit.coverage);
  std::printf("  residual (std of |m|) before: %.3f uT (raw)%s, after: %.3f uT\n", before.std_uT,
              cal.has_mag ? (", " + std::to_string(previous.std_uT) + " uT (previous file)").c_str() : "",
              fit.residual_uT);
  std::printf("  hard iron [uT]: %8.3f %8.3f %8.3f, field norm %.2f uT\n", fit.hard_iron_uT.x(),
              fit.hard_iron_uT.y(), fit.hard_iron_uT.z(), fit.field_norm_uT);
  // The dip-angle alignment needs a calibrated accelerometer: an uncalibrated one (+-80 mg
  // bias, 3 % scale) tilts gravity by up to ~5 deg, more than the misalignment sought.
  if (!options.no_align && !cal.has_accel) {
    std::printf("  alignment to the IMU not estimated: calibrate the accelerometer first\n");
  } else if (!options.no_align) {
    std::vector<Eigen::Vector3d> accel;
    std::vector<Eigen::Vector3d> calibrated;
    for (std::size_t i = 0; i < samples.mag_uT.size(); ++i) {
      accel.push_back(cal.apply_accel(samples.mag_acc_m_s2[i]));
      calibrated.push_back(polar.spd * (samples.mag_uT[i] - fit.hard_iron_uT));
    }
    try {
      const imu::MagAlignment a = imu::estimate_mag_alignment(accel, calibrated);
      alignment = a.R_I_M;
      std::printf("  alignment to the IMU: %.2f deg, dip %.2f deg, dip spread %.2f -> %.2f deg\n",
                  Eigen::AngleAxisd(a.R_I_M).angle() * kRadToDeg, a.dip_rad * kRadToDeg,
                  a.residual_before_rad * kRadToDeg, a.residual_rad * kRadToDeg);
    } catch (const std::exception& error) {
      std::printf("  alignment not estimated (%s)\n", error.what());
    }
  }
  cal.has_mag = true;
  cal.mag_hard_iron_uT = fit.hard_iron_uT;
  cal.mag_soft_iron = 0.5 * (polar.spd + polar.spd.transpose());
  cal.mag_alignment_R_I_M = alignment;
  cal.mag_field_norm_uT = fit.field_norm_uT;
  cal.mag_residual_uT = fit.residual_uT;
  imu::plot_mag_calibration(plot.string(), samples.mag_uT, fit);
  std::printf("  plot: %s\n", plot.c_str());
}

void calibrate_accel(const Samples& samples, imu::ImuCalibration& cal) {
  imu::AccelPositionCollector positions;
  for (std::size_t i = 0; i < samples.t_s.size(); ++i) {
    const double dt = i == 0 ? 0.0 : samples.t_s[i] - samples.t_s[i - 1];
    positions.update(samples.gyr_rad_s[i], samples.acc_m_s2[i], dt);
  }
  const std::vector<Eigen::Vector3d>& means = positions.acc_means_m_s2();
  imu::AccelCalibration fit;
  try {
    fit = positions.faces_done() == 6 ? imu::calibrate_accel_six_position(means)
                                      : imu::calibrate_accel_sphere(means);
  } catch (const std::exception& error) {
    fail(1, std::string(error.what()) + " (" + std::to_string(means.size()) +
                " rest positions, " + std::to_string(positions.faces_done()) + "/6 faces)");
  }
  double before_sq = 0.0;
  for (const Eigen::Vector3d& m : means) before_sq += std::pow(cal.apply_accel(m).norm() - kG, 2);
  const Eigen::Matrix3d k = fit.sensor_matrix();
  std::printf("accel: %zu rest positions (%d/6 faces)\n", means.size(), positions.faces_done());
  std::printf("  bias [mg]: %8.2f %8.2f %8.2f\n", fit.bias_m_s2.x() / kG * 1e3,
              fit.bias_m_s2.y() / kG * 1e3, fit.bias_m_s2.z() / kG * 1e3);
  std::printf("  scale error [%%]: %7.3f %7.3f %7.3f\n", 100 * (k(0, 0) - 1), 100 * (k(1, 1) - 1),
              100 * (k(2, 2) - 1));
  std::printf("  | |a| - g | rms over the positions: before %.2f mg, after %.2f mg\n",
              std::sqrt(before_sq / static_cast<double>(means.size())) / kG * 1e3,
              fit.residual_m_s2 / kG * 1e3);
  cal.has_accel = true;
  cal.accel_bias_m_s2 = fit.bias_m_s2;
  cal.accel_correction = fit.correction;
}

void run_calibrate(const CalibrateOptions& options) {
  if (options.device.empty() && options.out.empty()) {
    fail(4, "--device ID (or --out FILE.json) is needed to name the calibration file");
  }
  std::string device_id = options.device;
  Samples samples = options.input.empty() ? record_live(options, device_id) : read_input(options.input);
  if (samples.t_s.empty()) fail(1, "no samples received");

  std::filesystem::path out;
  try {
    out = options.out.empty() ? imu::calibration_file_path(file_id(device_id))
                              : std::filesystem::path(options.out);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  imu::ImuCalibration cal;
  if (std::filesystem::exists(out)) {
    try {
      cal = imu::load_calibration(out);  // keep the other sensors' sections
    } catch (const imu::CalibrationFileError& error) {
      fail(4, std::string(error.what()) + " (fix or remove it)");
    }
  }
  if (!device_id.empty()) cal.device_id = file_id(device_id);
  const std::filesystem::path plot =
      options.plot.empty() ? default_plot_path(out, options.sensor) : std::filesystem::path(options.plot);
  try {
    if (options.sensor == "gyro") calibrate_gyro(samples, cal, plot);
    else if (options.sensor == "mag") calibrate_mag(samples, options, cal, plot);
    else calibrate_accel(samples, cal);
    imu::save_calibration(out, cal);
  } catch (const CLI::RuntimeError&) {
    throw;
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  std::printf("saved %s\n", out.c_str());
}

}  // namespace

void register_calibrate(CLI::App& app) {
  auto options = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Calibrate the gyroscope, magnetometer or accelerometer of a cube");
  // `calibrate camera ...` is a subcommand (its own options); the IMU sensors are a positional.
  cmd->add_option("sensor", options->sensor, "gyro | mag | accel (or the subcommand camera)")
      ->check(CLI::IsMember({"gyro", "mag", "accel"}));
  register_calibrate_camera(*cmd);
  register_calibrate_force(*cmd);
  cmd->add_option("--device", options->device, "Device id (or HOST:PORT) to stream from; names the file");
  cmd->add_option("--input", options->input, "A recording (CSV: t_s, gyr_*, acc_*, mag_*) instead of a live cube")
      ->check(CLI::ExistingFile);
  cmd->add_option("--plot", options->plot, "PNG plot (default: next to the calibration file)");
  cmd->add_option("--out", options->out, "Calibration file (default: $XDG_DATA_HOME/cubexr/devices/<id>.json)");
  cmd->add_option("--method", options->method, "Magnetometer fit")
      ->check(CLI::IsMember({"ellipsoid", "merayo", "minmax"}));
  cmd->add_option("--seconds", options->seconds,
                  "Live: gyro rest time wanted (default 30), mag/accel time limit (30/180)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--coverage", options->coverage, "Magnetometer: orientation coverage to reach (0..1)")
      ->check(CLI::Range(0.1, 1.0));
  cmd->add_option("--field-uT", options->field_uT, "Magnetometer: known local field (0: keep det = 1)");
  cmd->add_flag("--no-align", options->no_align, "Magnetometer: do not estimate the alignment to the IMU");
  cmd->add_option("--target", options->targets, "Extra discovery target HOST:PORT");
  cmd->add_flag("--only-targets", options->only_targets, "Discover only at --target");
  cmd->add_option("--connect-timeout", options->connect_timeout_s, "Seconds to find and bind the device");
  cmd->callback([options, cmd] {
    if (cmd->got_subcommand("camera") || cmd->got_subcommand("force")) return;
    if (options->sensor.empty()) {
      std::cerr << "cubexr calibrate: name a sensor (gyro, mag, accel) or the subcommand camera or force\n";
      throw CLI::RuntimeError(4);
    }
    run_calibrate(*options);
  });
}

}  // namespace cubexr::tools

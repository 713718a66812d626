// `cubexr calibrate gyro|mag|accel`: calibrate one sensor of a cube, live (a real or simulated
// cube through protocol::DeviceClient) or from a recording (--input FILE.csv), save it in the
// device's calibration file ($XDG_DATA_HOME/cubexr/devices/<id>.json), print before/after
// figures and write a PNG plot (magnetometer: raw vs calibrated planes; gyroscope: Allan
// deviation).
//
// Live progress (stderr): gyroscope = rest time, magnetometer = orientation coverage,
// accelerometer = face-up positions done (each new rest orientation is detected). The progress
// and the fits are tools/calibration's ImuCalibrationRun (the studio runs the same); this file
// reads the samples, draws the progress bar, prints the figures and saves.
//
// Exit codes (tools/commands.hpp): 0 saved; 1 not enough data to calibrate; 2 device not found or
// not answering; 3 bound to another host; 4 bad arguments, unreadable input or calibration file,
// or a plot that could not be written (the calibration is then saved already).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/imu/calibration_store.hpp"
#include "core/imu/imu_csv.hpp"
#include "core/plot/png_writer.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/device_id.hpp"
#include "tools/calibration/imu_calibration_run.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"

namespace cubexr::tools {

void register_calibrate(CLI::App& app);

namespace {

using calibration::ImuCalibrationRun;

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

void progress_bar(const char* what, double fraction, const std::string& detail) {
  const int width = 30;
  const int filled = static_cast<int>(std::lround(std::clamp(fraction, 0.0, 1.0) * width));
  std::fprintf(stderr, "\r%-14s [%s%s] %3d%%  %s   ", what, std::string(filled, '#').c_str(),
               std::string(width - filled, '.').c_str(),
               static_cast<int>(std::lround(100.0 * std::clamp(fraction, 0.0, 1.0))),
               detail.c_str());
  std::fflush(stderr);
}

ImuCalibrationRun::Params run_params(const CalibrateOptions& options) {
  ImuCalibrationRun::Params params;
  params.sensor = *calibration::parse_imu_sensor(options.sensor);
  // --seconds: the gyroscope's rest time wanted, the others' time limit.
  if (options.seconds > 0.0) {
    if (params.sensor == calibration::ImuSensor::kGyro)
      params.rest_goal_s = options.seconds;
    else
      params.time_limit_s = options.seconds;
  }
  params.coverage_goal = options.coverage;
  params.mag_method = options.method == "merayo"   ? imu::MagFitMethod::kMerayo
                      : options.method == "minmax" ? imu::MagFitMethod::kMinMax
                                                   : imu::MagFitMethod::kEllipsoid;
  params.field_uT = options.field_uT;
  params.align = !options.no_align;
  return params;
}

void read_input(const std::string& path, ImuCalibrationRun& run) {
  std::vector<imu::ImuCsvRow> rows;
  try {
    rows = imu::read_imu_csv(path);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  for (const imu::ImuCsvRow& row : rows) run.add_recorded(row);
}

// Streams from the device until the sensor's goal is reached, the time is up or Ctrl-C.
void record_live(const CalibrateOptions& options, std::string& device_id, ImuCalibrationRun& run) {
  std::unique_ptr<protocol::DeviceClient> client =
      connect_device("calibrate", options.device, options.targets, options.only_targets,
                     options.connect_timeout_s);
  // The file is named by the id the device reports (--device may be an endpoint).
  if (!client->stats().device.id.empty()) device_id = client->stats().device.id;
  client->start(protocol::StreamMode::kNormal);
  install_interrupt_handler();

  double last_print_t = -1.0;
  int last_percent = -1;
  std::string last_detail;
  const bool is_tty = ::isatty(::fileno(stderr)) != 0;
  const auto wall_start = std::chrono::steady_clock::now();
  while (!interrupted()) {
    protocol::ImuSample s;
    if (!client->pop_imu(s)) {
      if (std::chrono::steady_clock::now() - wall_start >
          std::chrono::duration<double>(run.time_limit_s() + options.connect_timeout_s + 5.0)) {
        break;  // the stream stopped
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    const calibration::Progress& p = run.add(s);
    if (!p.event.empty()) std::fprintf(stderr, "\n  %s\n", p.event.c_str());
    // Redraw at 10 Hz on a terminal; in a log only when the percentage or the advice changes.
    const int percent = static_cast<int>(100.0 * p.fraction);
    if (p.done || (is_tty ? p.elapsed_s - last_print_t >= 0.1
                          : (percent != last_percent || p.advice != last_detail))) {
      progress_bar(options.sensor.c_str(), p.fraction, p.advice);
      if (!is_tty) std::fprintf(stderr, "\n");
      last_print_t = p.elapsed_s;
      last_percent = percent;
      last_detail = p.advice;
    }
    if (p.done || p.time_up) break;
  }
  std::fprintf(stderr, "\n");
  client->stop();
}

std::filesystem::path default_plot_path(const std::filesystem::path& out,
                                        const std::string& sensor) {
  std::filesystem::path plot = out;
  plot.replace_extension();
  return plot.string() + "-" + sensor + ".png";
}

std::filesystem::path calibration_path(const CalibrateOptions& options,
                                       const std::string& device_id) {
  std::filesystem::path out;
  try {
    out = options.out.empty() ? imu::calibration_file_path(protocol::canonical_device_id(device_id))
                              : std::filesystem::path(options.out);
    imu::check_calibration_path(out);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  return out;
}

// The file's other sensors' sections are kept; no file yet: an empty calibration.
imu::ImuCalibration existing_calibration(const std::filesystem::path& out) {
  if (!std::filesystem::exists(out)) return {};
  try {
    return imu::load_calibration(out);
  } catch (const imu::CalibrationFileError& error) {
    fail(4, std::string(error.what()) + " (fix or remove it)");
  }
}

// A new user has no devices/ folder yet (nor, with --plot, the plot's folder).
void write_plot(const std::filesystem::path& plot, const cv::Mat& image) {
  try {
    if (plot.has_parent_path()) std::filesystem::create_directories(plot.parent_path());
    plot::write_png(plot.string(), image);
  } catch (const std::exception& error) {
    fail(4, std::string("the calibration is saved, but not the plot: ") + error.what());
  }
  std::printf("  plot: %s\n", plot.c_str());
}

void run_calibrate(const CalibrateOptions& options) {
  if (options.device.empty() && options.out.empty()) {
    fail(4, "--device ID (or --out FILE.json) is needed to name the calibration file");
  }
  // Checked before recording: a live run should not end in an unusable --out.
  if (!options.out.empty()) calibration_path(options, options.device);
  std::string device_id = options.device;
  ImuCalibrationRun run(run_params(options));
  if (options.input.empty())
    record_live(options, device_id, run);
  else
    read_input(options.input, run);
  if (run.sample_count() == 0) fail(1, "no samples received");

  const std::filesystem::path out = calibration_path(options, device_id);
  imu::ImuCalibration cal = existing_calibration(out);
  if (!device_id.empty()) cal.device_id = protocol::canonical_device_id(device_id);
  const std::filesystem::path plot = options.plot.empty() ? default_plot_path(out, options.sensor)
                                                          : std::filesystem::path(options.plot);
  calibration::Result result;
  try {
    result = run.finish(cal);
    if (!result.ok) fail(1, result.error);
    for (const std::string& line : result.lines) std::printf("%s\n", line.c_str());
    imu::save_calibration(out, cal);
  } catch (const CommandFailure&) {
    throw;
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  std::printf("saved %s\n", out.c_str());
  if (!result.plot.empty()) write_plot(plot, result.plot);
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
  cmd->add_option("--device", options->device,
                  "Device id (or HOST:PORT) to stream from; names the file");
  cmd->add_option("--input", options->input,
                  "A recording (CSV: t_s, gyr_*, acc_*, mag_*) instead of a live cube")
      ->check(CLI::ExistingFile);
  cmd->add_option("--plot", options->plot, "PNG plot (default: next to the calibration file)");
  cmd->add_option("--out", options->out,
                  "Calibration file (default: $XDG_DATA_HOME/cubexr/devices/<id>.json)");
  cmd->add_option("--method", options->method, "Magnetometer fit")
      ->check(CLI::IsMember({"ellipsoid", "merayo", "minmax"}));
  cmd->add_option("--seconds", options->seconds,
                  "Live: gyro rest time wanted (default 30), mag/accel time limit (30/180)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--coverage", options->coverage,
                  "Magnetometer: orientation coverage to reach (0..1)")
      ->check(CLI::Range(0.1, 1.0));
  cmd->add_option("--field-uT", options->field_uT,
                  "Magnetometer: known local field (0: keep det = 1)");
  cmd->add_flag("--no-align", options->no_align,
                "Magnetometer: do not estimate the alignment to the IMU");
  cmd->add_option("--target", options->targets, "Extra discovery target HOST:PORT");
  cmd->add_flag("--only-targets", options->only_targets, "Discover only at --target");
  cmd->add_option("--connect-timeout", options->connect_timeout_s,
                  "Seconds to find and bind the device");
  cmd->callback(command_callback("calibrate", [options, cmd] {
    if (cmd->got_subcommand("camera") || cmd->got_subcommand("force")) return;
    if (options->sensor.empty()) {
      std::cerr << "cubexr calibrate: name a sensor (gyro, mag, accel) or the subcommand camera or "
                   "force\n";
      throw CLI::RuntimeError(4);
    }
    run_calibrate(*options);
  }));
}

}  // namespace cubexr::tools

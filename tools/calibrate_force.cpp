// `cubexr calibrate force`: calibrate the cube's FSR channels with known loads, fit each
// channel's power law R = k F^-n (core/force/fsr_calibration.hpp) and save it in the "force"
// section of the device's calibration file ($XDG_DATA_HOME/cubexr/devices/<id>.json).
//
// Live (a real or simulated cube through protocol::DeviceClient): for each channel and each
// weight it asks on stderr to place the weight, then
//  * with a terminal on stdin: waits for Enter, then records until the channel's voltage has been
//    stable for --seconds-per-weight;
//  * otherwise (or --no-prompt): waits until the voltage has been stable for --seconds-per-weight
//    at a level different from the previous weight's (the weight has been changed and settled).
// "Stable": max - min of the voltage over the window within max(20 mV, 2 % of its mean)
// (tools/calibration/stable_window.hpp). The window's mean voltage is converted to a resistance
// with the divider the device reports (hello supply_mv, divider_ohm). The steps, the stable
// detection and the fits are tools/calibration's ForceCalibrationRun (the studio runs the same);
// this file reads the samples, prompts, prints the figures and saves (--plot: the fit as PNG).
//
// Offline: --input FILE.csv with columns force_n, channel, volts (one recorded reading a row,
// header required), converted with --supply-v / --divider-ohm.
//
// Exit codes (tools/commands.hpp): 0 saved; 1 not enough data (a fit failed, no stable reading,
// no samples); 2 device not found or not answering; 3 bound to another host; 4 bad arguments,
// unreadable input or calibration file.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/force/force_calibration_file.hpp"
#include "core/force/fsr_divider.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/plot/png_writer.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/device_id.hpp"
#include "tools/calibration/force_calibration_run.hpp"
#include "tools/calibration/text_format.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"

namespace cubexr::tools {
namespace {

using calibration::ForceCalibrationRun;
using calibration::formatted;
using Reading = ForceCalibrationRun::Reading;

struct CalibrateForceOptions {
  std::string device;
  std::vector<double> weights_n;
  std::string channel = "all";
  double seconds_per_weight = 3.0;
  std::string out;
  std::string input;
  std::string plot;
  double supply_v = 3.3;
  double divider_ohm = 10e3;
  bool no_prompt = false;
  std::vector<std::string> targets;
  bool only_targets = false;
  double connect_timeout_s = 3.0;
};

std::vector<int> selected_channels(const std::string& channel) {
  if (channel == "all") return {0, 1, 2};
  if (channel == "0" || channel == "1" || channel == "2") return {channel[0] - '0'};
  fail(4, "--channel " + channel + ": expected 0, 1, 2 or all");
}

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return {};
  return text.substr(begin, text.find_last_not_of(" \t\r") - begin + 1);
}

std::vector<Reading> read_input(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(4, path + ": cannot open for reading");
  std::string line;
  int line_number = 0;
  std::map<std::string, std::size_t> columns;
  std::vector<Reading> readings;
  while (std::getline(in, line)) {
    ++line_number;
    if (trim(line).empty()) continue;
    std::vector<std::string> cells;
    std::stringstream split(line);
    for (std::string cell; std::getline(split, cell, ',');) cells.push_back(trim(cell));
    if (columns.empty()) {
      for (std::size_t i = 0; i < cells.size(); ++i) columns[cells[i]] = i;
      for (const char* name : {"force_n", "channel", "volts"}) {
        if (columns.count(name) == 0) {
          fail(4, path + ":" + std::to_string(line_number) + ": header: expected a column '" +
                      name + "' (columns force_n,channel,volts)");
        }
      }
      continue;
    }
    const auto cell = [&](const char* name) -> double {
      const std::size_t index = columns[name];
      const std::string where =
          path + ":" + std::to_string(line_number) + ": column '" + name + "'";
      if (index >= cells.size()) fail(4, where + ": missing");
      std::size_t used = 0;
      double value = 0;
      try {
        value = std::stod(cells[index], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cells[index].size() || !std::isfinite(value)) {
        fail(4, where + ": expected a number, got '" + cells[index] + "'");
      }
      return value;
    };
    Reading r;
    r.force_n = cell("force_n");
    const double channel = cell("channel");
    r.volts = cell("volts");
    if (channel != std::floor(channel) || channel < 0 || channel > 2) {
      fail(4, path + ":" + std::to_string(line_number) + ": column 'channel': expected 0, 1 or 2");
    }
    if (r.force_n < 0) {
      fail(4, path + ":" + std::to_string(line_number) + ": column 'force_n': expected >= 0 N");
    }
    if (r.volts < 0) {
      fail(4, path + ":" + std::to_string(line_number) + ": column 'volts': expected >= 0 V");
    }
    r.channel = static_cast<int>(channel);
    readings.push_back(r);
  }
  if (columns.empty()) fail(4, path + ": empty (expected a header force_n,channel,volts)");
  return readings;
}

std::unique_ptr<protocol::DeviceClient> connect(const CalibrateForceOptions& o,
                                                std::string& device_id,
                                                force::FsrDivider::Params& divider) {
  std::unique_ptr<protocol::DeviceClient> client =
      connect_device("calibrate force", o.device, o.targets, o.only_targets, o.connect_timeout_s);
  const protocol::DeviceInfo info = client->stats().device;
  if (!info.id.empty()) device_id = info.id;  // the file is named by the id the device reports
  divider = force::divider_params_from_hello(info.hello.supply_mv, info.hello.divider_ohm);
  client->start(protocol::StreamMode::kNormal);
  return client;
}

int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Records the current step of `run`: prompts, waits for Enter (interactive), then feeds the
// samples until the run has taken the step's reading.
void record_step(protocol::DeviceClient& client, ForceCalibrationRun& run, bool interactive) {
  const std::size_t step = run.progress().step;
  std::cerr << run.current_step()->prompt
            << (interactive ? ", press Enter" : "; waiting for a stable reading") << std::endl;
  if (interactive) {
    std::string line;
    if (!std::getline(std::cin, line)) fail(1, "stdin closed before the weight was placed");
    run.confirm();
  }
  protocol::ForceSample sample;
  while (client.pop_force(sample)) {
  }  // readings from before the weight was placed
  int64_t last_sample_wall_ns = 0;
  while (!interrupted()) {
    if (!client.pop_force(sample)) {
      const int64_t now_ns = steady_now_ns();
      if (last_sample_wall_ns == 0) last_sample_wall_ns = now_ns;
      if (now_ns - last_sample_wall_ns > 5'000'000'000) fail(1, "no force samples for 5 s");
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    last_sample_wall_ns = steady_now_ns();
    const calibration::Progress& p = run.add(sample);
    if (!p.event.empty()) std::cerr << p.event << std::endl;
    if (p.time_up) fail(1, run.failure());
    if (p.step != step) return;
  }
  fail(1, "interrupted");
}

std::unique_ptr<ForceCalibrationRun> record_live(const CalibrateForceOptions& o,
                                                 ForceCalibrationRun::Params params,
                                                 std::string& device_id) {
  std::unique_ptr<protocol::DeviceClient> client = connect(o, device_id, params.divider);
  install_interrupt_handler();
  params.wait_for_confirm = !o.no_prompt && ::isatty(::fileno(stdin)) != 0;
  std::unique_ptr<ForceCalibrationRun> run;
  try {
    try {
      run = std::make_unique<ForceCalibrationRun>(params);
    } catch (const std::invalid_argument& error) {
      fail(4, error.what());
    }
    while (run->current_step() != nullptr) record_step(*client, *run, params.wait_for_confirm);
  } catch (...) {
    client->stop();
    throw;
  }
  client->stop();
  return run;
}

void run(const CalibrateForceOptions& o) {
  if (o.device.empty() && o.out.empty()) {
    fail(4, "--device ID (or --out FILE.json) is needed to name the calibration file");
  }
  if (o.input.empty() && o.weights_n.empty())
    fail(4, "--weights-n W1,W2,... is needed (or --input FILE.csv)");
  for (const double w : o.weights_n) {
    if (!(w >= 0.0 && std::isfinite(w)))
      fail(4, "--weights-n: expected loads >= 0 N, got " + formatted("%g", w));
  }
  ForceCalibrationRun::Params params;
  params.channels = selected_channels(o.channel);
  params.weights_n = o.weights_n;
  params.stable_s = o.seconds_per_weight;
  params.divider.vcc_v = o.supply_v;
  params.divider.r_m_ohm = o.divider_ohm;
  // A recording of some of the channels: the others are not in it.
  params.skip_missing_channels = o.channel == "all" && !o.input.empty();
  std::string device_id = o.device;
  std::unique_ptr<ForceCalibrationRun> run;
  if (o.input.empty()) {
    run = record_live(o, params, device_id);
  } else {
    const std::vector<Reading> readings = read_input(o.input);
    try {
      run = std::make_unique<ForceCalibrationRun>(params);
    } catch (const std::exception& error) {
      fail(4, error.what());
    }
    for (const Reading& r : readings) run->add_recorded(r);
  }

  std::filesystem::path out;
  try {
    out = o.out.empty() ? imu::calibration_file_path(protocol::canonical_device_id(device_id))
                        : std::filesystem::path(o.out);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  imu::ImuCalibration file;
  force::ForceCalibration calibration;
  if (std::filesystem::exists(out)) {
    try {
      file = imu::load_calibration(out);  // keep the other sections and channels
      calibration = force::force_calibration_of(file, out.string());
    } catch (const imu::CalibrationFileError& error) {
      fail(4, std::string(error.what()) + " (fix or remove it)");
    }
  }
  if (!device_id.empty()) file.device_id = protocol::canonical_device_id(device_id);

  if (params.skip_missing_channels && run->readings().empty()) {
    fail(1, o.input + ": no readings of channels 0..2");
  }
  const calibration::Result result = run->finish(calibration);
  for (const std::string& line : result.lines) std::cout << line << "\n";
  if (!result.ok) fail(1, result.error);
  try {
    force::set_force_calibration(file, calibration);
    imu::save_calibration(out, file);
    if (!o.plot.empty()) plot::write_png(o.plot, result.plot);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }
  std::cout << "saved " << out.string() << "\n";
}

}  // namespace

void register_calibrate_force(CLI::App& calibrate) {
  auto o = std::make_shared<CalibrateForceOptions>();
  CLI::App* cmd =
      calibrate.add_subcommand("force", "Calibrate the FSR force channels with known loads");
  cmd->add_option("--device", o->device, "Device id (or HOST:PORT) to stream from; names the file");
  cmd->add_option("--weights-n", o->weights_n,
                  "Loads to place, in newtons (0 = unloaded), e.g. 0,2,5,10")
      ->delimiter(',');
  cmd->add_option("--channel", o->channel, "Channel to calibrate: 0, 1, 2 or all")
      ->capture_default_str();
  cmd->add_option("--seconds-per-weight", o->seconds_per_weight,
                  "Live: seconds of stable reading per weight")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--out", o->out,
                  "Calibration file (default: $XDG_DATA_HOME/cubexr/devices/<id>.json)");
  cmd->add_option("--input", o->input,
                  "Recorded readings (CSV: force_n,channel,volts) instead of a live cube")
      ->check(CLI::ExistingFile);
  cmd->add_option("--plot", o->plot, "PNG plot of the fits (resistance vs load, log-log)");
  cmd->add_option("--supply-v", o->supply_v, "--input: the divider supply V_cc")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--divider-ohm", o->divider_ohm, "--input: the divider resistor R_M")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-prompt", o->no_prompt,
                "Live: do not wait for Enter; take each stable new reading");
  cmd->add_option("--target", o->targets, "Extra discovery target HOST:PORT");
  cmd->add_flag("--only-targets", o->only_targets, "Discover only at --target");
  cmd->add_option("--connect-timeout", o->connect_timeout_s, "Seconds to find and bind the device")
      ->capture_default_str();
  cmd->callback(command_callback("calibrate force", [o] { run(*o); }));
}

}  // namespace cubexr::tools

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
// "Stable": max - min of the voltage over the window within max(20 mV, 2 % of its mean) — ~6 LSB
// of the A0 input, wider than its noise, narrower than the step between two calibration loads.
// The window's mean voltage is converted to a resistance with the divider the device reports
// (hello supply_mv, divider_ohm). The voltage is averaged rather than the resistance because the
// ADC noise is additive in volts and R(V) is convex: a mean of resistances is biased high.
//
// Offline: --input FILE.csv with columns force_n, channel, volts (one recorded reading a row,
// header required), converted with --supply-v / --divider-ohm.
//
// Exit codes (tools/commands.hpp): 0 saved; 1 not enough data (a fit failed, no stable reading,
// no samples); 2 device not found or not answering; 3 bound to another host; 4 bad arguments,
// unreadable input or calibration file.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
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
#include "core/force/fsr_calibration.hpp"
#include "core/force/fsr_divider.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/protocol/device_client.hpp"
#include "core/protocol/device_id.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"

namespace cubexr::tools {
namespace {

// A weight that never settles (or is never placed) gives up after this long.
constexpr double kWeightTimeoutS = 120.0;

struct CalibrateForceOptions {
  std::string device;
  std::vector<double> weights_n;
  std::string channel = "all";
  double seconds_per_weight = 3.0;
  std::string out;
  std::string input;
  double supply_v = 3.3;
  double divider_ohm = 10e3;
  bool no_prompt = false;
  std::vector<std::string> targets;
  bool only_targets = false;
  double connect_timeout_s = 3.0;
};

// One averaged reading of one channel under one load.
struct Reading {
  int channel = 0;
  double force_n = 0;
  double volts = 0;
};

[[noreturn]] void fail(int code, const std::string& message) {
  std::cerr << "cubexr calibrate force: " << message << "\n";
  throw CLI::RuntimeError(code);
}

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

// "A4:CF:12:F0:E1:D2" and "a4cf12f0e1d2" name the same file (as cmd_calibrate.cpp).
std::string file_id(const std::string& device_id) {
  const std::optional<uint64_t> id = protocol::parse_device_id(device_id);
  return id ? protocol::format_device_id(*id) : device_id;
}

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

// The voltage of one channel over a sliding window of `seconds`.
class StableWindow {
 public:
  explicit StableWindow(double seconds) : seconds_(seconds) {}
  void clear() { samples_.clear(); }
  void add(int64_t t_ns, double volts) {
    samples_.emplace_back(t_ns, volts);
    const auto span_ns = static_cast<int64_t>(seconds_ * 1e9);
    // Keep one sample at or before t - span so the window covers the whole span.
    while (samples_.size() > 2 && samples_[1].first <= t_ns - span_ns) samples_.pop_front();
  }
  bool full() const {
    return samples_.size() >= 2 &&
           samples_.back().first - samples_.front().first >= static_cast<int64_t>(seconds_ * 1e9);
  }
  double mean() const {
    double sum = 0;
    for (const auto& s : samples_) sum += s.second;
    return samples_.empty() ? 0.0 : sum / static_cast<double>(samples_.size());
  }
  static double tolerance(double level_v) { return std::max(0.02, 0.02 * level_v); }
  bool stable() const {
    if (!full()) return false;
    double lo = samples_.front().second, hi = lo;
    for (const auto& s : samples_) {
      lo = std::min(lo, s.second);
      hi = std::max(hi, s.second);
    }
    return hi - lo <= tolerance(mean());
  }

 private:
  double seconds_;
  std::deque<std::pair<int64_t, double>> samples_;
};

std::unique_ptr<protocol::DeviceClient> connect(const CalibrateForceOptions& o,
                                                std::string& device_id,
                                                force::FsrDivider::Params& divider) {
  std::unique_ptr<protocol::DeviceClient> client = connect_device(
      "calibrate force", o.device, o.targets, o.only_targets, o.connect_timeout_s);
  const protocol::DeviceInfo info = client->stats().device;
  if (!info.id.empty()) device_id = info.id;  // the file is named by the id the device reports
  divider = force::divider_params_from_hello(info.hello.supply_mv, info.hello.divider_ohm);
  client->start(protocol::StreamMode::kNormal);
  return client;
}

// Records one stable reading of `channel` under the weight just placed.
double record_weight(protocol::DeviceClient& client, const CalibrateForceOptions& o, int channel,
                     double weight_n, bool interactive, std::optional<double> previous_v) {
  std::cerr << "place " << format("%g", weight_n) << " N on channel " << channel
            << (interactive ? ", press Enter" : "; waiting for a stable reading") << std::endl;
  if (interactive) {
    std::string line;
    if (!std::getline(std::cin, line)) fail(1, "stdin closed before the weight was placed");
  }
  protocol::ForceSample sample;
  while (client.pop_force(sample)) {
  }  // readings from before the weight was placed
  StableWindow window(o.seconds_per_weight);
  const auto start = std::chrono::steady_clock::now();
  int64_t last_sample_wall_ns = 0;
  while (!interrupted()) {
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed_s > kWeightTimeoutS) {
      fail(1, "channel " + std::to_string(channel) + ", " + format("%g", weight_n) +
                  " N: no stable reading within " + format("%g", kWeightTimeoutS) + " s");
    }
    if (!client.pop_force(sample)) {
      const int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::steady_clock::now().time_since_epoch())
                                 .count();
      if (last_sample_wall_ns == 0) last_sample_wall_ns = now_ns;
      if (now_ns - last_sample_wall_ns > 5'000'000'000) fail(1, "no force samples for 5 s");
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    last_sample_wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::steady_clock::now().time_since_epoch())
                              .count();
    if (sample.channel != channel || !std::isfinite(sample.volts)) continue;
    window.add(sample.host_time_ns, sample.volts);
    if (!window.stable()) continue;
    const double mean = window.mean();
    // Non-interactive: the previous weight's level is still "stable"; wait for the change.
    if (!interactive && previous_v &&
        std::abs(mean - *previous_v) <= StableWindow::tolerance(std::max(mean, *previous_v))) {
      continue;
    }
    std::cerr << "  channel " << channel << ", " << format("%g", weight_n)
              << " N: " << format("%.4f", mean) << " V" << std::endl;
    return mean;
  }
  fail(1, "interrupted");
}

std::vector<Reading> record_live(const CalibrateForceOptions& o, const std::vector<int>& channels,
                                 std::string& device_id, force::FsrDivider::Params& divider) {
  std::unique_ptr<protocol::DeviceClient> client = connect(o, device_id, divider);
  install_interrupt_handler();
  const bool interactive = !o.no_prompt && ::isatty(::fileno(stdin)) != 0;
  std::vector<Reading> readings;
  try {
    for (const int channel : channels) {
      std::optional<double> previous_v;
      std::optional<double> previous_weight;
      for (const double weight : o.weights_n) {
        // The same weight twice in a row is a repeat: its level need not change.
        if (previous_weight && *previous_weight == weight) previous_v.reset();
        const double v = record_weight(*client, o, channel, weight, interactive, previous_v);
        readings.push_back(Reading{channel, weight, v});
        previous_v = v;
        previous_weight = weight;
      }
      if (channels.size() > 1)
        std::cerr << "remove the weight from channel " << channel << std::endl;
    }
  } catch (...) {
    client->stop();
    throw;
  }
  client->stop();
  return readings;
}

void print_fit(int channel, const force::FsrFit& fit, const force::FsrDivider& divider,
               const std::vector<Reading>& readings) {
  std::cout << "channel " << channel << ": k = " << format("%.1f", fit.params.k_ohm)
            << " Ohm (R at 1 N), n = " << format("%.4f", fit.params.exponent) << ", zero above "
            << format("%.0f", fit.params.zero_ohm) << " Ohm, residual "
            << format("%.4f", fit.residual) << " (rms ln R, " << fit.points << " readings, "
            << fit.forces << " loads)\n";
  const force::FsrCalibration model(fit.params);
  for (const Reading& r : readings) {
    if (r.channel != channel) continue;
    const double resistance = divider.resistance_ohm(r.volts);
    const double f = model.force_n(resistance);
    std::cout << "  load " << format("%7.3f", r.force_n) << " N: " << format("%.4f", r.volts)
              << " V, "
              << (std::isinf(resistance) ? std::string("open") : format("%.0f Ohm", resistance))
              << " -> " << format("%7.3f", f) << " N";
    if (r.force_n > 0)
      std::cout << " (" << format("%+.1f", 100.0 * (f - r.force_n) / r.force_n) << " %)";
    std::cout << "\n";
  }
}

void run(const CalibrateForceOptions& o) {
  if (o.device.empty() && o.out.empty()) {
    fail(4, "--device ID (or --out FILE.json) is needed to name the calibration file");
  }
  if (o.input.empty() && o.weights_n.empty())
    fail(4, "--weights-n W1,W2,... is needed (or --input FILE.csv)");
  for (const double w : o.weights_n) {
    if (!(w >= 0.0 && std::isfinite(w)))
      fail(4, "--weights-n: expected loads >= 0 N, got " + format("%g", w));
  }
  const std::vector<int> channels = selected_channels(o.channel);
  std::string device_id = o.device;
  force::FsrDivider::Params divider_params;
  divider_params.vcc_v = o.supply_v;
  divider_params.r_m_ohm = o.divider_ohm;
  std::vector<Reading> readings;
  if (o.input.empty()) {
    readings = record_live(o, channels, device_id, divider_params);
  } else {
    readings = read_input(o.input);
  }
  std::optional<force::FsrDivider> divider;
  try {
    divider.emplace(divider_params);
  } catch (const std::exception& error) {
    fail(4, error.what());
  }

  std::filesystem::path out;
  try {
    out = o.out.empty() ? imu::calibration_file_path(file_id(device_id))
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
  if (!device_id.empty()) file.device_id = file_id(device_id);

  int fitted = 0;
  for (const int channel : channels) {
    std::vector<force::FsrCalibrationPoint> points;
    for (const Reading& r : readings) {
      if (r.channel == channel) points.push_back({r.force_n, divider->resistance_ohm(r.volts)});
    }
    if (points.empty()) {
      if (o.channel == "all" && !o.input.empty()) continue;  // not in this recording
      fail(1, "channel " + std::to_string(channel) + ": no readings");
    }
    force::FsrFit fit;
    try {
      fit = force::fit_fsr_calibration(points);
    } catch (const force::FsrFitError& error) {
      fail(1, "channel " + std::to_string(channel) + ": " + error.what());
    }
    print_fit(channel, fit, *divider, readings);
    calibration.channels[static_cast<std::size_t>(channel)] =
        force::ForceChannelCalibration{fit.params, fit.residual};
    ++fitted;
  }
  if (fitted == 0) fail(1, o.input + ": no readings of channels 0..2");
  try {
    force::set_force_calibration(file, calibration);
    imu::save_calibration(out, file);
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
  cmd->callback([o] { run(*o); });
}

}  // namespace cubexr::tools

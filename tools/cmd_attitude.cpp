// `cubexr attitude`: runs an attitude filter over an IMU recording (the CSV columns of the BROAD
// sample, core/imu/imu_csv.hpp) and writes the orientation of the IMU frame in the ENU earth
// frame, q_E_I, one row per input row (the first row included: it initialises the filter).
//
// A step in t_s longer than the filter accepts (a gap in the recording) restarts the filter.
//
// Exit codes: 0 success; 1 the input has no samples, or most of its rows were rejected (the
// output is written); 4 bad arguments, an unreadable or malformed input (a folder, a UTF-8
// byte-order mark, a needed column without a finite value), a bad --params file or an
// unwritable output.
#include <json/reader.h>
#include <json/value.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "core/imu/attitude_filter.hpp"
#include "core/imu/filter_runner.hpp"
#include "core/imu/imu_csv.hpp"
#include "core/imu/sensor_delay.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
namespace {

constexpr int kExitMostRowsRejected = 1;
// Every filter's default max_dt_s (core/imu/mahony.hpp, madgwick.hpp, cubexr_filter.cpp).
constexpr double kFilterMaxStep_s = 1.0;
constexpr int kGapsListed = 5;

struct AttitudeOptions {
  std::string input;
  std::string output;
  std::string filter;
  bool no_mag = false;
  std::string params_path;
  double sensor_delay_ms = 0.0;
};

Json::Value read_params(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(kExitBadInput, "cannot open --params file " + path);
  Json::CharReaderBuilder builder;
  builder["allowComments"] = true;
  builder["failIfExtra"] = true;
  Json::Value root;
  std::string errors;
  if (!Json::parseFromStream(builder, in, &root, &errors)) {
    fail(kExitBadInput, path + ": not valid JSON: " + errors);
  }
  if (!root.isObject()) fail(kExitBadInput, path + ": expected a JSON object of parameters");
  return root;
}

// A folder or a device is not a recording, and a UTF-8 byte-order mark hides the first column's
// name (the header then seems to lack t_s): say so rather than "missing column 't_s'".
void check_input_file(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) return;  // read_imu_csv names it: cannot open
  if (!std::filesystem::is_regular_file(status)) {
    fail(kExitBadInput,
         "--input " + path + ": not a regular file (" +
             (std::filesystem::is_directory(status) ? "a folder" : "a device or pipe") +
             "); give a CSV recording");
  }
  std::ifstream in(path, std::ios::binary);
  char start[3] = {};
  in.read(start, sizeof start);
  if (in.gcount() == 3 && start[0] == '\xEF' && start[1] == '\xBB' && start[2] == '\xBF') {
    fail(kExitBadInput, "--input " + path +
                            ": starts with a UTF-8 byte-order mark (bytes EF BB BF, as some "
                            "spreadsheets save CSV); save it as plain UTF-8 or ASCII CSV");
  }
}

// A column the filter needs with no finite value in any row is a broken export, not a few bad
// samples: every row would be rejected.
void require_finite_columns(const std::string& path, const std::vector<imu::ImuCsvRow>& rows,
                            bool uses_magnetometer) {
  struct Column {
    const char* name;
    Eigen::Vector3d imu::ImuCsvRow::*field;
    const char* advice;
  };
  std::vector<Column> columns = {{"gyr", &imu::ImuCsvRow::gyr_rad_s, ""},
                                 {"acc", &imu::ImuCsvRow::acc_m_s2, ""}};
  if (uses_magnetometer) columns.push_back({"mag", &imu::ImuCsvRow::mag_uT, " (or use --no-mag)"});
  for (const Column& column : columns) {
    for (int axis = 0; axis < 3; ++axis) {
      const bool any_finite = std::any_of(rows.begin(), rows.end(), [&](const imu::ImuCsvRow& r) {
        return std::isfinite((r.*column.field)[axis]);
      });
      if (!any_finite) {
        fail(kExitBadInput, path + ": column '" + column.name + "_" + "xyz"[axis] +
                                "' has no finite value in its " + std::to_string(rows.size()) +
                                " rows (all NaN or infinite)" + column.advice);
      }
    }
  }
}

// The filters refuse a step longer than their max_dt_s (1 s unless --params sets it): across a
// gap in the recording every later row would be refused. The filter restarts after each gap
// instead (its first samples initialise it again), so the rows after it are estimated.
imu::FilterRun run_between_gaps(imu::AttitudeFilter& filter,
                                const std::vector<imu::ImuCsvRow>& rows,
                                const imu::FilterRunOptions& options, double max_step_s,
                                const std::string& path) {
  imu::FilterRun run;
  run.q_E_I.reserve(rows.size());
  std::size_t begin = 0;
  int gaps_reported = 0;
  while (begin < rows.size()) {
    std::size_t end = begin + 1;
    while (end < rows.size() && !(rows[end].t_s - rows[end - 1].t_s > max_step_s)) ++end;
    filter.reset();
    const std::vector<imu::ImuCsvRow> segment(rows.begin() + static_cast<std::ptrdiff_t>(begin),
                                              rows.begin() + static_cast<std::ptrdiff_t>(end));
    const imu::FilterRun part = imu::run_attitude_filter(filter, segment, options);
    run.q_E_I.insert(run.q_E_I.end(), part.q_E_I.begin(), part.q_E_I.end());
    run.rejected_rows += part.rejected_rows;
    if (end < rows.size() && ++gaps_reported <= kGapsListed) {
      std::cerr << "cubexr attitude: " << path << ": t_s jumps by "
                << rows[end].t_s - rows[end - 1].t_s << " s from data row " << end << " to "
                << end + 1 << " (t_s " << rows[end - 1].t_s << " -> " << rows[end].t_s
                << "): the filter restarts there\n";
    }
    begin = end;
  }
  if (gaps_reported > kGapsListed) {
    std::cerr << "cubexr attitude: " << path << ": " << gaps_reported
              << " gaps in t_s in all; the filter restarts at each\n";
  }
  return run;
}

// A few bad rows repeat the previous orientation; an output that is mostly repetition is a
// failure, though it is written (it still says which rows were estimated).
void report_rejected_rows(const std::string& path, std::size_t rejected, std::size_t total) {
  if (rejected == 0) return;
  std::cerr << "cubexr attitude: " << path << ": " << rejected << " of " << total
            << " rows rejected (a non-finite gyr/acc value, or t_s not after the previous "
               "accepted row); their rows repeat the previous orientation\n";
  if (2 * rejected > total) {
    fail(kExitMostRowsRejected,
         path +
             ": most rows were rejected: the output is not an estimate (check t_s and the "
             "gyr/acc columns)");
  }
}

void run_attitude(const AttitudeOptions& o) {
  Json::Value params;
  const bool has_params = !o.params_path.empty();
  if (has_params) params = read_params(o.params_path);

  std::unique_ptr<imu::AttitudeFilter> filter;
  try {
    filter = imu::make_attitude_filter(o.filter, !o.no_mag, has_params ? &params : nullptr);
  } catch (const std::invalid_argument& e) {
    fail(kExitBadInput, (has_params ? o.params_path + ": " : std::string()) + e.what());
  }

  check_input_file(o.input);
  std::vector<imu::ImuCsvRow> rows;
  try {
    rows = imu::read_imu_csv(o.input);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("cannot read --input: ") + e.what());
  }
  if (rows.empty()) fail(kExitNoSamples, o.input + ": no samples");
  require_finite_columns(o.input, rows, filter->uses_magnetometer());

  imu::FilterRunOptions run_options;
  run_options.sensor_delay_s = o.sensor_delay_ms * 1e-3;
  const double max_step_s = has_params && params["max_dt_s"].isNumeric()
                                ? params["max_dt_s"].asDouble()
                                : kFilterMaxStep_s;
  const imu::FilterRun run = run_between_gaps(*filter, rows, run_options, max_step_s, o.input);
  std::vector<double> t_s;
  t_s.reserve(rows.size());
  for (const imu::ImuCsvRow& row : rows) t_s.push_back(row.t_s);
  try {
    imu::write_attitude_csv(o.output, t_s, run.q_E_I);
  } catch (const std::exception& e) {
    fail(kExitBadInput, std::string("cannot write --output: ") + e.what());
  }
  report_rejected_rows(o.input, run.rejected_rows, rows.size());
}

}  // namespace

void register_attitude(CLI::App& app) {
  auto options = std::make_shared<AttitudeOptions>();
  const std::vector<std::string>& names = imu::attitude_filter_names();
  options->filter = names.front();
  CLI::App* cmd = app.add_subcommand(
      "attitude", "Estimate the orientation (q_E_I, ENU) of an IMU recording (CSV) with a filter");
  cmd->add_option("--input", options->input,
                  "CSV with t_s, gyr_* (rad/s), acc_* (m/s^2), mag_* (uT) columns")
      ->required();
  cmd->add_option("--output", options->output, "CSV to write: t_s,qw,qx,qy,qz")->required();
  cmd->add_option("--filter", options->filter, "Attitude filter")
      ->check(CLI::IsMember(names))
      ->capture_default_str();
  cmd->add_flag("--no-mag", options->no_mag, "6-axis: ignore the magnetometer (heading drifts)");
  cmd->add_option("--params", options->params_path,
                  "JSON object overriding the filter's parameters");
  options->sensor_delay_ms = imu::kCubeGyroDelay_s * 1e3;
  cmd->add_option("--sensor-delay-ms", options->sensor_delay_ms,
                  "The IMU's low-pass group delay, compensated by predicting each orientation "
                  "that far ahead (default: the cube's MPU-9250 at DLPF_CFG 1; 0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->callback(command_callback("attitude", [options] { run_attitude(*options); }));
}

}  // namespace cubexr::tools

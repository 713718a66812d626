// `cubexr calibrate force --input FILE.csv` in-process: a recording of loads on simulated
// sensors, fitted and saved into the device file under a temporary XDG_DATA_HOME.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "core/force/force_calibration_file.hpp"
#include "core/force/fsr_divider.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/sim/fsr_model.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::tools {
void register_calibrate(CLI::App& app);
}

namespace cubexr::force {
namespace {

int run(const std::vector<std::string>& args, std::string* err = nullptr,
        std::string* out = nullptr) {
  return cubexr::testing::run_cli_command(tools::register_calibrate, "calibrate", args, err, out);
}

// Three simulated sensors (seeds 1..3), each loaded with `loads`, 3 readings per load.
void write_recording(const std::string& path, const std::vector<double>& loads,
                     std::vector<sim::FsrModel>& sensors) {
  std::ofstream out(path);
  out << "force_n,channel,volts\n";
  for (int c = 0; c < 3; ++c) {
    sensors.emplace_back(sim::FsrModel::Params{}, static_cast<uint64_t>(c + 1));
    for (const double f : loads) {
      for (int i = 0; i < 3; ++i) {
        char line[96];
        std::snprintf(line, sizeof line, "%g,%d,%.6f\n", f, c, sensors.back().voltage_v(f));
        out << line;
      }
    }
  }
}

TEST(CalibrateForceCli, OfflineFitWritesTheDeviceFile) {
  const cubexr::testing::TempDir dir("cubexr_calibrate_force");
  ::setenv("XDG_DATA_HOME", dir.path().c_str(), 1);
  std::vector<sim::FsrModel> sensors;
  write_recording(dir.file("loads.csv"), {0, 2, 5, 10}, sensors);
  {
    // An existing file with an IMU section: kept.
    imu::ImuCalibration existing;
    existing.has_gyro = true;
    imu::save_calibration(imu::calibration_file_path("a4cf12f0e1d2"), existing);
  }
  std::string err, out;
  const int code =
      run({"force", "--device", "A4:CF:12:F0:E1:D2", "--input", dir.file("loads.csv")}, &err, &out);
  ASSERT_EQ(code, 0) << err;
  const std::filesystem::path file = dir.path() / "cubexr" / "devices" / "a4cf12f0e1d2.json";
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_TRUE(imu::load_calibration(file).has_gyro);
  EXPECT_EQ(imu::load_calibration(file).device_id, "a4cf12f0e1d2");
  const ForceCalibration cal = load_force_calibration(file);
  for (int c = 0; c < 3; ++c) {
    ASSERT_TRUE(cal.channels[static_cast<std::size_t>(c)].has_value()) << c;
    const ForceChannelCalibration& ch = *cal.channels[static_cast<std::size_t>(c)];
    // 6-digit volts in the CSV: k to 0.1 %, n to 0.002.
    EXPECT_NEAR(ch.params.k_ohm / sensors[static_cast<std::size_t>(c)].k_ohm(), 1.0, 1e-3) << c;
    EXPECT_NEAR(ch.params.exponent, sim::FsrModel::Params{}.exponent, 2e-3) << c;
    EXPECT_LT(ch.residual, 1e-3);
  }
  EXPECT_NE(out.find("channel 2: k = "), std::string::npos) << out;
  EXPECT_NE(out.find("saved "), std::string::npos) << out;

  // Re-fitting one channel keeps the others.
  std::vector<sim::FsrModel> more;
  write_recording(dir.file("ch1.csv"), {1, 4, 8}, more);
  ASSERT_EQ(
      run({"force", "--device", "a4cf12f0e1d2", "--input", dir.file("ch1.csv"), "--channel", "1"},
          &err, &out),
      0)
      << err;
  const ForceCalibration after = load_force_calibration(file);
  EXPECT_EQ(after.channels[0]->params.k_ohm, cal.channels[0]->params.k_ohm);
  EXPECT_NE(after.channels[1]->params.k_ohm, cal.channels[1]->params.k_ohm);  // 3 loads now
  EXPECT_NEAR(after.channels[1]->params.k_ohm / more[1].k_ohm(), 1.0, 1e-3);
}

TEST(CalibrateForceCli, ErrorsAndExitCodes) {
  const cubexr::testing::TempDir dir("cubexr_calibrate_force_errors");
  ::setenv("XDG_DATA_HOME", dir.path().c_str(), 1);
  std::string err;
  // One load only: not enough to fit (exit 1), nothing written.
  std::vector<sim::FsrModel> sensors;
  write_recording(dir.file("one.csv"), {0, 5}, sensors);
  EXPECT_EQ(run({"force", "--device", "abc", "--input", dir.file("one.csv")}, &err), 1);
  EXPECT_NE(err.find("at least 2"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "cubexr" / "devices" / "abc.json"));
  // A bad cell names file, line and column (exit 4).
  std::ofstream(dir.file("bad.csv")) << "force_n,channel,volts\n2,0,1.5\n5,0,abc\n";
  EXPECT_EQ(run({"force", "--out", dir.file("o.json"), "--input", dir.file("bad.csv")}, &err), 4);
  EXPECT_NE(err.find("bad.csv:3: column 'volts'"), std::string::npos) << err;
  std::ofstream(dir.file("header.csv")) << "force,channel,volts\n2,0,1.5\n";
  EXPECT_EQ(run({"force", "--out", dir.file("o.json"), "--input", dir.file("header.csv")}, &err),
            4);
  EXPECT_NE(err.find("column 'force_n'"), std::string::npos) << err;
  // No file name.
  EXPECT_EQ(run({"force", "--input", dir.file("one.csv")}, &err), 4);
  // A broken force section in the existing file is not overwritten.
  std::ofstream(dir.file("broken.json")) << R"({"version": 1, "force": {"channels": 1}})";
  write_recording(dir.file("good.csv"), {2, 5, 10}, sensors);
  EXPECT_EQ(run({"force", "--out", dir.file("broken.json"), "--input", dir.file("good.csv")}, &err),
            4);
  EXPECT_NE(err.find("force.channels"), std::string::npos) << err;
  // Bad --channel.
  EXPECT_EQ(
      run({"force", "--out", dir.file("o.json"), "--input", dir.file("good.csv"), "--channel", "5"},
          &err),
      4);
}

}  // namespace
}  // namespace cubexr::force

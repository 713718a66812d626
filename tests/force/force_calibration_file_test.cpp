// The "force" section of the per-device calibration file: round trip through the IMU store,
// errors naming the file and the key.
#include "core/force/force_calibration_file.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/imu/calibration_store.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::force {
namespace {

ForceCalibration example() {
  ForceCalibration cal;
  ForceChannelCalibration c0;
  c0.params.k_ohm = 7012.345678901234;
  c0.params.exponent = 0.8612345678901;
  c0.params.zero_ohm = 84123.5;
  c0.residual = 0.0123;
  cal.channels[0] = c0;
  ForceChannelCalibration c2;
  c2.params.k_ohm = 6500.0;
  c2.params.exponent = 0.9;
  c2.params.zero_ohm = 70000.0;
  c2.residual = 0.0;
  cal.channels[2] = c2;
  return cal;
}

TEST(ForceCalibrationFile, RoundTripsExactlyThroughTheDeviceFile) {
  const testing::TempDir dir("cubexr_force_file");
  imu::ImuCalibration file;
  file.device_id = "a4cf12f0e1d2";
  file.has_gyro = true;
  file.gyro_bias_rad_s = {0.01, 0.02, 0.03};
  set_force_calibration(file, example());
  const std::string path = dir.file("cube.json");
  imu::save_calibration(path, file);

  const ForceCalibration loaded = load_force_calibration(path);
  ASSERT_TRUE(loaded.channels[0].has_value());
  EXPECT_FALSE(loaded.channels[1].has_value());
  ASSERT_TRUE(loaded.channels[2].has_value());
  EXPECT_EQ(loaded.channels[0]->params.k_ohm, 7012.345678901234);
  EXPECT_EQ(loaded.channels[0]->params.exponent, 0.8612345678901);
  EXPECT_EQ(loaded.channels[0]->params.zero_ohm, 84123.5);
  EXPECT_EQ(loaded.channels[0]->residual, 0.0123);
  EXPECT_EQ(loaded.channels[2]->params.k_ohm, 6500.0);
  // The IMU sections survive alongside; the uncalibrated channel keeps the data-sheet model.
  EXPECT_TRUE(imu::load_calibration(path).has_gyro);
  const auto params = loaded.params_or_default();
  EXPECT_EQ(params[1].k_ohm, FsrCalibrationParams{}.k_ohm);
  EXPECT_EQ(params[2].exponent, 0.9);
  // Saving an IMU-only change keeps the force section as it was.
  imu::ImuCalibration again = imu::load_calibration(path);
  again.has_accel = true;
  imu::save_calibration(path, again);
  EXPECT_EQ(load_force_calibration(path).channels[0]->params.k_ohm, 7012.345678901234);
  // An empty calibration removes the section.
  set_force_calibration(again, ForceCalibration{});
  EXPECT_TRUE(again.force_json.empty());
}

void expect_error(const std::string& force_json, const std::string& key,
                  const std::string& expectation) {
  const testing::TempDir dir("cubexr_force_file_error");
  const std::string path = dir.file("bad.json");
  std::ofstream(path) << R"({"version": 1, "force": )" << force_json << "}";
  try {
    load_force_calibration(path);
    FAIL() << "expected an error for " << key;
  } catch (const imu::CalibrationFileError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("'" + key + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(expectation), std::string::npos) << message;
  }
}

TEST(ForceCalibrationFile, ErrorsNameFileKeyAndExpectation) {
  expect_error(R"([1, 2])", "force", "an object");  // (the store checks this one)
  expect_error(R"({"chanels": []})", "force.chanels", "unknown key");
  expect_error(R"({})", "force.channels", "present");
  expect_error(R"({"channels": 3})", "force.channels", "an array");
  expect_error(R"({"channels": [{"channel": 0, "k_ohm": 7000, "exponent": 0.86, "zero_ohm": 8e4,
                 "gain": 1}]})",
               "force.channels[0].gain", "unknown key");
  expect_error(
      R"({"channels": [{"channel": 4, "k_ohm": 7000, "exponent": 0.86, "zero_ohm": 8e4}]})",
      "force.channels[0].channel", "an integer 0..2");
  expect_error(R"({"channels": [{"channel": 1, "k_ohm": 7000, "exponent": 0.86, "zero_ohm": 8e4},
                                {"channel": 1, "k_ohm": 7000, "exponent": 0.86, "zero_ohm": 8e4}]})",
               "force.channels[1].channel", "appears twice");
  expect_error(
      R"({"channels": [{"channel": 0, "k_ohm": -7000, "exponent": 0.86, "zero_ohm": 8e4}]})",
      "force.channels[0].k_ohm", "a positive finite number");
  expect_error(
      R"({"channels": [{"channel": 0, "k_ohm": 7000, "exponent": "0.86", "zero_ohm": 8e4}]})",
      "force.channels[0].exponent", "a positive finite number");
  expect_error(R"({"channels": [{"channel": 0, "k_ohm": 7000, "exponent": 0.86}]})",
               "force.channels[0].zero_ohm", "present");
  expect_error(R"({"channels": [{"channel": 0, "k_ohm": 7000, "exponent": 0.86, "zero_ohm": 8e4,
                 "residual": -1}]})",
               "force.channels[0].residual", ">= 0");
}

}  // namespace
}  // namespace cubexr::force

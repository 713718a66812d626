// Per-device calibration files: round trip, errors that name file and key, apply().
#include "core/imu/calibration_store.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace cubexr::imu {
namespace {

class CalibrationStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("cubexr_calib_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path write(const std::string& name, const std::string& text) {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path) << text;
    return path;
  }

  static ImuCalibration example() {
    ImuCalibration cal;
    cal.device_id = "a4cf12f0e1d2";
    cal.has_gyro = true;
    cal.gyro_bias_rad_s = {0.01, -0.02, 0.03};
    cal.gyro_correction << 1.01, 0.002, 0, -0.001, 0.99, 0.003, 0, 0, 1.02;
    cal.has_accel = true;
    cal.accel_bias_m_s2 = {0.1, -0.2, 0.3};
    cal.accel_correction << 0.98, 0.01, 0, 0, 1.01, 0, 0.004, 0, 1.0 / 3.0;
    cal.has_mag = true;
    cal.mag_hard_iron_uT = {12.5, -30.25, 7.0};
    cal.mag_soft_iron << 1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.01;
    cal.mag_alignment_R_I_M = Eigen::Matrix3d(
        Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix());
    cal.mag_field_norm_uT = 48.0;
    cal.mag_residual_uT = 0.41;
    return cal;
  }

  std::filesystem::path dir_;
};

TEST_F(CalibrationStoreTest, PathFollowsXdgDataHome) {
  ::setenv("XDG_DATA_HOME", dir_.c_str(), 1);
  EXPECT_EQ(calibration_file_path("abc123"), dir_ / "cubexr" / "devices" / "abc123.json");
  ::setenv("XDG_DATA_HOME", "", 1);
  ::setenv("HOME", dir_.c_str(), 1);
  EXPECT_EQ(calibration_file_path("abc123"),
            dir_ / ".local" / "share" / "cubexr" / "devices" / "abc123.json");
  EXPECT_THROW(calibration_file_path("../etc"), std::invalid_argument);
  EXPECT_THROW(calibration_file_path(""), std::invalid_argument);
}

TEST_F(CalibrationStoreTest, RoundTripsExactly) {
  ::setenv("XDG_DATA_HOME", dir_.c_str(), 1);
  ImuCalibration cal = example();
  const std::filesystem::path path = calibration_file_path(cal.device_id);
  save_calibration(path, cal);
  EXPECT_FALSE(cal.saved_utc.empty());
  const ImuCalibration loaded = load_calibration(path);
  EXPECT_EQ(loaded.device_id, cal.device_id);
  EXPECT_EQ(loaded.saved_utc, cal.saved_utc);
  EXPECT_TRUE(loaded.has_gyro && loaded.has_accel && loaded.has_mag);
  EXPECT_EQ(loaded.gyro_bias_rad_s, cal.gyro_bias_rad_s);
  EXPECT_EQ(loaded.gyro_correction, cal.gyro_correction);
  EXPECT_EQ(loaded.accel_bias_m_s2, cal.accel_bias_m_s2);
  EXPECT_EQ(loaded.accel_correction, cal.accel_correction);
  EXPECT_EQ(loaded.mag_hard_iron_uT, cal.mag_hard_iron_uT);
  EXPECT_EQ(loaded.mag_soft_iron, cal.mag_soft_iron);
  EXPECT_LT((loaded.mag_alignment_R_I_M - cal.mag_alignment_R_I_M).cwiseAbs().maxCoeff(), 0.0 + 1e-300);
  EXPECT_EQ(loaded.mag_field_norm_uT, 48.0);
  EXPECT_EQ(loaded.mag_residual_uT, 0.41);
}

TEST_F(CalibrationStoreTest, SectionsAreOptional) {
  const auto path = write("gyro_only.json",
                          R"({"version": 1, "gyro": {"bias_rad_s": [0.1, 0.2, 0.3]}})");
  const ImuCalibration cal = load_calibration(path);
  EXPECT_TRUE(cal.has_gyro);
  EXPECT_FALSE(cal.has_accel);
  EXPECT_FALSE(cal.has_mag);
  EXPECT_EQ(cal.gyro_correction, Eigen::Matrix3d::Identity());
  EXPECT_EQ(cal.apply_mag(Eigen::Vector3d(1, 2, 3)), Eigen::Vector3d(1, 2, 3));
}

void expect_error(const std::filesystem::path& path, const std::string& key,
                  const std::string& expectation) {
  try {
    load_calibration(path);
    FAIL() << "expected an error for " << key;
  } catch (const CalibrationFileError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("'" + key + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(expectation), std::string::npos) << message;
  }
}

TEST_F(CalibrationStoreTest, BadFilesNameFileKeyAndExpectation) {
  expect_error(write("unknown.json", R"({"version": 1, "mag": {"hard_iron": [1, 2, 3]}})"),
               "mag.hard_iron", "unknown key");
  expect_error(write("unknown_top.json", R"({"version": 1, "gyros": {}})"), "gyros",
               "unknown key");
  expect_error(write("type.json", R"({"version": 1, "gyro": {"bias_rad_s": "zero"}})"),
               "gyro.bias_rad_s", "array of 3 numbers");
  expect_error(write("short.json", R"({"version": 1, "accel": {"bias_m_s2": [1, 2]}})"),
               "accel.bias_m_s2", "array of 3 numbers");
  expect_error(write("version.json", R"({"gyro": {"bias_rad_s": [0, 0, 0]}})"), "version",
               "present");
  expect_error(write("version2.json", R"({"version": 2})"), "version", "the integer 1");
  expect_error(write("spd.json", R"({"version": 1, "mag": {"hard_iron_uT": [0, 0, 0],
      "soft_iron": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}})"),
               "mag.soft_iron", "symmetric positive-definite");
  expect_error(write("asym.json", R"({"version": 1, "mag": {"hard_iron_uT": [0, 0, 0],
      "soft_iron": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]}})"),
               "mag.soft_iron", "symmetric positive-definite");
  expect_error(write("rot.json", R"({"version": 1, "mag": {"hard_iron_uT": [0, 0, 0],
      "alignment_R_I_M": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}})"),
               "mag.alignment_R_I_M", "rotation");
  expect_error(write("singular.json", R"({"version": 1, "accel": {"bias_m_s2": [0, 0, 0],
      "correction_matrix": [[1, 0, 0], [1, 0, 0], [0, 0, 1]]}})"),
               "accel.correction_matrix", "invertible");
  expect_error(write("missing.json", R"({"version": 1, "mag": {}})"), "mag.hard_iron_uT",
               "present");
  // Not JSON at all, or no file: the file is named.
  const auto garbage = write("garbage.json", "{ version: ");
  EXPECT_THROW(load_calibration(garbage), CalibrationFileError);
  try {
    load_calibration(dir_ / "none.json");
    FAIL();
  } catch (const CalibrationFileError& e) {
    EXPECT_NE(std::string(e.what()).find("none.json"), std::string::npos);
  }
}

TEST_F(CalibrationStoreTest, ApplyCorrectsSampleInPlace) {
  const ImuCalibration cal = example();
  protocol::ImuSample sample;
  const Eigen::Vector3d gyr(0.5, -0.4, 0.3), acc(0.2, 0.1, 9.9), mag(20.0, -10.0, 40.0);
  for (int i = 0; i < 3; ++i) {
    sample.gyr_rad_s[i] = gyr(i);
    sample.acc_m_s2[i] = acc(i);
    sample.mag_uT[i] = mag(i);
  }
  sample.mag_valid = true;
  cal.apply(sample);
  const Eigen::Vector3d gyr_expected = cal.gyro_correction * (gyr - cal.gyro_bias_rad_s);
  const Eigen::Vector3d acc_expected = cal.accel_correction * (acc - cal.accel_bias_m_s2);
  const Eigen::Vector3d mag_expected =
      cal.mag_alignment_R_I_M * cal.mag_soft_iron * (mag - cal.mag_hard_iron_uT);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sample.gyr_rad_s[i], gyr_expected(i), 1e-12);
    EXPECT_NEAR(sample.acc_m_s2[i], acc_expected(i), 1e-12);
    EXPECT_NEAR(sample.mag_uT[i], mag_expected(i), 1e-12);
  }
  // A sample without a new magnetometer reading keeps its (meaningless) field untouched.
  protocol::ImuSample no_mag;
  no_mag.mag_uT[0] = 7.0;
  cal.apply(no_mag);
  EXPECT_EQ(no_mag.mag_uT[0], 7.0);
}

// The "force" section belongs to core/force: the store only requires an object and keeps it.
TEST_F(CalibrationStoreTest, ForceSectionPassesThroughUnchanged) {
  const auto path = write("force.json", R"({"version": 1, "gyro": {"bias_rad_s": [0, 0, 0]},
      "force": {"channels": [{"channel": 0, "k_ohm": 7012.345678901234, "exponent": 0.86}]}})");
  ImuCalibration cal = load_calibration(path);
  EXPECT_TRUE(cal.has_gyro);
  EXPECT_NE(cal.force_json.find("7012.345678901234"), std::string::npos) << cal.force_json;
  const std::string text = cal.force_json;
  save_calibration(path, cal);
  EXPECT_EQ(load_calibration(path).force_json, text);
  // No force section: none written.
  ImuCalibration none = example();
  EXPECT_EQ(to_json(none).find("force"), std::string::npos);
  // Not an object: an error naming the key; force_json that is not an object cannot be saved.
  expect_error(write("force_array.json", R"({"version": 1, "force": [1, 2]})"), "force",
               "an object");
  none.force_json = "[1, 2]";
  EXPECT_THROW(to_json(none), std::invalid_argument);
}

// Issue 19, bug 9: /dev/full (zeros for ever) was read as an "existing" calibration and hung;
// a FIFO would block. A path that is not a regular file is neither read nor replaced.
TEST_F(CalibrationStoreTest, NotARegularFileIsNeitherReadNorReplaced) {
  const std::filesystem::path fifo = dir_ / "pipe.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::filesystem::path& path : {fifo, dir_}) {
    try {
      load_calibration(path);
      ADD_FAILURE() << path << " was read";
    } catch (const CalibrationFileError& error) {
      EXPECT_NE(std::string(error.what()).find(path.string() + ": not a regular file"),
                std::string::npos)
          << error.what();
    }
  }
  ImuCalibration cal = example();
  EXPECT_THROW(save_calibration(fifo, cal), CalibrationFileError);
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));  // not renamed over
  EXPECT_FALSE(std::filesystem::exists(dir_ / "pipe.json.tmp"));
  EXPECT_THROW(check_calibration_path(fifo), CalibrationFileError);
  EXPECT_NO_THROW(check_calibration_path(dir_ / "absent.json"));
}

}  // namespace
}  // namespace cubexr::imu

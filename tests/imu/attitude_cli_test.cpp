// `cubexr attitude` in-process on small generated CSV files.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "core/imu/attitude_filter.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/temp_dir.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
void register_attitude(CLI::App& app);
}

namespace {

namespace fs = std::filesystem;
constexpr double kG = 9.80665;

class AttitudeCliTest : public ::testing::Test {
 protected:

  // A cube at rest with its x axis pointing to magnetic north (q_E_I = 90° about z), 100 Hz,
  // with an extra column the reader must ignore.
  std::string write_input(int rows) {
    const std::string path = (dir_ / "in.csv").string();
    std::ofstream out(path);
    out << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,extra\n";
    for (int i = 0; i < rows; ++i) {
      out << 10.0 + 0.01 * i << ",0,0,0,0,0," << kG << ",20,0,-40,7\n";
    }
    return path;
  }

  // Runs the command; returns the exit code (0 or the CLI::RuntimeError's) and the stderr text.
  int run(const std::vector<std::string>& args, std::string* err = nullptr) {
    return cubexr::testing::run_cli_command(cubexr::tools::register_attitude, "attitude", args, err);
  }

  std::vector<std::vector<double>> read_output(const std::string& path, std::string* header) {
    std::ifstream in(path);
    std::getline(in, *header);
    std::vector<std::vector<double>> rows;
    std::string line;
    while (std::getline(in, line)) {
      std::vector<double> row;
      std::stringstream ss(line);
      std::string field;
      while (std::getline(ss, field, ',')) row.push_back(std::stod(field));
      rows.push_back(row);
    }
    return rows;
  }

  cubexr::testing::TempDir tmp_{"cubexr_attitude_cli"};
  const fs::path& dir_ = tmp_.path();
};

TEST_F(AttitudeCliTest, OneRowPerInputRowFirstIncludedInEnu) {
  const std::string in = write_input(50);
  for (const std::string& filter : cubexr::imu::attitude_filter_names()) {
    const std::string out = (dir_ / ("out_" + filter + ".csv")).string();
    std::string err;
    ASSERT_EQ(run({"--input", in, "--output", out, "--filter", filter}, &err), 0) << err;
    std::string header;
    const auto rows = read_output(out, &header);
    EXPECT_EQ(header, "t_s,qw,qx,qy,qz");
    ASSERT_EQ(rows.size(), 50u) << filter;
    EXPECT_DOUBLE_EQ(rows.front()[0], 10.0);
    EXPECT_NEAR(rows.back()[0], 10.49, 1e-9);
    for (size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i];
      ASSERT_EQ(r.size(), 5u);
      // The reference filters take the heading from the first row's field; the project's own
      // filter may wait for a few magnetometer samples before it trusts one.
      if (i == 0 && filter == "cubexr") continue;
      const Eigen::Quaterniond q(r[1], r[2], r[3], r[4]);
      EXPECT_NEAR(q.norm(), 1.0, 1e-6);
      // x of the IMU points north (+y in ENU).
      EXPECT_LT((q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.02)
          << filter << " t " << r[0];
    }
  }
}

TEST_F(AttitudeCliTest, DefaultFilterAndNoMag) {
  const std::string in = write_input(20);
  const std::string out = (dir_ / "out.csv").string();
  std::string err;
  ASSERT_EQ(run({"--input", in, "--output", out, "--no-mag"}, &err), 0) << err;
  std::string header;
  const auto rows = read_output(out, &header);
  ASSERT_EQ(rows.size(), 20u);
  const Eigen::Quaterniond q(rows.back()[1], rows.back()[2], rows.back()[3], rows.back()[4]);
  EXPECT_LT((q.conjugate() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.02);
}

TEST_F(AttitudeCliTest, ParamsFileIsApplied) {
  const std::string in = write_input(20);
  const std::string params = (dir_ / "p.json").string();
  std::ofstream(params) << R"({"kp": 1.5, "ki": 0.0})";
  std::string err;
  EXPECT_EQ(run({"--input", in, "--output", (dir_ / "o.csv").string(), "--filter", "mahony",
                 "--params", params},
                &err),
            0)
      << err;
}

// The default compensates the cube's 2.9 ms sensor delay: turning at 2 rad/s about the vertical,
// each row is 2 * 2.9 ms rad ahead of the uncompensated estimate (--sensor-delay-ms 0).
TEST_F(AttitudeCliTest, SensorDelayIsCompensatedByDefault) {
  const std::string in = (dir_ / "turn.csv").string();
  {
    std::ofstream out(in);
    out << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
    for (int i = 0; i < 50; ++i) out << 0.01 * i << ",0,0,2.0,0,0," << kG << ",20,0,-40\n";
  }
  const std::string out_default = (dir_ / "default.csv").string();
  const std::string out_off = (dir_ / "off.csv").string();
  std::string err;
  ASSERT_EQ(run({"--input", in, "--output", out_default, "--no-mag"}, &err), 0) << err;
  ASSERT_EQ(run({"--input", in, "--output", out_off, "--no-mag", "--sensor-delay-ms", "0"}, &err),
            0)
      << err;
  std::string header;
  const auto a = read_output(out_default, &header);
  const auto b = read_output(out_off, &header);
  ASSERT_EQ(a.size(), b.size());
  const Eigen::Quaterniond qa(a.back()[1], a.back()[2], a.back()[3], a.back()[4]);
  const Eigen::Quaterniond qb(b.back()[1], b.back()[2], b.back()[3], b.back()[4]);
  EXPECT_NEAR(qa.angularDistance(qb), 2.0 * 0.0029, 1e-4);

  EXPECT_NE(run({"--input", in, "--output", out_off, "--sensor-delay-ms", "-1"}, &err), 0);
}

TEST_F(AttitudeCliTest, BadInputsGiveClearErrors) {
  const std::string out = (dir_ / "out.csv").string();
  std::string err;
  EXPECT_EQ(run({"--input", (dir_ / "missing.csv").string(), "--output", out}, &err), 4);
  EXPECT_NE(err.find("missing.csv"), std::string::npos) << err;

  const std::string bad = (dir_ / "bad.csv").string();
  std::ofstream(bad) << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
                        "0,0,0,0,0,0,9.8,20,0,-40\n0,zero,0,0,0,0,9.8,20,0,-40\n";
  EXPECT_EQ(run({"--input", bad, "--output", out}, &err), 4);
  EXPECT_NE(err.find("bad.csv"), std::string::npos) << err;
  EXPECT_NE(err.find("gyr_x"), std::string::npos) << err;

  const std::string in = write_input(5);
  const std::string params = (dir_ / "p.json").string();
  std::ofstream(params) << R"({"kp": "fast"})";
  EXPECT_EQ(run({"--input", in, "--output", out, "--filter", "mahony", "--params", params}, &err),
            4);
  EXPECT_NE(err.find("p.json"), std::string::npos) << err;
  EXPECT_NE(err.find("\"kp\""), std::string::npos) << err;
  EXPECT_NE(err.find("number"), std::string::npos) << err;

  std::ofstream(params, std::ios::trunc) << "{ not json";
  EXPECT_EQ(run({"--input", in, "--output", out, "--params", params}, &err), 4);
  EXPECT_NE(err.find("not valid JSON"), std::string::npos) << err;

  EXPECT_NE(run({"--input", in, "--output", out, "--filter", "kalman"}, &err), 0);
  EXPECT_NE(run({"--output", out}, &err), 0);  // --input is required
}

// Issue 19, bug 7: t_s + 10 s from row 1000 on. The filter refused the 10 s step, and then every
// later row (each measured from the last accepted one) as well, and exited 0.
TEST_F(AttitudeCliTest, ATimeGapRestartsTheFilter) {
  const std::string in = (dir_ / "gap.csv").string();
  {
    std::ofstream file(in);
    file << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
    // Turning at 0.5 rad/s about z, so a frozen output (rows repeating one orientation) shows.
    for (int i = 0; i < 2000; ++i) {
      const double t = 0.01 * i + (i >= 999 ? 10.0 : 0.0);
      file << t << ",0,0,0.5,0,0," << kG << ",20,0,-40\n";
    }
  }
  const std::string out = (dir_ / "out.csv").string();
  std::string err;
  ASSERT_EQ(run({"--input", in, "--output", out, "--no-mag"}, &err), 0) << err;
  EXPECT_NE(err.find("gap.csv"), std::string::npos) << err;
  EXPECT_NE(err.find("restarts"), std::string::npos) << err;
  EXPECT_EQ(err.find("rejected"), std::string::npos) << err;
  std::string header;
  const auto rows = read_output(out, &header);
  ASSERT_EQ(rows.size(), 2000u);
  // After the gap the orientation moves on: 0.5 rad/s over the last 500 rows (5 s).
  const Eigen::Quaterniond q_a(rows[1499][1], rows[1499][2], rows[1499][3], rows[1499][4]);
  const Eigen::Quaterniond q_b(rows[1999][1], rows[1999][2], rows[1999][3], rows[1999][4]);
  EXPECT_NEAR(q_a.angularDistance(q_b), 2.5, 0.1);
}

TEST_F(AttitudeCliTest, MostRowsRejectedIsAFailure) {
  const std::string in = (dir_ / "back.csv").string();
  {
    std::ofstream file(in);
    file << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
    // The clock steps back by 100 s after 100 rows: the rest is never after the last accepted row.
    for (int i = 0; i < 400; ++i) {
      file << 100.0 + 0.01 * i - (i >= 100 ? 100.0 : 0.0) << ",0,0,0,0,0," << kG << ",20,0,-40\n";
    }
  }
  const std::string out = (dir_ / "out.csv").string();
  std::string err;
  EXPECT_EQ(run({"--input", in, "--output", out}, &err), 1);
  EXPECT_NE(err.find("300 of 400 rows rejected"), std::string::npos) << err;
  EXPECT_NE(err.find("most rows"), std::string::npos) << err;
  std::string header;
  EXPECT_EQ(read_output(out, &header).size(), 400u);  // written all the same
}

TEST_F(AttitudeCliTest, UnusableInputsAreNamed) {
  const std::string out = (dir_ / "out.csv").string();
  // Exit 4, and the error names the input and what is wrong with it.
  const auto expect_refused = [&](const std::string& input, const std::string& what) {
    std::string err;
    EXPECT_EQ(run({"--input", input, "--output", out}, &err), 4) << input;
    EXPECT_NE(err.find(input), std::string::npos) << err;
    EXPECT_NE(err.find(what), std::string::npos) << err;
  };
  // A UTF-8 byte-order mark (some spreadsheets write one).
  const std::string bom = (dir_ / "bom.csv").string();
  std::ofstream(bom) << "\xEF\xBB\xBFt_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
                        "0,0,0,0,0,0,9.8,20,0,-40\n";
  expect_refused(bom, "byte-order mark");
  expect_refused(dir_.string(), "a folder");
  // A gyroscope column that is NaN throughout.
  const std::string nan = (dir_ / "nan.csv").string();
  {
    std::ofstream file(nan);
    file << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
    for (int i = 0; i < 20; ++i) file << 0.01 * i << ",0,nan,0,0,0,9.8,20,0,-40\n";
  }
  expect_refused(nan, "'gyr_y' has no finite value");
}

}  // namespace

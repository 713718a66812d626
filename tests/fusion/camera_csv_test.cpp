// CAM.csv and OUT.csv: round trips, columns by name, NaN, errors naming file/line/column.
#include "core/fusion/camera_csv.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/temp_dir.hpp"

namespace cubexr::fusion {
namespace {

class CameraCsvTest : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    const std::string path = tmp_.file("in.csv");
    std::ofstream(path) << text;
    return path;
  }
  cubexr::testing::TempDir tmp_{"cubexr_camera_csv"};
};

TEST_F(CameraCsvTest, CameraRoundTrip) {
  std::vector<CameraCsvRow> rows(3);
  for (size_t i = 0; i < rows.size(); ++i) {
    const double k = static_cast<double>(i);
    rows[i].t_s = 123.456789 + 0.0333 * k;
    rows[i].arrival_s = rows[i].t_s + 0.04;
    rows[i].p_W_M = Eigen::Vector3d(0.1 * k, -0.2345678, 1.5 + k);
    rows[i].q_W_M =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * k + 0.1, Eigen::Vector3d(1, 2, 3).normalized()));
  }
  const std::string path = tmp_.file("cam.csv");
  write_camera_csv(path, rows);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t_s,arrival_s,px,py,pz,qw,qx,qy,qz");
  const auto back = read_camera_csv(path);
  ASSERT_EQ(back.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_NEAR(back[i].t_s, rows[i].t_s, 1e-6);
    EXPECT_NEAR(back[i].arrival_s, rows[i].arrival_s, 1e-6);
    EXPECT_LT((back[i].p_W_M - rows[i].p_W_M).norm(), 1e-8);
    EXPECT_LT((back[i].q_W_M.coeffs() - rows[i].q_W_M.coeffs()).norm(), 1e-8);
  }
  const CameraPose pose = to_camera_pose(back[1]);
  EXPECT_EQ(pose.t_exposure_ns, std::llround(back[1].t_s * 1e9));
  EXPECT_EQ(pose.t_arrival_ns, std::llround(back[1].arrival_s * 1e9));
  EXPECT_FALSE(pose.has_covariance);
  EXPECT_EQ(pose.p_W_M, back[1].p_W_M);
}

TEST_F(CameraCsvTest, PoseRoundTripWritesNanAsNan) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::vector<PoseCsvRow> rows(2);
  rows[0].t_s = 0.0035;
  rows[0].p_W_M = Eigen::Vector3d::Constant(-kNaN);  // a negative NaN: must still read "nan"
  rows[0].q_W_M = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);
  rows[1].t_s = 0.007;
  rows[1].p_W_M = Eigen::Vector3d(1, 2, 3);
  rows[1].q_W_M = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
  const std::string path = tmp_.file("out.csv");
  write_pose_csv(path, rows);
  std::ifstream in(path);
  std::string header, line0, line1;
  std::getline(in, header);
  std::getline(in, line0);
  std::getline(in, line1);
  EXPECT_EQ(header, "t_s,px,py,pz,qw,qx,qy,qz");
  EXPECT_EQ(line0, "0.0035,nan,nan,nan,nan,nan,nan,nan");
  EXPECT_EQ(line1, "0.007,1,2,3,0.5,0.5,-0.5,0.5");
  const auto back = read_pose_csv(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(std::isnan(back[0].p_W_M.x()));
  EXPECT_TRUE(std::isnan(back[0].q_W_M.w()));
  EXPECT_EQ(back[1].p_W_M, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(back[1].q_W_M.y(), -0.5);
  EXPECT_THROW(write_pose_csv(tmp_.file("no/such/dir/out.csv"), rows), std::runtime_error);
}

TEST_F(CameraCsvTest, ColumnsByNameExtraIgnoredNanKept) {
  const auto rows =
      read_camera_csv(write("qz,qy,qx,qw,pz,py,px,extra,arrival_s,t_s\n"
                            "0,0,0,1,3,2,1,99,0.54,0.5\r\n"
                            "\n"
                            "0,0,0,nan,3,2,1,99,0.64,0.6\n"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[0].t_s, 0.5);
  EXPECT_DOUBLE_EQ(rows[0].arrival_s, 0.54);
  EXPECT_EQ(rows[0].p_W_M, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(rows[0].q_W_M.w(), 1.0);
  EXPECT_TRUE(std::isnan(rows[1].q_W_M.w()));
  // A NaN time never becomes a plausible host time.
  CameraCsvRow nan_time = rows[0];
  nan_time.arrival_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(to_camera_pose(nan_time).t_arrival_ns, INT64_MIN);
}

TEST_F(CameraCsvTest, MissingColumnNamesFileAndColumn) {
  const std::string path = write("t_s,arrival_s,px,py,pz,qw,qx,qy\n0,0,0,0,0,1,0,0\n");
  try {
    read_camera_csv(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":1:"), std::string::npos) << what;
    EXPECT_NE(what.find("'qz'"), std::string::npos) << what;
  }
  try {
    read_pose_csv(write("t_s,px,py,qw,qx,qy,qz\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'pz'"), std::string::npos) << e.what();
  }
}

TEST_F(CameraCsvTest, BadFieldNamesLineAndColumn) {
  const std::string path = write(
      "t_s,arrival_s,px,py,pz,qw,qx,qy,qz\n"
      "0,0.04,0,0,0,1,0,0,0\n"
      "0.1,0.14,0,1.5x,0,1,0,0,0\n");
  try {
    read_camera_csv(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":3:"), std::string::npos) << what;
    EXPECT_NE(what.find("'py'"), std::string::npos) << what;
    EXPECT_NE(what.find("1.5x"), std::string::npos) << what;
  }
  try {
    read_camera_csv(write("t_s,arrival_s,px,py,pz,qw,qx,qy,qz\n0,0.04,0,0,0,1,0\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(":2:"), std::string::npos) << what;
    EXPECT_NE(what.find("'qy'"), std::string::npos) << what;
  }
  try {
    read_pose_csv(write("t_s,px,py,pz,qw,qx,qy,qz\n0,0,0,,1,0,0,0\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(":2:"), std::string::npos) << what;
    EXPECT_NE(what.find("'pz'"), std::string::npos) << what;
  }
  EXPECT_THROW(read_camera_csv(tmp_.file("absent.csv")), std::runtime_error);
  EXPECT_THROW(read_camera_csv(write("")), std::runtime_error);
}

}  // namespace
}  // namespace cubexr::fusion

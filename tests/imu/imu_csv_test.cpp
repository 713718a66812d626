#include "core/imu/imu_csv.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace cubexr::imu {
namespace {

class ImuCsvTest : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    std::ofstream(path_) << text;
    return path_;
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::string path_ =
      (std::filesystem::temp_directory_path() /
       ("imu_csv_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
        ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".csv"))
          .string();
};

TEST_F(ImuCsvTest, ReadsColumnsByNameInAnyOrder) {
  const auto rows = read_imu_csv(write(
      "movement,extra,mag_z,mag_y,mag_x,acc_z,acc_y,acc_x,gyr_z,gyr_y,gyr_x,t_s,ref_qz,ref_qy,"
      "ref_qx,ref_qw\n"
      "1,99,9,8,7,6,5,4,3,2,1,0.5,0,0,0,1\n"
      "0,99,9,8,7,6,5,4,3,2,1,0.6,nan,nan,nan,nan\r\n"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[0].t_s, 0.5);
  EXPECT_EQ(rows[0].gyr_rad_s, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(rows[0].acc_m_s2, Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(rows[0].mag_uT, Eigen::Vector3d(7, 8, 9));
  EXPECT_TRUE(rows[0].has_ref);
  EXPECT_TRUE(rows[0].movement);
  EXPECT_NEAR(rows[0].ref_q_E_I.w(), 1.0, 1e-15);
  EXPECT_FALSE(rows[1].has_ref);
  EXPECT_FALSE(rows[1].movement);
}

TEST_F(ImuCsvTest, OptionalColumnsMayBeAbsent) {
  const auto rows =
      read_imu_csv(write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
                         "0,0,0,0,0,0,9.8,20,0,-40\n"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_FALSE(rows[0].has_ref);
  EXPECT_FALSE(rows[0].movement);
}

TEST_F(ImuCsvTest, MissingColumnIsNamed) {
  try {
    read_imu_csv(write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y\n0,0,0,0,0,0,0,0,0\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("mag_z"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path_), std::string::npos) << e.what();
  }
}

TEST_F(ImuCsvTest, BadFieldNamesLineAndColumn) {
  try {
    read_imu_csv(
        write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
              "0,0,0,0,0,0,9.8,20,0,-40\n"
              "0,0,0,0,0,abc,9.8,20,0,-40\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(":3:"), std::string::npos) << what;
    EXPECT_NE(what.find("acc_y"), std::string::npos) << what;
  }
  EXPECT_THROW(read_imu_csv(write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
                                  "0,0,0\n")),
               std::runtime_error);
  EXPECT_THROW(read_imu_csv("/nonexistent/file.csv"), std::runtime_error);
}

// ref_px/py/pz: optional, read independently of ref_q (BROAD has positions where the quaternion
// is NaN), NaN in any component means no position.
TEST_F(ImuCsvTest, ReadsOptionalReferencePosition) {
  const auto rows = read_imu_csv(
      write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ref_qw,ref_qx,ref_qy,ref_qz,"
            "ref_pz,ref_py,ref_px\n"
            "0,0,0,0,0,0,9.8,20,0,-40,nan,nan,nan,nan,0.3,-0.2,0.1\n"
            "1,0,0,0,0,0,9.8,20,0,-40,1,0,0,0,0.3,nan,0.1\n"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].has_ref);
  EXPECT_TRUE(rows[0].has_ref_p);
  EXPECT_EQ(rows[0].ref_p_E_m, Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_TRUE(rows[1].has_ref);
  EXPECT_FALSE(rows[1].has_ref_p);
  // Only two of the three columns: no position at all (not an error: the columns are optional).
  const auto partial =
      read_imu_csv(write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ref_px,ref_py\n"
                         "0,0,0,0,0,0,9.8,20,0,-40,0.1,0.2\n"));
  ASSERT_EQ(partial.size(), 1u);
  EXPECT_FALSE(partial[0].has_ref_p);
  // A malformed position field is named.
  try {
    read_imu_csv(
        write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ref_px,ref_py,ref_pz\n"
              "0,0,0,0,0,0,9.8,20,0,-40,0.1,x,0.3\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(":2:"), std::string::npos) << what;
    EXPECT_NE(what.find("ref_py"), std::string::npos) << what;
  }
}

TEST_F(ImuCsvTest, WriteAttitudeRoundTrips) {
  const std::vector<double> t = {0.0, 0.0035};
  const std::vector<Eigen::Quaterniond> q = {
      Eigen::Quaterniond::Identity(),
      Eigen::Quaterniond(Eigen::AngleAxisd(0.123456789, Eigen::Vector3d::UnitZ()))};
  write_attitude_csv(path_, t, q);
  std::ifstream in(path_);
  std::string header, l1, l2;
  std::getline(in, header);
  std::getline(in, l1);
  std::getline(in, l2);
  EXPECT_EQ(header, "t_s,qw,qx,qy,qz");
  EXPECT_EQ(l1, "0,1,0,0,0");
  double tt = 0, w = 0, x = 0, y = 0, z = 0;
  ASSERT_EQ(std::sscanf(l2.c_str(), "%lf,%lf,%lf,%lf,%lf", &tt, &w, &x, &y, &z), 5);
  EXPECT_NEAR(z, q[1].z(), 1e-9);
  EXPECT_NEAR(w, q[1].w(), 1e-9);
  EXPECT_THROW(write_attitude_csv(path_, {0.0}, q), std::runtime_error);
}

}  // namespace
}  // namespace cubexr::imu

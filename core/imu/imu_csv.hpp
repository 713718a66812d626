// CSV I/O for IMU recordings: the BROAD sample (../shared/data/broad) and `cubexr attitude`.
//
// Input columns are found by header name, so extra columns and any order are fine:
// `t_s`, `gyr_x/y/z` (rad/s), `acc_x/y/z` (m/s², specific force), `mag_x/y/z` (µT) are required;
// `ref_qw/qx/qy/qz` (q_E_I, ENU earth frame), `ref_px/py/pz` (m, the optical marker position in
// ENU) and `movement` (0/1) are optional.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace cubexr::imu {

struct ImuCsvRow {
  double t_s = 0.0;
  Eigen::Vector3d gyr_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d mag_uT = Eigen::Vector3d::Zero();
  bool has_ref = false;  // false if the columns are absent or any component is NaN
  Eigen::Quaterniond ref_q_E_I = Eigen::Quaterniond::Identity();
  bool has_ref_p = false;  // false if the columns are absent or any component is NaN
  Eigen::Vector3d ref_p_E_m = Eigen::Vector3d::Zero();
  bool movement = false;  // false if the column is absent
};

// Reads a whole file. Throws std::runtime_error naming the file, the line and the column on a
// missing required column or a field that is not a number.
std::vector<ImuCsvRow> read_imu_csv(const std::string& path);

// Writes `t_s,qw,qx,qy,qz`, one row per sample (%.9g). Throws std::runtime_error if the sizes
// differ or the file cannot be written.
void write_attitude_csv(const std::string& path, const std::vector<double>& t_s,
                        const std::vector<Eigen::Quaterniond>& q_E_I);

}  // namespace cubexr::imu

// The offline camera stream and the fused output as CSV (`cubexr fuse`, `cubexr camsim`).
//
// CAM.csv: header `t_s,arrival_s,px,py,pz,qw,qx,qy,qz`, one row per delivered frame: the pose of
// M in W, true at t_s (exposure), available from arrival_s on. Columns are found by name (extra
// columns ignored); rows are kept in file order.
// OUT.csv: header `t_s,px,py,pz,qw,qx,qy,qz`, one row per IMU row; a row without an estimate (the
// fusion not yet valid) has `nan` in all seven pose fields.
#pragma once

#include <string>
#include <vector>

#include "core/fusion/fusion_types.hpp"

namespace cubexr::fusion {

struct CameraCsvRow {
  double t_s = 0.0;
  double arrival_s = 0.0;
  Eigen::Vector3d p_W_M = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W_M = Eigen::Quaterniond::Identity();
};

struct PoseCsvRow {
  double t_s = 0.0;
  Eigen::Vector3d p_W_M = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W_M = Eigen::Quaterniond::Identity();
};

// Throws std::runtime_error naming the file, the line and the column on a missing column or a
// field that is not a number. NaN fields are read as NaN (the fusion rejects such rows).
std::vector<CameraCsvRow> read_camera_csv(const std::string& path);
void write_camera_csv(const std::string& path, const std::vector<CameraCsvRow>& rows);

std::vector<PoseCsvRow> read_pose_csv(const std::string& path);
// %.9g; quaternions written w, x, y, z. Throws std::runtime_error if the file cannot be written.
void write_pose_csv(const std::string& path, const std::vector<PoseCsvRow>& rows);

// Seconds to host nanoseconds (no covariance: the fusion uses its configured camera noise). A
// non-finite time becomes INT64_MIN, which every mode rejects as too old.
CameraPose to_camera_pose(const CameraCsvRow& row);

}  // namespace cubexr::fusion

// The poses CSV of `cubexr render` (the poses to draw) and `cubexr detect --prior` (the predicted
// T_C_B per image): header `image,px,py,pz,qw,qx,qy,qz`, one row per image named by its file name
// without a folder, metres and a unit quaternion (q_C_B).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace cubexr::tools {

struct PoseFileRow {
  std::string image;  // a file name, no directories
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
};

struct PoseFileRules {
  bool png_only = false;         // the image column must end in .png (render writes PNG)
  bool unique_images = false;    // an image named twice is an error
};

// Throws std::runtime_error naming the file, the line and the column:
// "poses.csv:3: column 'qx': expected a finite number, got 'abc'".
std::vector<PoseFileRow> read_pose_file(const std::string& path, const PoseFileRules& rules = {});

}  // namespace cubexr::tools

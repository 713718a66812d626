// Drawing of a detection over its image, for `cubexr view` and the studio: each marker's outline
// with corner 0 marked and its id, the cube's edges and body axes at the estimated pose, and a
// status line.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/vision/camera_model.hpp"
#include "core/vision/cube_detector.hpp"
#include "core/vision/cube_model.hpp"

namespace cubexr::vision {

// Each detected marker's outline (green on the cube, yellow otherwise), corner 0 and id, in place.
void draw_markers(cv::Mat& out, const CubeDetection& detection, const CubeModel& model);

// The cube's 12 edges at T_C_B (and its body axes, x red, y green, z blue), in place (BGR).
// Nothing is drawn when a corner is behind the camera.
void draw_cube_pose(cv::Mat& out, const Eigen::Isometry3d& T_C_B, const CubeModel& model,
                    const CameraIntrinsics& intrinsics, const cv::Scalar& colour, int thickness,
                    bool axes);

// Returns a BGR copy of `image` (grey or BGR) with the overlay.
cv::Mat draw_detection(const cv::Mat& image, const CubeDetection& detection, const CubeModel& model,
                       const CameraIntrinsics& intrinsics, const std::string& status = {});

}  // namespace cubexr::vision

// Plots of the calibrations (OpenCV imgproc + imgcodecs), as images (the studio's calibration
// panel) and PNG files (`cubexr calibrate`):
//  - the magnetometer's raw and calibrated points on the x-y, x-z and y-z planes, with axes, the
//    calibrated field circle and a legend (as seed Fig. 2.8);
//  - the gyroscope's Allan deviation on log-log axes with the angle random walk (the slope -1/2
//    line read at tau = 1 s) and the bias instability (the minimum) marked.
// Kept in its own library (cubexr_imu_plot) so cubexr_imu does not need OpenCV.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/imu/gyro_calibration.hpp"
#include "core/imu/mag_calibration.hpp"

namespace cubexr::imu {

struct MagPlotParams {
  int panel_px = 420;     // each of the three square panels
  int max_points = 4000;  // drawn per series (evenly thinned beyond)
  std::string title = "magnetometer calibration";
};

// The image (BGR, CV_8UC3: 3 panels side by side under a legend). Throws std::runtime_error if
// raw_uT is empty.
cv::Mat render_mag_calibration(const std::vector<Eigen::Vector3d>& raw_uT,
                               const MagCalibration& calibration, const MagPlotParams& params = {});
// render + write. Throws std::runtime_error naming the path if the file cannot be written (or
// raw_uT is empty).
void plot_mag_calibration(const std::string& png_path, const std::vector<Eigen::Vector3d>& raw_uT,
                          const MagCalibration& calibration, const MagPlotParams& params = {});

struct AllanPlotParams {
  int width_px = 900;
  int height_px = 640;
  double display_scale = 57.29577951308232;  // rad/s -> deg/s
  std::string unit = "deg/s";
  std::string title = "gyroscope Allan deviation";
};

// One curve per entry (axes x, y, z in that order; up to 3), as a BGR CV_8UC3 image. Throws
// std::runtime_error if there is nothing to plot (no positive deviation).
cv::Mat render_allan_deviation(const std::vector<AllanDeviation>& axes,
                               const AllanPlotParams& params = {});
// render + write. Throws std::runtime_error naming the path if the file cannot be written or
// there is nothing to plot.
void plot_allan_deviation(const std::string& png_path, const std::vector<AllanDeviation>& axes,
                          const AllanPlotParams& params = {});

}  // namespace cubexr::imu

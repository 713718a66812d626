// What a guided calibration run gives at its end: whether it calibrated, the figures to show and
// the plot.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace cubexr::tools::calibration {

struct Result {
  bool ok = false;
  // Why not, when !ok ("no rest period found (keep the cube still)"): not enough data to
  // calibrate (the command line's exit code 1).
  std::string error;
  // The before/after figures, one line each, as the command line prints them (stdout). A failed
  // force run keeps the lines of the channels fitted before the one that failed.
  std::vector<std::string> lines;
  // The plot (BGR, CV_8UC3) when the sensor has one, else empty: gyroscope Allan deviation,
  // magnetometer raw vs calibrated planes, force resistance vs load.
  cv::Mat plot;
};

}  // namespace cubexr::tools::calibration

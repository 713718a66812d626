// The plot of a force calibration: per channel, the measured resistance against the load on
// log-log axes (log10 values on linear axes, where the power law R = k F^-n is a line) with the
// fitted line, through core/plot's panels.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/force/fsr_calibration.hpp"

namespace cubexr::tools::calibration {

struct ForcePlotChannel {
  int channel = 0;
  std::vector<force::FsrCalibrationPoint> points;  // unloaded and open points are left out
  force::FsrCalibration::Params fit;
};

// One panel a channel (BGR, CV_8UC3); a channel without a loaded, finite point draws "no data".
cv::Mat render_force_calibration(const std::vector<ForcePlotChannel>& channels);

}  // namespace cubexr::tools::calibration

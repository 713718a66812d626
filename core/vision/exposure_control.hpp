// What a camera was asked for its exposure and gain, and whether it took it (issue 14, part 5).
//
// A hand-held cube moves at up to ~1 m/s: at a webcam's automatic 10-30 ms exposure that smears
// the markers by 10-40 px, exactly when the IMU alone is weakest. A short manual exposure with
// more gain (as PS Move trackers run their cameras) trades the smear for noise, which the edge
// fits average out. Many UVC cameras ignore V4L2's exposure controls, or clamp them; the
// read-back after setting them says so, and the tracker logs it as a warning.
#pragma once

#include <string>

#include "core/vision/frame_source.hpp"

namespace cubexr::vision {

// V4L2's exposure_time_absolute (OpenCV's CAP_PROP_EXPOSURE on the V4L2 backend, passed through
// unscaled) counts 100 µs.
inline constexpr double kV4l2ExposureUnitsPerMs = 10.0;
// V4L2_CID_EXPOSURE_AUTO through CAP_PROP_AUTO_EXPOSURE: 1 manual, 3 aperture priority (auto).
inline constexpr double kV4l2ExposureManual = 1.0;
inline constexpr double kV4l2ExposureAperturePriority = 3.0;

// The controls as read back from the device after they were set.
struct ExposureReadback {
  double auto_mode = kV4l2ExposureAperturePriority;  // CAP_PROP_AUTO_EXPOSURE
  double exposure_units = -1;                         // CAP_PROP_EXPOSURE (100 µs); < 0 unknown
  double gain = -1;                                   // CAP_PROP_GAIN; < 0 unknown
};

struct ExposureState {
  bool honoured = true;  // false: the camera kept something else than was asked
  std::string text;      // "exposure 2 ms (manual), gain 64" or what the camera did instead
};

// Compares what `asked` (CameraOptions::exposure_ms, gain) with what the camera reports. An
// exposure within 10 % (or one unit) of the asked one counts as taken (devices round to their
// steps); a gain within one unit. Nothing asked: "exposure automatic", honoured.
ExposureState evaluate_exposure(const CameraOptions& asked, const ExposureReadback& got);

}  // namespace cubexr::vision

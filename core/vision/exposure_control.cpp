#include "core/vision/exposure_control.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cubexr::vision {
namespace {

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

}  // namespace

ExposureState evaluate_exposure(const CameraOptions& asked, const ExposureReadback& got) {
  ExposureState state;
  if (asked.exposure_ms < 0) {
    state.text = "exposure automatic";
  } else {
    const double asked_units = asked.exposure_ms * kV4l2ExposureUnitsPerMs;
    const bool manual = std::abs(got.auto_mode - kV4l2ExposureManual) < 0.5;
    const bool known = got.exposure_units >= 0;
    const bool close = known && std::abs(got.exposure_units - asked_units) <=
                                    std::max(1.0, 0.1 * asked_units);
    if (!manual) {
      state.honoured = false;
      state.text = "exposure: asked " + number(asked.exposure_ms) +
                   " ms (manual), the camera stays automatic (it ignores V4L2's exposure "
                   "control: fast motion will smear)";
    } else if (!close) {
      state.honoured = false;
      state.text = "exposure: asked " + number(asked.exposure_ms) + " ms, the camera reports " +
                   (known ? number(got.exposure_units / kV4l2ExposureUnitsPerMs) + " ms"
                          : std::string("no exposure time")) +
                   " (out of its range, or ignored)";
    } else {
      state.text = "exposure " + number(got.exposure_units / kV4l2ExposureUnitsPerMs) + " ms (manual)";
    }
  }
  if (asked.gain >= 0) {
    if (got.gain < 0 || std::abs(got.gain - asked.gain) > 1.0) {
      state.honoured = false;
      state.text += ", gain: asked " + number(asked.gain) + ", the camera reports " +
                    (got.gain < 0 ? std::string("none") : number(got.gain));
    } else {
      state.text += ", gain " + number(got.gain);
    }
  }
  return state;
}

}  // namespace cubexr::vision

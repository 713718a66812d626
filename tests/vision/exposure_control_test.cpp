// What the camera took of the exposure and gain it was asked for (core/vision/exposure_control).
#include "core/vision/exposure_control.hpp"

#include <gtest/gtest.h>

namespace cubexr::vision {
namespace {

CameraOptions asking(double exposure_ms, double gain = -1) {
  CameraOptions o;
  o.exposure_ms = exposure_ms;
  o.gain = gain;
  return o;
}

TEST(ExposureControl, NothingAskedIsAutomaticAndHonoured) {
  const ExposureState s = evaluate_exposure(CameraOptions{}, ExposureReadback{});
  EXPECT_TRUE(s.honoured);
  EXPECT_EQ(s.text, "exposure automatic");
}

TEST(ExposureControl, ManualExposureTakenWithinTheDevicesSteps) {
  ExposureReadback got;
  got.auto_mode = kV4l2ExposureManual;
  got.exposure_units = 21;  // 2.1 ms: a device rounding 2 ms to its step
  const ExposureState s = evaluate_exposure(asking(2.0), got);
  EXPECT_TRUE(s.honoured);
  EXPECT_EQ(s.text, "exposure 2.1 ms (manual)");
}

TEST(ExposureControl, ACameraThatStaysAutomaticIsReported) {
  ExposureReadback got;
  got.auto_mode = kV4l2ExposureAperturePriority;
  got.exposure_units = 156;
  const ExposureState s = evaluate_exposure(asking(2.0), got);
  EXPECT_FALSE(s.honoured);
  EXPECT_NE(s.text.find("asked 2 ms (manual), the camera stays automatic"), std::string::npos)
      << s.text;
}

TEST(ExposureControl, AClampedExposureIsReportedWithWhatTheCameraHas) {
  ExposureReadback got;
  got.auto_mode = kV4l2ExposureManual;
  got.exposure_units = 50;  // its shortest: 5 ms
  const ExposureState s = evaluate_exposure(asking(1.0), got);
  EXPECT_FALSE(s.honoured);
  EXPECT_NE(s.text.find("asked 1 ms, the camera reports 5 ms"), std::string::npos) << s.text;
}

TEST(ExposureControl, GainReadBack) {
  ExposureReadback got;
  got.auto_mode = kV4l2ExposureManual;
  got.exposure_units = 30;
  got.gain = 64;
  EXPECT_TRUE(evaluate_exposure(asking(3.0, 64), got).honoured);
  const ExposureState ignored = evaluate_exposure(asking(3.0, 200), got);
  EXPECT_FALSE(ignored.honoured);
  EXPECT_NE(ignored.text.find("gain: asked 200, the camera reports 64"), std::string::npos)
      << ignored.text;
  got.gain = -1;  // no gain control
  EXPECT_NE(evaluate_exposure(asking(3.0, 10), got).text.find("reports none"), std::string::npos);
}

}  // namespace
}  // namespace cubexr::vision

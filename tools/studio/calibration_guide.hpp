// A guided calibration inside the studio: the engine the command line uses
// (tools/calibration: the gyroscope at rest, the accelerometer's six faces, the magnetometer's
// orientation coverage, the FSRs under known weights) fed with the raw stream the tracker gets,
// its progress and advice shown in the window, and on success the result saved into the
// device's calibration file (the section of that sensor; the others are kept) with its figures
// and plot shown. The tracker applies a calibration file when it learns the device: the new one
// takes effect at the studio's next start (said in the result).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/force/fsr_divider.hpp"
#include "core/protocol/samples.hpp"
#include "tools/studio/studio_view.hpp"

namespace cubexr::tools::studio {

enum class CalibrationKind { kGyro, kAccel, kMag, kForce };
const char* calibration_name(CalibrationKind kind);

struct CalibrationGuideParams {
  // Where the result goes: the device's file ($XDG_DATA_HOME/cubexr/devices/<id>.json) unless
  // set (tests).
  std::optional<std::filesystem::path> calibration_file;
  std::string device_id;  // names the default file; required without calibration_file
  // The FSR divider the device reports (hello: force::divider_params_from_hello), for the force
  // calibration.
  force::FsrDividerParams divider;
  // Force calibration: the known loads (N), each placed on each face in turn.
  std::vector<double> weights_n{2.0, 5.0, 10.0, 20.0};
};

class CalibrationGuide {
 public:
  CalibrationGuide(CalibrationKind kind, const CalibrationGuideParams& params);
  ~CalibrationGuide();
  CalibrationGuide(const CalibrationGuide&) = delete;
  CalibrationGuide& operator=(const CalibrationGuide&) = delete;

  CalibrationKind kind() const { return kind_; }
  // Raw samples, as the device sent them (the engine expects the uncalibrated stream).
  void add_imu(const protocol::ImuSample& raw);
  void add_force(const protocol::ForceSample& sample);
  // The force calibration's "the weight is placed" (Enter on the command line; space here).
  void confirm();
  bool finished() const { return panel_.finished; }
  const CalibrationPanel& panel() const { return panel_; }

 private:
  class Engine;
  void finish();

  CalibrationKind kind_;
  CalibrationGuideParams params_;
  std::unique_ptr<Engine> engine_;
  CalibrationPanel panel_;
};

}  // namespace cubexr::tools::studio

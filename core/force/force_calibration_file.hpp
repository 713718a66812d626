// The "force" section of the per-device calibration file (core/imu/calibration_store.hpp keeps
// it as opaque JSON text; this file gives it its meaning):
//
//   "force": { "channels": [ { "channel": 0, "k_ohm": 7012.5, "exponent": 0.861,
//                              "zero_ohm": 84000.0, "residual": 0.012 }, ... ] }
//
// One entry per calibrated channel (0..2, each at most once); a channel without one keeps the
// data-sheet calibration. k_ohm, exponent and zero_ohm are FsrCalibration::Params (R = k F^-n,
// F = 0 above zero_ohm), all positive; residual (optional, >= 0) is the fit's RMS ln R residual.
// Unknown keys, wrong types and out-of-range values are imu::CalibrationFileError naming the file,
// the key ("force.channels[1].k_ohm") and the expectation.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "core/force/fsr_calibration.hpp"
#include "core/force/grip_force.hpp"
#include "core/imu/calibration_store.hpp"

namespace cubexr::force {

struct ForceChannelCalibration {
  FsrCalibration::Params params;
  double residual = 0;
};

struct ForceCalibration {
  std::array<std::optional<ForceChannelCalibration>, kForceChannels> channels;

  bool empty() const;
  // Per channel: the calibrated parameters, or the data-sheet defaults.
  std::array<FsrCalibration::Params, kForceChannels> params_or_default() const;
};

// The text of the "force" object; `source` (the file) names it in errors.
ForceCalibration parse_force_calibration(const std::string& force_json, const std::string& source);
// Compact JSON text of the object (17 digits: doubles round-trip exactly).
std::string force_calibration_json(const ForceCalibration& calibration);

// From / into a loaded device file (an empty force_json: no channel calibrated; an empty
// ForceCalibration removes the section).
ForceCalibration force_calibration_of(const imu::ImuCalibration& file, const std::string& source);
void set_force_calibration(imu::ImuCalibration& file, const ForceCalibration& calibration);

// load_calibration(path) and its force section.
ForceCalibration load_force_calibration(const std::filesystem::path& path);

}  // namespace cubexr::force

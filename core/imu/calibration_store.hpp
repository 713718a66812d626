// The per-device IMU calibration and its file (CONVENTIONS.md: JSON with jsoncpp, at
// $XDG_DATA_HOME/cubexr/devices/<id>.json, fallback ~/.local/share).
//
// {
//   "version": 1, "device_id": "a4cf12f0e1d2", "saved_utc": "2026-12-14T15:00:00Z",
//   "gyro":  { "bias_rad_s": [x, y, z], "correction_matrix": [[...], [...], [...]] },
//   "accel": { "bias_m_s2": [x, y, z], "correction_matrix": [[...], [...], [...]] },
//   "mag":   { "hard_iron_uT": [x, y, z], "soft_iron": [[...]] (symmetric positive definite),
//              "alignment_R_I_M": [[...]] (rotation), "field_norm_uT": 48.0, "residual_uT": 0.4 },
//   "force": { ... }   (the FSR calibration, see below)
// }
// Every section is optional (a missing one leaves that sensor uncalibrated). Calibrated:
//   gyr = G (raw - b_g),  acc = A (raw - b_a),  mag = R_I_M K_s (raw - m_h)   (seed eq. 2.10).
// Unknown keys, wrong types, a non-invertible correction, a soft iron that is not SPD or an
// alignment that is not a rotation are errors naming the file, the key and the expectation.
//
// The "force" section belongs to core/force (force_calibration_file.hpp), which depends on this
// library and not the other way round: here it is only required to be a JSON object and is kept
// verbatim, as compact JSON text, so that saving the IMU sections never loses it. Its keys are
// checked by core/force when it is read.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/protocol/samples.hpp"

namespace Json {
class Value;
}

namespace cubexr::imu {

class CalibrationFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ImuCalibration {
  static constexpr int kVersion = 1;

  std::string device_id;
  std::string saved_utc;  // ISO 8601, set by save_calibration

  bool has_gyro = false;
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gyro_correction = Eigen::Matrix3d::Identity();

  bool has_accel = false;
  Eigen::Vector3d accel_bias_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d accel_correction = Eigen::Matrix3d::Identity();

  bool has_mag = false;
  Eigen::Vector3d mag_hard_iron_uT = Eigen::Vector3d::Zero();
  Eigen::Matrix3d mag_soft_iron = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d mag_alignment_R_I_M = Eigen::Matrix3d::Identity();
  double mag_field_norm_uT = 0.0;
  double mag_residual_uT = 0.0;

  // The "force" object as compact JSON text (doubles at 17 digits, so they round-trip exactly);
  // empty: no force section. Parsed and validated by core/force/force_calibration_file.hpp.
  std::string force_json;

  Eigen::Vector3d apply_gyro(const Eigen::Vector3d& raw_rad_s) const {
    return has_gyro ? Eigen::Vector3d(gyro_correction * (raw_rad_s - gyro_bias_rad_s)) : raw_rad_s;
  }
  Eigen::Vector3d apply_accel(const Eigen::Vector3d& raw_m_s2) const {
    return has_accel ? Eigen::Vector3d(accel_correction * (raw_m_s2 - accel_bias_m_s2))
                     : raw_m_s2;
  }
  Eigen::Vector3d apply_mag(const Eigen::Vector3d& raw_uT) const {
    return has_mag ? Eigen::Vector3d(mag_alignment_R_I_M * (mag_soft_iron * (raw_uT - mag_hard_iron_uT)))
                   : raw_uT;
  }
  // Raw SI readings in place -> calibrated (fixed-size Eigen only: no allocation). The
  // magnetometer is corrected only when mag_valid.
  void apply(protocol::ImuSample& sample) const;
};

// For the sections other modules own (core/force): the same errors as this file's —
// CalibrationFileError("<source>: key '<key>': expected <expected>") — and the unknown-key check.
[[noreturn]] void fail_calibration_key(const std::string& source, const std::string& key,
                                       const std::string& expected);
void check_calibration_keys(const Json::Value& object, const std::string& source,
                            const std::string& prefix, const std::set<std::string>& allowed);

// $XDG_DATA_HOME/cubexr/devices/<id>.json (XDG_DATA_HOME unset or empty: $HOME/.local/share).
// Throws std::invalid_argument for an id that is not a plain file name ([A-Za-z0-9_.-], not
// starting with '.') and std::runtime_error when neither variable is set.
std::filesystem::path calibration_file_path(std::string_view device_id);

// Throws CalibrationFileError when `path` exists and is not a regular file (a device such as
// /dev/full, a FIFO, a folder): such a path is neither read nor replaced. Load and save check it
// too; call it first to refuse before a long recording.
void check_calibration_path(const std::filesystem::path& path);

// Throw CalibrationFileError naming `source` (the file) and the key.
ImuCalibration parse_calibration(const std::string& json_text, const std::string& source);
// Throws CalibrationFileError naming the file (unreadable, not a regular file, malformed).
ImuCalibration load_calibration(const std::filesystem::path& path);
// Writes atomically (temporary file + rename), creating the directories; sets saved_utc. Throws
// CalibrationFileError naming the file when it cannot be written (the temporary is removed).
void save_calibration(const std::filesystem::path& path, ImuCalibration& calibration);
// Throws std::invalid_argument when force_json is not empty and not a JSON object.
std::string to_json(const ImuCalibration& calibration);

}  // namespace cubexr::imu

#include "tools/studio/calibration_guide.hpp"

#include <algorithm>
#include <stdexcept>

#include "core/force/force_calibration_file.hpp"
#include "core/imu/calibration_store.hpp"
#include "tools/calibration/force_calibration_run.hpp"
#include "tools/calibration/imu_calibration_run.hpp"

namespace cubexr::tools::studio {

const char* calibration_name(CalibrationKind kind) {
  switch (kind) {
    case CalibrationKind::kGyro:
      return "gyroscope";
    case CalibrationKind::kAccel:
      return "accelerometer";
    case CalibrationKind::kMag:
      return "magnetometer";
    case CalibrationKind::kForce:
      return "force sensors";
  }
  return "?";
}

// The command line's engine for the kind.
class CalibrationGuide::Engine {
 public:
  std::optional<calibration::ImuCalibrationRun> imu;
  std::optional<calibration::ForceCalibrationRun> force;
};

namespace {

const char* title_of(CalibrationKind kind) {
  switch (kind) {
    case CalibrationKind::kGyro:
      return "gyroscope calibration: keep the cube still";
    case CalibrationKind::kAccel:
      return "accelerometer calibration: each face up in turn, held still";
    case CalibrationKind::kMag:
      return "magnetometer calibration: turn the cube every way";
    case CalibrationKind::kForce:
      return "force calibration: known weights on each sensor (space: placed)";
  }
  return "";
}

}  // namespace

CalibrationGuide::CalibrationGuide(CalibrationKind kind, const CalibrationGuideParams& params)
    : kind_(kind), params_(params), engine_(std::make_unique<Engine>()) {
  if (!params.calibration_file && params.device_id.empty()) {
    throw std::invalid_argument("calibration guide: no device id to name the calibration file");
  }
  panel_.title = title_of(kind);
  if (kind == CalibrationKind::kForce) {
    calibration::ForceCalibrationRun::Params p;
    p.weights_n = params.weights_n;
    p.wait_for_confirm = false;  // a stable new level starts a step; space starts it at once
    p.divider = params.divider;
    engine_->force.emplace(p);
    if (const auto* step = engine_->force->current_step()) panel_.advice = step->prompt;
  } else {
    calibration::ImuCalibrationRun::Params p;
    p.sensor = kind == CalibrationKind::kGyro    ? calibration::ImuSensor::kGyro
               : kind == CalibrationKind::kAccel ? calibration::ImuSensor::kAccel
                                                 : calibration::ImuSensor::kMag;
    engine_->imu.emplace(p);
    panel_.advice = "waiting for samples";
  }
}

CalibrationGuide::~CalibrationGuide() = default;

void CalibrationGuide::add_imu(const protocol::ImuSample& raw) {
  if (panel_.finished || !engine_->imu) return;
  const calibration::Progress& p = engine_->imu->add(raw);
  panel_.fraction = p.fraction;
  panel_.advice = p.advice;
  if (p.done || p.time_up) finish();
}

void CalibrationGuide::add_force(const protocol::ForceSample& sample) {
  if (panel_.finished || !engine_->force) return;
  const calibration::Progress& p = engine_->force->add(sample);
  // The whole run's progress: the steps done plus the current one's stable fraction.
  panel_.fraction = (static_cast<double>(p.step) + (p.step < p.steps ? p.fraction : 0.0)) /
                    static_cast<double>(std::max<std::size_t>(1, p.steps));
  panel_.advice = p.advice;
  if (!p.event.empty()) panel_.result_lines.push_back(p.event);
  if (p.done || p.time_up) finish();
}

void CalibrationGuide::confirm() {
  if (engine_->force && !panel_.finished) engine_->force->confirm();
}

void CalibrationGuide::finish() {
  panel_.finished = true;
  const std::filesystem::path path = params_.calibration_file
                                         ? *params_.calibration_file
                                         : imu::calibration_file_path(params_.device_id);
  try {
    imu::ImuCalibration file;
    if (std::filesystem::exists(path)) file = imu::load_calibration(path);  // keep other sections
    if (!params_.device_id.empty()) file.device_id = params_.device_id;
    calibration::Result result;
    if (engine_->imu) {
      result = engine_->imu->finish(file);
    } else {
      force::ForceCalibration force = force::force_calibration_of(file, path.string());
      result = engine_->force->finish(force);
      if (result.ok) force::set_force_calibration(file, force);
    }
    panel_.result_lines.insert(panel_.result_lines.end(), result.lines.begin(), result.lines.end());
    panel_.plot = result.plot;
    if (!result.ok) {
      panel_.failed = true;
      panel_.advice = "not calibrated: " + result.error;
      return;
    }
    imu::save_calibration(path, file);
    panel_.fraction = 1.0;
    panel_.advice = "saved " + path.string() + " (applied at the next start)";
  } catch (const std::exception& e) {
    panel_.failed = true;
    panel_.advice = std::string("not saved: ") + e.what();
  }
}

}  // namespace cubexr::tools::studio

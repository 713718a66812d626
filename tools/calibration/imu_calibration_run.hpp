// A guided calibration of one IMU sensor on a live stream (or a recording): the samples go in one
// at a time, the progress comes out (gyroscope: rest time, imu::RestDetector; magnetometer:
// orientation coverage, imu::SphereCoverage about the running mid-range centre; accelerometer:
// faces put up and held, imu::AccelPositionCollector), and finish() fits the calibration into an
// imu::ImuCalibration with the figures and the plot. `cubexr calibrate gyro|mag|accel` and the
// studio's calibration panel both run it.
//
// Feed it the RAW stream (the calibration is fitted to raw readings). add() allocates only to
// store the sample (amortised vector growth); the progress it returns is reused.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "core/imu/accel_calibration.hpp"
#include "core/imu/calibration_store.hpp"
#include "core/imu/imu_csv.hpp"
#include "core/imu/mag_calibration.hpp"
#include "core/imu/rest_detector.hpp"
#include "core/protocol/samples.hpp"
#include "tools/calibration/progress.hpp"
#include "tools/calibration/result.hpp"

namespace cubexr::tools::calibration {

enum class ImuSensor { kGyro, kMag, kAccel };
const char* to_string(ImuSensor sensor);  // "gyro", "mag", "accel"
std::optional<ImuSensor> parse_imu_sensor(std::string_view name);

class ImuCalibrationRun {
 public:
  struct Params {
    ImuSensor sensor = ImuSensor::kGyro;
    // Gyroscope: seconds of uninterrupted rest wanted. 30 s puts the bias's standard error far
    // below its drift and gives the Allan deviation taus up to ~10 s.
    double rest_goal_s = 30.0;
    // Seconds of stream after which the run stops without its goal (time_up); 0: the sensor's
    // default, gyroscope 4 x rest_goal_s + 10 s (room for a few restarts), magnetometer 30 s,
    // accelerometer 180 s (six faces at a relaxed pace).
    double time_limit_s = 0.0;
    // Magnetometer: the orientation coverage (fraction of imu::SphereCoverage's bins) to reach,
    // and the least recording time: a short fast sweep can hit the bins with too few samples
    // per bin for a good ellipsoid.
    double coverage_goal = 0.85;
    double mag_min_s = 10.0;
    // Magnetometer: the coverage is re-binned about the improved centre every this many
    // readings, so that early readings binned about a poor centre count right.
    std::size_t mag_rebin_every = 500;
    imu::MagFitMethod mag_method = imu::MagFitMethod::kEllipsoid;
    double field_uT = 0.0;  // known local field; 0: keep det(soft iron) = 1
    // Estimate the magnetometer-to-IMU rotation from the dip angle (needs a calibrated
    // accelerometer in the calibration passed to finish()).
    bool align = true;
  };

  explicit ImuCalibrationRun(const Params& params);

  // One live sample (host_time_ns is the time base). Returns the progress, valid until the next
  // call.
  const Progress& add(const protocol::ImuSample& raw_sample);
  // One row of a recording: stored for finish(), no progress (offline runs).
  void add_recorded(const imu::ImuCsvRow& row);

  const Progress& progress() const { return progress_; }
  std::size_t sample_count() const { return t_s_.size(); }
  // The time limit in effect (time_limit_s resolved).
  double time_limit_s() const;
  const Params& params() const { return params_; }

  // Fits the sensor from all samples so far and, when it succeeds, writes it into `cal` (the
  // other sensors' sections are kept; the existing section gives the "before" figures). A failed
  // fit leaves `cal` unchanged. Throws std::runtime_error only if the plot cannot be drawn (an
  // Allan deviation that is zero throughout).
  Result finish(imu::ImuCalibration& cal) const;

 private:
  void store(double t_s, const Eigen::Vector3d& gyr, const Eigen::Vector3d& acc,
             const Eigen::Vector3d* mag);
  void update_gyro(const Eigen::Vector3d& gyr, const Eigen::Vector3d& acc, double dt);
  void update_mag(bool new_reading, double t);
  void update_accel(const Eigen::Vector3d& gyr, const Eigen::Vector3d& acc, double dt);
  Result finish_gyro(imu::ImuCalibration& cal) const;
  Result finish_mag(imu::ImuCalibration& cal) const;
  Result finish_accel(imu::ImuCalibration& cal) const;

  Params params_;
  Progress progress_;
  // The samples, whatever their source (magnetometer: only valid readings, with the
  // accelerometer at each).
  std::vector<double> t_s_;
  std::vector<Eigen::Vector3d> gyr_rad_s_;
  std::vector<Eigen::Vector3d> acc_m_s2_;
  std::vector<Eigen::Vector3d> mag_uT_;
  std::vector<Eigen::Vector3d> mag_acc_m_s2_;
  // Live progress.
  bool started_ = false;
  int64_t first_ns_ = 0;
  double last_t_ = 0.0;
  imu::RestDetector rest_;
  imu::AccelPositionCollector positions_;
  imu::SphereCoverage coverage_;
  Eigen::Vector3d mag_lo_;
  Eigen::Vector3d mag_hi_;
};

}  // namespace cubexr::tools::calibration

// The prediction an application gets, measured (issue 14, part 6): a TrackerCore (single
// threaded, deterministic) fed by a simulated cube — a named core/sim motion after a rest, an
// MPU-9250 with the residual errors of a calibrated cube at 1 kHz, its gyro 2.9 ms late — and
// camera poses at 30 Hz (1 mm / 0.3° noise, 40 ms from exposure to arrival). Every 1/90 s while
// the position is tracked, the published snapshot is predicted `horizons` ahead, as
// xrLocateSpace at a display time does, and compared with the truth at that time in the camera
// frame — with the tracker's prediction and, on the same snapshot, at constant velocity (the
// baseline: its accelerations zeroed). Used by motion_extrapolation_test and bench_prediction.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/imu/sensor_delay.hpp"
#include "core/sim/eased_start_motion.hpp"
#include "core/sim/imu_simulator.hpp"
#include "core/sim/motion.hpp"
#include "core/sim/named_motions.hpp"
#include "core/tracker/tracker_core.hpp"

namespace cubexr::tracker::test {

struct PredictionScenario {
  std::string motion = "fast";
  uint64_t seed = 1;
  double hold_s = 2.0;    // at rest first: the world alignment
  double seconds = 10.0;  // of motion after the ramp
  std::vector<double> horizons_s{0.02, 0.04, 0.05};
  double query_rate_hz = 90.0;  // a headset's frame rate
  double camera_latency_s = 0.04;
  double camera_position_sigma_m = 0.001;
  double camera_rotation_sigma_rad = 0.3 * std::numbers::pi / 180.0;
  TrackerParams params;
};

// RMS errors per horizon: the tracker's prediction and constant velocity, on the same queries.
struct PredictionScore {
  double horizon_s = 0.0;
  size_t queries = 0;
  double position_rms_m = 0.0, rotation_rms_rad = 0.0;
  double cv_position_rms_m = 0.0, cv_rotation_rms_rad = 0.0;
};

inline Eigen::Isometry3d pose_of(const sim::MotionState& s) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = s.q_W_B.normalized().toRotationMatrix();
  T.translation() = s.p_W_B;
  return T;
}

inline std::vector<PredictionScore> run_prediction_scenario(const PredictionScenario& sc) {
  sim::EasedStartMotion::Params eased;
  eased.hold_s = sc.hold_s;
  const sim::EasedStartMotion motion(sim::make_motion(sc.motion, sc.seed), eased);
  const double t_end_s = sc.hold_s + eased.ramp_s + sc.seconds;

  vision::CubeModel model = vision::CubeModel::default_model();
  sim::ImuSimulator::Params imu_params;
  imu_params.T_B_I = model.T_B_I;
  imu_params.errors.imu_rate_hz = 1000.0;
  // What the calibrations leave (docs/accuracy.md, fusion): biases and scale factors well below
  // the data sheet's initial tolerances.
  imu_params.errors.gyro_bias_max_rad_s = 0.5 * std::numbers::pi / 180.0;
  imu_params.errors.acc_bias_max_m_s2 = Eigen::Vector3d::Constant(0.02 * 9.80665);
  imu_params.errors.gyro_scale_max = imu_params.errors.acc_scale_max = 0.005;
  imu_params.errors.gyro_misalignment_max = imu_params.errors.acc_misalignment_max = 0.002;
  sim::ImuSimulator imu(motion, imu_params, sc.seed);

  TrackerParams params = sc.params;
  params.load_device_calibration = false;
  TrackerCore core(params, model);

  // The camera 0.5 m in front of the motions' centre, looking at it along W's +y.
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
  T_W_C.linear().col(0) = Eigen::Vector3d::UnitX();
  T_W_C.linear().col(1) = -Eigen::Vector3d::UnitZ();
  T_W_C.linear().col(2) = Eigen::Vector3d::UnitY();
  T_W_C.translation() = sim::default_center_W_m() - 0.5 * Eigen::Vector3d::UnitY();
  const Eigen::Isometry3d T_C_W = T_W_C.inverse();

  constexpr int64_t kStartNs = 10'000'000'000;
  auto host_ns = [](double t) { return kStartNs + static_cast<int64_t>(std::llround(t * 1e9)); };
  std::mt19937_64 rng(sc.seed * 7919u + 3u);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto noise3 = [&](double sigma) {
    return Eigen::Vector3d(sigma * normal(rng), sigma * normal(rng), sigma * normal(rng));
  };

  std::vector<PredictionScore> scores(sc.horizons_s.size());
  for (size_t h = 0; h < scores.size(); ++h) scores[h].horizon_s = sc.horizons_s[h];
  std::vector<CameraObservation> in_flight;
  uint64_t frame = 0;
  double next_frame_s = 0.0, next_query_s = 0.0;
  const double dt_s = 1e-3;
  for (uint64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    if (t > t_end_s) break;
    const fwhost::PhysicalImuReading r = imu.imu_at(std::max(0.0, t - imu::kCubeGyroDelay_s));
    protocol::ImuSample s;
    s.host_time_ns = host_ns(t);
    for (int i = 0; i < 3; ++i) {
      s.gyr_rad_s[i] = r.gyr_rad_s[i];
      s.acc_m_s2[i] = r.acc_m_s2[i];
    }
    core.add_imu(s);
    if (t + 1e-9 >= next_frame_s) {
      next_frame_s = static_cast<double>(++frame) / 30.0;
      CameraObservation o;
      o.t_exposure_ns = host_ns(t);
      o.t_arrival_ns = host_ns(t + sc.camera_latency_s);
      o.frame_index = frame;
      o.ok = true;
      const Eigen::Isometry3d T_C_B = T_C_W * pose_of(motion.at(t));
      const Eigen::Vector3d d = noise3(sc.camera_rotation_sigma_rad);
      o.q_C_B = (Eigen::Quaterniond(Eigen::AngleAxisd(d.norm(), d.normalized())) *
                 Eigen::Quaterniond(T_C_B.rotation()))
                    .normalized();
      o.p_C_B = T_C_B.translation() + noise3(sc.camera_position_sigma_m);
      o.has_covariance = true;
      o.covariance.setZero();
      o.covariance.diagonal() << Eigen::Vector3d::Constant(
          std::pow(sc.camera_rotation_sigma_rad, 2)),
          Eigen::Vector3d::Constant(std::pow(sc.camera_position_sigma_m, 2));
      in_flight.push_back(o);
    }
    // Measurements reach the tracker at their arrival, as from the camera thread.
    for (auto it = in_flight.begin(); it != in_flight.end();) {
      if (it->t_arrival_ns <= s.host_time_ns) {
        core.add_observation(*it);
        it = in_flight.erase(it);
      } else {
        ++it;
      }
    }
    core.apply_pending();
    if (t + 1e-9 < next_query_s) continue;
    next_query_s = t + 1.0 / sc.query_rate_hz;
    const PoseSnapshot snapshot = core.snapshot(protocol::LinkState::kStreaming);
    if (!snapshot.position_tracked || !snapshot.world_aligned || t < sc.hold_s) continue;
    PoseSnapshot constant_velocity = snapshot;
    constant_velocity.acceleration_persistence_s = 0.0;
    constant_velocity.angular_acceleration_persistence_s = 0.0;
    for (PredictionScore& score : scores) {
      const int64_t at_ns =
          snapshot.t_ns + static_cast<int64_t>(std::llround(score.horizon_s * 1e9));
      const Eigen::Isometry3d truth =
          T_C_W * pose_of(motion.at(static_cast<double>(at_ns - kStartNs) * 1e-9));
      const auto error = [&](const PoseSnapshot& from, double& p2, double& r2) {
        const PoseSnapshot at = predict(from, at_ns, params.predict_horizon_s);
        const Eigen::Isometry3d T = at.T_C_W() * at.T_W_B();
        p2 += (T.translation() - truth.translation()).squaredNorm();
        r2 += std::pow(Eigen::AngleAxisd(T.rotation().transpose() * truth.rotation()).angle(), 2);
      };
      error(snapshot, score.position_rms_m, score.rotation_rms_rad);
      error(constant_velocity, score.cv_position_rms_m, score.cv_rotation_rms_rad);
      ++score.queries;
    }
  }
  for (PredictionScore& score : scores) {
    const double n = static_cast<double>(std::max<size_t>(score.queries, 1));
    score.position_rms_m = std::sqrt(score.position_rms_m / n);
    score.rotation_rms_rad = std::sqrt(score.rotation_rms_rad / n);
    score.cv_position_rms_m = std::sqrt(score.cv_position_rms_m / n);
    score.cv_rotation_rms_rad = std::sqrt(score.cv_rotation_rms_rad / n);
  }
  return scores;
}

}  // namespace cubexr::tracker::test

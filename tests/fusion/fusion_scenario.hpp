// An analytic trajectory for the fusion tests (both modes): the IMU frame I moves on a smooth path in W
// while turning about three axes; its IMU readings (gyro = body rate, acc = R_W_Iᵀ(a_W − g_W))
// and the camera poses of M (T_W_M = T_W_I ⊗ T_I_M) are computed exactly from the same functions.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <numbers>
#include <random>

#include "core/fusion/pose_fusion.hpp"
#include "core/imu/strapdown.hpp"

namespace cubexr::fusion::test {

struct Truth {
  Eigen::Quaterniond q_W_I;
  Eigen::Vector3d p_W_I, v_W_I, a_W;
  Eigen::Vector3d w_I;
};

// p(t) = c + Σ A sin(ωt + φ) per axis; R_W_I = Rz(α) Ry(β) Rx(γ) with sinusoidal angles.
// Peak acceleration ≈ 1 m/s², peak rate ≈ 1.7 rad/s. still: the pose at t = 0, not moving.
inline Truth trajectory(double t, bool still) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  struct Sine {
    double amplitude, frequency_hz, phase;
    double f(double s) const { return amplitude * std::sin(kTwoPi * frequency_hz * s + phase); }
    double d(double s) const {
      return amplitude * kTwoPi * frequency_hz * std::cos(kTwoPi * frequency_hz * s + phase);
    }
    double dd(double s) const {
      const double w = kTwoPi * frequency_hz;
      return -amplitude * w * w * std::sin(w * s + phase);
    }
  };
  const Sine px{0.10, 0.5, 0.0}, py{0.08, 0.4, 0.5}, pz{0.05, 0.7, 0.2};
  const Sine yaw{0.8, 0.3, 0.0}, pitch{0.4, 0.45, 0.3}, roll{0.5, 0.35, 1.0};
  const double s = still ? 0.0 : t;
  const double k = still ? 0.0 : 1.0;  // derivatives vanish at rest
  Truth out;
  out.p_W_I = Eigen::Vector3d(px.f(s), 0.5 + py.f(s), 0.2 + pz.f(s));
  out.v_W_I = k * Eigen::Vector3d(px.d(s), py.d(s), pz.d(s));
  out.a_W = k * Eigen::Vector3d(px.dd(s), py.dd(s), pz.dd(s));
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(yaw.f(s), Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(pitch.f(s), Eigen::Vector3d::UnitY()).matrix();
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(roll.f(s), Eigen::Vector3d::UnitX()).matrix();
  out.q_W_I = Eigen::Quaterniond(rz * ry * rx).normalized();
  // Ṙ = R[ω_I]× for R = Rz Ry Rx: ω_I = Rxᵀ Ryᵀ α̇ z + Rxᵀ β̇ y + γ̇ x.
  out.w_I = k * (rx.transpose() * ry.transpose() * Eigen::Vector3d(0, 0, yaw.d(s)) +
                 rx.transpose() * Eigen::Vector3d(0, pitch.d(s), 0) +
                 Eigen::Vector3d(roll.d(s), 0, 0));
  return out;
}

// A mounting with both a rotation and a lever arm, so that T_I_M is really used.
inline Eigen::Isometry3d test_T_I_M() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  T.translation() = Eigen::Vector3d(0.02, -0.015, 0.03);
  return T;
}

// The fusion setup for test_T_I_M(), lever arm known.
inline FusionSetup known_setup() {
  FusionSetup setup;
  setup.T_I_M = test_T_I_M();
  setup.lever_arm_known = true;
  return setup;
}

struct Scenario {
  double duration_s = 5.0;
  bool still = false;
  double imu_rate_hz = 1000.0;
  double camera_rate_hz = 30.0;
  Eigen::Isometry3d T_I_M = test_T_I_M();
  Eigen::Vector3d acc_bias_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyr_bias_rad_s = Eigen::Vector3d::Zero();
  double acc_noise_m_s2 = 0.0;   // per sample, per axis
  double gyr_noise_rad_s = 0.0;  // per sample, per axis
  double camera_position_noise_m = 0.0;
  double camera_rotation_noise_rad = 0.0;
  // No camera frames with exposure in [occlusion_start_s, occlusion_end_s).
  double occlusion_start_s = -1.0;
  double occlusion_end_s = -1.0;
  // Arrival = exposure + latency; a pose is given after the first IMU sample at/after arrival.
  double camera_latency_s = 0.0;
  // The IMU's readings lag the motion (its low-pass filter): the sample stamped t reads the
  // motion at t − imu_delay_s, while camera exposures are stamped with true time.
  double imu_delay_s = 0.0;
  uint64_t seed = 7;
};

struct Step {
  double t_s;
  Truth truth;
  Eigen::Quaterniond q_W_M;  // truth of M
  Eigen::Vector3d p_W_M, v_W_M;
  bool camera_applied;  // a camera pose was given (and applied) at this step
};

inline int64_t sample_time_ns(uint64_t k, double rate_hz) {
  return static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e9 / rate_hz));
}

// Feeds the scenario to `fusion` (camera poses arrive at exposure + latency, right after the IMU
// sample of that time) and calls `on_step` after every IMU sample.
inline void run_scenario(PoseFusion& fusion, const Scenario& sc,
                         const std::function<void(const Step&)>& on_step) {
  std::mt19937_64 rng(sc.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto noise3 = [&](double sigma) {
    return Eigen::Vector3d(sigma * normal(rng), sigma * normal(rng), sigma * normal(rng));
  };
  const Eigen::Quaterniond q_I_M(sc.T_I_M.rotation());
  const Eigen::Vector3d p_I_M = sc.T_I_M.translation();
  const auto n = static_cast<uint64_t>(std::llround(sc.duration_s * sc.imu_rate_hz));
  uint64_t frame = 0;
  int64_t next_frame_ns = 0;
  std::deque<CameraPose> in_flight;
  const auto latency_ns = static_cast<int64_t>(std::llround(sc.camera_latency_s * 1e9));
  for (uint64_t k = 0; k <= n; ++k) {
    const int64_t t_ns = sample_time_ns(k, sc.imu_rate_hz);
    const double t_s = static_cast<double>(t_ns) * 1e-9;
    const Truth tr = trajectory(t_s, sc.still);
    const Truth sensed = sc.imu_delay_s > 0.0 ? trajectory(t_s - sc.imu_delay_s, sc.still) : tr;
    ImuSample imu;
    imu.t_ns = t_ns;
    imu.gyr_rad_s = sensed.w_I + sc.gyr_bias_rad_s + noise3(sc.gyr_noise_rad_s);
    imu.acc_m_s2 = sensed.q_W_I.conjugate() * (sensed.a_W - imu::gravity_W_m_s2()) +
                   sc.acc_bias_m_s2 + noise3(sc.acc_noise_m_s2);
    fusion.add_imu(imu);

    Step step;
    step.t_s = t_s;
    step.truth = tr;
    step.q_W_M = tr.q_W_I * q_I_M;
    step.p_W_M = tr.p_W_I + tr.q_W_I * p_I_M;
    step.v_W_M = tr.v_W_I + (tr.q_W_I * tr.w_I).cross(tr.q_W_I * p_I_M);
    step.camera_applied = false;
    // Frames on the IMU grid: the first IMU sample at or after each 1/rate instant.
    if (t_ns >= next_frame_ns) {
      const bool occluded = t_s >= sc.occlusion_start_s && t_s < sc.occlusion_end_s;
      if (!occluded) {
        CameraPose cam;
        cam.t_exposure_ns = t_ns;
        cam.t_arrival_ns = t_ns + latency_ns;
        // Rotation noise: a small rotation on the left (in W), as CameraPose's covariance reads.
        const Eigen::Vector3d r = noise3(sc.camera_rotation_noise_rad);
        const Eigen::Quaterniond q_noise =
            r.norm() > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(r.norm(), r.normalized()))
                           : Eigen::Quaterniond::Identity();
        cam.q_W_M = (q_noise * step.q_W_M).normalized();
        cam.p_W_M = step.p_W_M + noise3(sc.camera_position_noise_m);
        in_flight.push_back(cam);
      }
      ++frame;
      next_frame_ns = sample_time_ns(frame, sc.camera_rate_hz);
    }
    while (!in_flight.empty() && in_flight.front().t_arrival_ns <= t_ns) {
      step.camera_applied = fusion.add_camera(in_flight.front()) || step.camera_applied;
      in_flight.pop_front();
    }
    on_step(step);
  }
}

// Passes everything to an inner fusion, the IMU samples through `tamper` first: a knock, a
// bias that changes in the dark.
class ImuTamperer : public PoseFusion {
 public:
  explicit ImuTamperer(PoseFusion& inner) : inner_(inner) {}
  std::string_view name() const override { return "tampered"; }
  bool add_imu(const ImuSample& s) override { return inner_.add_imu(tamper(s)); }
  bool add_camera(const CameraPose& c) override { return inner_.add_camera(c); }
  FusedPose pose() const override { return inner_.pose(); }
  FusedPose predict(int64_t t) const override { return inner_.predict(t); }
  FusionStats stats() const override { return inner_.stats(); }
  void reset() override { inner_.reset(); }

 protected:
  virtual ImuSample tamper(const ImuSample& s) const = 0;

 private:
  PoseFusion& inner_;
};

inline double rotation_error_rad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd((a.conjugate() * b).normalized()).angle();
}

}  // namespace cubexr::fusion::test

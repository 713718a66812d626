// Shared by the tracker tests: the analytic trajectory of tests/fusion/fusion_scenario.hpp eased
// out of a rest, a camera looking at it, and a driver that pushes IMU samples and camera
// measurements into a tracker in lock step (it waits until the tracker has consumed them, so the
// outcome does not depend on the machine's speed).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <thread>

#include "core/tracker/tracker.hpp"
#include "tests/fusion/fusion_scenario.hpp"

namespace cubexr::tracker::test {

using fusion::test::Truth;
using fusion::test::trajectory;
using namespace std::chrono_literals;

inline constexpr double kDeg = std::numbers::pi / 180.0;
inline constexpr int64_t kBaseNs = 50'000'000'000;  // host time of motion time 0

// The analytic trajectory of fusion_scenario.hpp, still until t0_s and then easing into motion
// over ramp_s (a time warp s(t) with s' = smoothstep, so velocity and acceleration start at zero
// and the IMU and the camera see the same, twice differentiable, motion).
inline Truth eased(double t, double t0_s = 1.5, double ramp_s = 1.0) {
  if (t <= t0_s) return trajectory(0.0, true);
  const double u = std::min((t - t0_s) / ramp_s, 1.0);
  const double sp = u < 1.0 ? u * u * (3.0 - 2.0 * u) : 1.0;
  const double spp = u < 1.0 ? 6.0 * u * (1.0 - u) / ramp_s : 0.0;
  const double s = u < 1.0 ? ramp_s * (u * u * u - 0.5 * u * u * u * u) : 0.5 * ramp_s + (t - t0_s - ramp_s);
  Truth tr = trajectory(s, false);
  tr.a_W = tr.a_W * sp * sp + tr.v_W_I * spp;
  tr.v_W_I *= sp;
  tr.w_I *= sp;
  return tr;
}

// The camera, in the trajectory's world: 0.6 m behind the motion's centre, looking along +y,
// pitched down 15° and rolled 5°.
inline Eigen::Isometry3d camera_T_W_C() {
  const double pitch = 15 * kDeg;
  const Eigen::Vector3d z(0, std::cos(pitch), -std::sin(pitch));
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = z.cross(Eigen::Vector3d::UnitX());
  R.col(2) = z;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R * Eigen::AngleAxisd(5 * kDeg, Eigen::Vector3d::UnitZ()).matrix();
  T.translation() = Eigen::Vector3d(0.0, 0.5, 0.2) - 0.6 * z;
  return T;
}

// The cube model whose IMU mount is the scenario's T_I_M⁻¹ (M = B).
inline vision::CubeModel scenario_model() {
  vision::CubeModel model = vision::CubeModel::default_model();
  model.T_B_I = fusion::test::test_T_I_M().inverse();
  return model;
}

inline Eigen::Isometry3d truth_T_W_B(const Truth& tr) {
  Eigen::Isometry3d T_W_I = Eigen::Isometry3d::Identity();
  T_W_I.linear() = tr.q_W_I.toRotationMatrix();
  T_W_I.translation() = tr.p_W_I;
  return T_W_I * fusion::test::test_T_I_M();
}

inline double rotation_error(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// Pushes the trajectory's samples and frames and waits for the tracker to consume them.
class LockStep {
 public:
  LockStep(Tracker& tracker, InjectedSampleSource& imu, InjectedCameraInput* camera)
      : tracker_(tracker), imu_(imu), camera_(camera) {}

  double t_s() const { return static_cast<double>(k_) * 1e-3; }

  // IMU at 1 kHz and frames at 30 Hz (when a camera is there) up to t_end_s; frames are empty
  // (no cube) while `visible` is false. `on_frame` runs after each frame has been consumed.
  void run(double t_end_s, bool visible, const std::function<void(double)>& on_frame = {}) {
    while (t_s() <= t_end_s) {
      const double t = t_s();
      const Truth tr = eased(t);
      protocol::ImuSample s;
      s.host_time_ns = time_ns(t);
      const Eigen::Vector3d gyr = tr.w_I + gyr_bias_ + noise3(0.003);
      const Eigen::Vector3d acc = tr.q_W_I.conjugate() * (tr.a_W - imu::gravity_W_m_s2()) + noise3(0.03);
      for (int i = 0; i < 3; ++i) {
        s.gyr_rad_s[i] = gyr[i];
        s.acc_m_s2[i] = acc[i];
      }
      push_imu(s);
      ++k_;
      if (t + 1e-9 >= next_frame_s_) {
        next_frame_s_ = static_cast<double>(++frame_) / 30.0;
        if (camera_ != nullptr) {
          camera_->push(observation(t, tr, visible));
          ++frames_pushed_;
        }
        wait_consumed();
        if (on_frame) on_frame(t);
      }
    }
    wait_consumed();
  }

  CameraObservation observation(double t, const Truth& tr, bool visible) {
    CameraObservation o;
    o.t_exposure_ns = time_ns(t);
    o.t_arrival_ns = o.t_exposure_ns;
    o.frame_index = frame_;
    o.ok = visible;
    if (!visible) return o;
    const Eigen::Isometry3d T_C_B = camera_T_W_C().inverse() * truth_T_W_B(tr);
    const Eigen::Vector3d r = noise3(0.2 * kDeg);
    o.q_C_B = (Eigen::Quaterniond(Eigen::AngleAxisd(r.norm(), r.normalized())) *
               Eigen::Quaterniond(T_C_B.rotation()))
                  .normalized();
    o.p_C_B = T_C_B.translation() + noise3(0.001);
    o.has_covariance = true;
    o.covariance.setZero();
    o.covariance.diagonal() << Eigen::Vector3d::Constant(std::pow(0.2 * kDeg, 2)),
        Eigen::Vector3d::Constant(1e-6);
    return o;
  }

  void wait_consumed() {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (std::chrono::steady_clock::now() < deadline) {
      const TrackerStats st = tracker_.stats();
      if (st.imu_samples == imu_pushed_ && st.camera_observations == frames_pushed_) return;
      std::this_thread::sleep_for(100us);
    }
    FAIL() << "the tracker did not consume the samples within 60 s";
  }

  static int64_t time_ns(double t) { return kBaseNs + static_cast<int64_t>(std::llround(t * 1e9)); }
  void set_gyro_bias(const Eigen::Vector3d& b) { gyr_bias_ = b; }

 private:
  void push_imu(const protocol::ImuSample& s) {
    while (!imu_.push_imu(s)) std::this_thread::sleep_for(100us);
    ++imu_pushed_;
  }
  Eigen::Vector3d noise3(double sigma) {
    return Eigen::Vector3d(sigma * normal_(rng_), sigma * normal_(rng_), sigma * normal_(rng_));
  }

  Tracker& tracker_;
  InjectedSampleSource& imu_;
  InjectedCameraInput* camera_;
  uint64_t k_ = 0, frame_ = 0;
  double next_frame_s_ = 0.0;
  uint64_t imu_pushed_ = 0, frames_pushed_ = 0;
  Eigen::Vector3d gyr_bias_ = Eigen::Vector3d::Zero();
  std::mt19937_64 rng_{11};
  std::normal_distribution<double> normal_{0.0, 1.0};
};

struct Rig {
  InjectedSampleSource* imu = nullptr;
  InjectedCameraInput* camera = nullptr;
  std::unique_ptr<Tracker> tracker;
};

inline Rig make_rig(bool with_camera, const TrackerParams& params = TrackerParams{}) {
  Rig rig;
  auto imu = std::make_unique<InjectedSampleSource>();
  rig.imu = imu.get();
  TrackerSetup setup;
  setup.model = scenario_model();
  if (with_camera) {
    auto camera = std::make_unique<InjectedCameraInput>();
    rig.camera = camera.get();
    setup.camera = std::move(camera);
  }
  rig.tracker = std::make_unique<Tracker>(std::move(imu), std::move(setup), params);
  return rig;
}

}  // namespace cubexr::tracker::test

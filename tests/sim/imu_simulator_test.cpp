#include "core/sim/imu_simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/sim/earth_field.hpp"
#include "core/sim/motion.hpp"
#include "core/sim/named_motions.hpp"
#include "core/sim/so3.hpp"
#include "firmware/host/imu_physics.hpp"

namespace cubexr::sim {
namespace {

ImuSimulator::Params ideal_params() {
  ImuSimulator::Params p;
  p.errors = ImuErrorModel::Params::ideal();
  return p;
}

Eigen::Vector3d acc_of(const fwhost::PhysicalImuReading& r) {
  return {r.acc_m_s2[0], r.acc_m_s2[1], r.acc_m_s2[2]};
}
Eigen::Vector3d gyr_of(const fwhost::PhysicalImuReading& r) {
  return {r.gyr_rad_s[0], r.gyr_rad_s[1], r.gyr_rad_s[2]};
}
Eigen::Vector3d mag_of(fwhost::ImuPhysics& imu, double t) {
  double m[3];
  imu.mag_at(t, m);
  return {m[0], m[1], m[2]};
}

// Rotation about the body z axis at the origin with angle(t) = rate0 t + 1/2 accel t^2.
class SpinMotion final : public Motion {
 public:
  SpinMotion(double rate0, double accel) : rate0_(rate0), accel_(accel) {}
  MotionState at(double t) const override {
    MotionState s;
    s.t_s = t;
    s.q_W_B = exp_so3(Eigen::Vector3d::UnitZ() * (rate0_ * t + 0.5 * accel_ * t * t));
    s.w_B = Eigen::Vector3d::UnitZ() * (rate0_ + accel_ * t);
    s.alpha_B = Eigen::Vector3d::UnitZ() * accel_;
    return s;
  }

 private:
  double rate0_, accel_;
};

TEST(ImuSimulator, IdealAtRestReadsGravityUpZeroRateAndTheEarthField) {
  const auto rest = make_motion("rest", 1);
  ImuSimulator sim(*rest, ideal_params(), 1);
  fwhost::ImuPhysics& imu = sim;  // used through the chip model's interface
  const Eigen::Vector3d m_W = EarthField::field_W_uT({});
  EXPECT_NEAR(m_W.norm(), 48.0, 1e-12);
  EXPECT_NEAR(m_W.z(), -48.0 * std::sin(60.0 * kDegToRad), 1e-12);
  EXPECT_NEAR(m_W.x(), 48.0 * std::cos(60.0 * kDegToRad), 1e-12);
  for (int k = 0; k < 100; ++k) {
    const double t = 1e-3 * k;
    const auto r = imu.imu_at(t);
    EXPECT_LT((acc_of(r) - Eigen::Vector3d(0.0, 0.0, 9.80665)).norm(), 1e-12);
    EXPECT_EQ(gyr_of(r), Eigen::Vector3d::Zero());
    EXPECT_EQ(r.temp_c, 25.0);
    EXPECT_LT((mag_of(imu, t) - m_W).norm(), 1e-12);
  }
}

TEST(ImuSimulator, TiltedPoseAndMountRotateTheReadings) {
  RestMotion::Params rp;
  rp.q_W_B = Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, -1, 2).normalized()));
  const RestMotion rest(rp);
  ImuSimulator::Params p = ideal_params();
  p.T_B_I.linear() =
      Eigen::AngleAxisd((0.5 * std::numbers::pi), Eigen::Vector3d::UnitX()).toRotationMatrix();
  p.earth.heading_rad = 0.8;
  ImuSimulator sim(rest, p, 2);
  const Eigen::Matrix3d R_I_W =
      p.T_B_I.linear().transpose() * rp.q_W_B.toRotationMatrix().transpose();
  const auto r = sim.imu_at(0.0);
  EXPECT_LT((acc_of(r) - R_I_W * Eigen::Vector3d(0, 0, 9.80665)).norm(), 1e-12);
  EXPECT_NEAR(acc_of(r).norm(), 9.80665, 1e-12);
  EXPECT_LT((mag_of(sim, 0.0) - R_I_W * EarthField::field_W_uT(p.earth)).norm(), 1e-12);
  EXPECT_LT((sim.truth_at(0.0).mag_uT - R_I_W * EarthField::field_W_uT(p.earth)).norm(), 1e-12);
}

TEST(ImuSimulator, LeverArmOnAPureRotation) {
  // Chip 3 cm off the spin axis: centripetal -w^2 r and tangential alpha x r on top of gravity.
  const double accel = 2.0;
  const SpinMotion spin(1.5, accel);
  ImuSimulator::Params p = ideal_params();
  p.T_B_I.translation() = Eigen::Vector3d(0.03, 0.0, 0.0);
  ImuSimulator sim(spin, p, 3);
  for (double t : {0.0, 0.25, 1.0, 2.5}) {
    const double w = 1.5 + accel * t;
    const Eigen::Vector3d expected(-w * w * 0.03, accel * 0.03, 9.80665);
    const auto r = sim.imu_at(t);
    EXPECT_LT((acc_of(r) - expected).norm(), 1e-12) << t;
    EXPECT_LT((gyr_of(r) - Eigen::Vector3d(0, 0, w)).norm(), 1e-12) << t;
  }
  // Off the axis but on it (along z): no lever-arm term.
  ImuSimulator::Params on_axis = ideal_params();
  on_axis.T_B_I.translation() = Eigen::Vector3d(0.0, 0.0, 0.05);
  ImuSimulator sim_on_axis(spin, on_axis, 3);
  EXPECT_LT((acc_of(sim_on_axis.imu_at(1.0)) - Eigen::Vector3d(0, 0, 9.80665)).norm(), 1e-12);
}

TEST(ImuSimulator, LeverArmInARotatedMountUsesTheRightFrames) {
  // Same spin, chip mounted rotated 90 deg about z: the readings are the body ones in I.
  const SpinMotion spin(2.0, 0.0);
  ImuSimulator::Params p = ideal_params();
  p.T_B_I.translation() = Eigen::Vector3d(0.0, 0.02, 0.0);
  p.T_B_I.linear() =
      Eigen::AngleAxisd((0.5 * std::numbers::pi), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  ImuSimulator sim(spin, p, 3);
  const Eigen::Vector3d f_B(0.0, -4.0 * 0.02, 9.80665);
  const Eigen::Vector3d f_I = p.T_B_I.linear().transpose() * f_B;
  EXPECT_LT((acc_of(sim.imu_at(0.7)) - f_I).norm(), 1e-12);
  EXPECT_NEAR(f_I.x(), -0.08, 1e-12);  // body -y is the chip's -x
}

TEST(ImuSimulator, IntegratedIdealReadingsReproduceTheFastTrajectory) {
  // Strapdown over 5 s at 1 kHz on the fast motion: the attitude from the gyro and the velocity
  // from the accelerometer (true attitude) follow the ground truth.
  const auto fast = make_motion("fast", 6);
  ImuSimulator::Params p = ideal_params();
  p.T_B_I.linear() =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  ImuSimulator sim(*fast, p, 6);
  const Eigen::Matrix3d R_B_I = p.T_B_I.linear();
  constexpr double kStep_s = 1e-3;
  Eigen::Quaterniond q_W_I = fast->at(0.0).q_W_B * Eigen::Quaterniond(R_B_I);
  Eigen::Vector3d v_W = fast->at(0.0).v_W;
  const Eigen::Vector3d g_W(0, 0, -9.80665);
  auto r0 = sim.imu_at(0.0);
  for (int k = 1; k <= 5000; ++k) {
    const double t = k * kStep_s;
    const auto r1 = sim.imu_at(t);
    const Eigen::Vector3d w0 = gyr_of(r0), w1 = gyr_of(r1);
    // Second-order attitude step with the coning term.
    q_W_I = (q_W_I * exp_so3(0.5 * kStep_s * (w0 + w1) + kStep_s * kStep_s / 12.0 * w0.cross(w1)))
                .normalized();
    const Eigen::Matrix3d R0 = fast->at(t - kStep_s).q_W_B.toRotationMatrix() * R_B_I;
    const Eigen::Matrix3d R1 = fast->at(t).q_W_B.toRotationMatrix() * R_B_I;
    v_W += 0.5 * kStep_s * ((R0 * acc_of(r0) + g_W) + (R1 * acc_of(r1) + g_W));
    r0 = r1;
  }
  const MotionState end = fast->at(5.0);
  const Eigen::Quaterniond q_true = end.q_W_B * Eigen::Quaterniond(R_B_I);
  EXPECT_LT(q_W_I.angularDistance(q_true), 0.05 * kDegToRad);
  EXPECT_LT((v_W - end.v_W).norm(), 2e-3);
}

TEST(ImuSimulator, ErrorsOnTopOfTheTruth) {
  const auto rest = make_motion("rest", 1);
  ImuSimulator::Params p;  // datasheet defaults
  ImuSimulator sim(*rest, p, 21);
  const auto& c = sim.errors().constants();
  const ImuSimulator::Truth truth = sim.truth_at(0.5);
  Eigen::Vector3d acc_mean = Eigen::Vector3d::Zero(), gyr_mean = Eigen::Vector3d::Zero(),
                  mag_mean = Eigen::Vector3d::Zero();
  constexpr int kN = 4000;
  for (int k = 0; k < kN; ++k) {
    const double t = k * 1e-3;
    const auto r = sim.imu_at(t);
    acc_mean += acc_of(r) / kN;
    gyr_mean += gyr_of(r) / kN;
    if (k % 10 == 0) mag_mean += mag_of(sim, t) / (kN / 10);
  }
  // Means over 4 s: noise leaves sigma/sqrt(N); warm-up and walk add far less than that.
  const double acc_tol = 5.0 * sim.errors().acc_noise_std_m_s2() / std::sqrt(kN);
  const double gyr_tol = 5.0 * sim.errors().gyro_noise_std_rad_s() / std::sqrt(kN);
  EXPECT_LT((acc_mean - (c.acc_matrix() * truth.acc_m_s2 + c.acc_bias_m_s2)).cwiseAbs().maxCoeff(),
            acc_tol);
  EXPECT_LT((gyr_mean - c.gyro_bias_rad_s).cwiseAbs().maxCoeff(), gyr_tol);
  EXPECT_LT(
      (mag_mean - (c.mag_soft_iron * truth.mag_uT + c.mag_hard_iron_uT)).cwiseAbs().maxCoeff(),
      5.0 * p.errors.mag_noise_uT / std::sqrt(kN / 10));
  // And the errors are really there.
  EXPECT_GT((acc_mean - truth.acc_m_s2).norm(), 0.01);
  EXPECT_GT((mag_mean - truth.mag_uT).norm(), 1.0);
}

TEST(ImuSimulator, SameSeedIsBitIdenticalAndMagCallsDoNotPerturbTheImu) {
  const auto slow = make_motion("slow", 2);
  ImuSimulator a(*slow, ImuSimulator::Params{}, 99);
  ImuSimulator b(*slow, ImuSimulator::Params{}, 99);
  ImuSimulator imu_only(*slow, ImuSimulator::Params{}, 99);
  ImuSimulator other(*slow, ImuSimulator::Params{}, 100);
  bool differs = false;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * 1e-3;
    const auto ra = a.imu_at(t);
    const auto rb = b.imu_at(t);
    const auto ro = imu_only.imu_at(t);
    const auto rx = other.imu_at(t);
    EXPECT_EQ(acc_of(ra), acc_of(rb));
    EXPECT_EQ(gyr_of(ra), gyr_of(rb));
    EXPECT_EQ(acc_of(ra), acc_of(ro));
    EXPECT_EQ(gyr_of(ra), gyr_of(ro));
    differs = differs || acc_of(ra) != acc_of(rx);
    if (k % 10 == 0) {
      const Eigen::Vector3d ma = mag_of(a, t);
      EXPECT_EQ(ma, mag_of(b, t));
      differs = differs || ma != mag_of(other, t);
    }
  }
  EXPECT_TRUE(differs);
}

TEST(ImuSimulator, RejectsANonRigidMount) {
  const auto rest = make_motion("rest", 1);
  ImuSimulator::Params p;
  p.T_B_I.linear() = Eigen::Matrix3d::Identity() * 1.1;
  EXPECT_THROW(ImuSimulator(*rest, p, 1), std::invalid_argument);
  p.T_B_I.linear() = -Eigen::Matrix3d::Identity();  // a reflection
  EXPECT_THROW(ImuSimulator(*rest, p, 1), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::sim

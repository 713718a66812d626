#include "core/sim/simulated_cube.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/sim/motion.hpp"
#include "core/sim/scripted_motion.hpp"
#include "firmware/host/imu_physics.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::sim {
namespace {

TEST(SimulatedCube, DefaultsBundleASlowSqueezedCube) {
  SimulatedCube cube(SimulatedCube::Params{});
  const auto reference = make_motion("slow", 1);
  for (double t : {0.0, 1.5, 20.0}) {
    EXPECT_EQ(cube.truth(t).p_W_B, reference->at(t).p_W_B);
    EXPECT_EQ(cube.truth(t).q_W_B.coeffs(), reference->at(t).q_W_B.coeffs());
  }
  fwhost::ImuPhysics& imu = cube.imu();
  const fwhost::PhysicalImuReading r = imu.imu_at(0.0);
  const double g = std::sqrt(r.acc_m_s2[0] * r.acc_m_s2[0] + r.acc_m_s2[1] * r.acc_m_s2[1] +
                             r.acc_m_s2[2] * r.acc_m_s2[2]);
  EXPECT_NEAR(g, 9.81, 1.5);  // gravity, give or take the device's errors and slow motion
  double m[3];
  imu.mag_at(0.0, m);
  EXPECT_NEAR(std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]), 48.0, 30.0);
}

TEST(SimulatedCube, ForceChannelsFollowTheGrip) {
  SimulatedCube cube(SimulatedCube::Params{});
  int pressed = 0;
  for (double t = 0.0; t < 40.0; t += 0.01) {
    for (int c = 0; c < 3; ++c) {
      const double f = cube.grip_force_n(c, t);
      const uint16_t counts = cube.fsr_adc(c, t);
      if (f < 0.2) {
        EXPECT_LE(counts, 2) << t;
      } else {
        ++pressed;
        const double estimate =
            cube.fsr(c).force_from_voltage_n(cube.adc().voltage_from_counts(counts));
        EXPECT_NEAR(estimate, f, 0.05 * f + 0.01) << "channel " << c << " t " << t;
      }
    }
  }
  EXPECT_GT(pressed, 1000);
}

TEST(SimulatedCube, AuxiliaryChannelIsMidScale) {
  SimulatedCube cube(SimulatedCube::Params{});
  for (double t = 0.0; t < 5.0; t += 0.01) {
    const int counts = cube.fsr_adc(SimulatedCube::kAuxChannel, t);
    EXPECT_GE(counts, 511);
    EXPECT_LE(counts, 513);
  }
  EXPECT_THROW(cube.fsr_adc(4, 0.0), std::out_of_range);
  EXPECT_THROW(cube.fsr_adc(-1, 0.0), std::out_of_range);
  EXPECT_THROW(cube.fsr(3), std::out_of_range);
}

TEST(SimulatedCube, NoGripReadsNearZero) {
  SimulatedCube::Params p;
  p.grip = "none";
  SimulatedCube cube(p);
  for (double t = 0.0; t < 10.0; t += 0.01) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(cube.grip_force_n(c, t), 0.0);
      EXPECT_LE(cube.fsr_adc(c, t), 2);
    }
  }
}

TEST(SimulatedCube, SameParamsSameDeviceOtherSeedsDiffer) {
  SimulatedCube::Params p;
  p.motion = "fast";
  p.seed = 31;
  SimulatedCube a(p), b(p);
  p.seed = 32;
  SimulatedCube c(p);
  bool differs = false;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 1e-3;
    const auto ra = a.imu().imu_at(t);
    const auto rb = b.imu().imu_at(t);
    const auto rc = c.imu().imu_at(t);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(ra.acc_m_s2[i], rb.acc_m_s2[i]);
      EXPECT_EQ(ra.gyr_rad_s[i], rb.gyr_rad_s[i]);
      differs = differs || ra.gyr_rad_s[i] != rc.gyr_rad_s[i];
    }
    EXPECT_EQ(a.fsr_adc(k % 4, t), b.fsr_adc(k % 4, t));
  }
  EXPECT_TRUE(differs);
  EXPECT_NE(a.imu_simulator().errors().constants().gyro_bias_rad_s,
            c.imu_simulator().errors().constants().gyro_bias_rad_s);
}

TEST(SimulatedCube, TakesAScriptedMotionAndRejectsUnknownNames) {
  std::vector<TimedPose> keys = {
      {0.0, Eigen::Vector3d(0, 0.5, 0), Eigen::Quaterniond::Identity()},
      {1.0, Eigen::Vector3d(0.1, 0.5, 0), Eigen::Quaterniond::Identity()}};
  SimulatedCube scripted(SimulatedCube::Params{}, std::make_unique<ScriptedMotion>(keys));
  EXPECT_EQ(scripted.truth(2.0).p_W_B, Eigen::Vector3d(0.1, 0.5, 0));

  SimulatedCube::Params p;
  p.motion = "jog";
  EXPECT_THROW(SimulatedCube{p}, std::invalid_argument);
  p = {};
  p.grip = "pinch";
  EXPECT_THROW(SimulatedCube{p}, std::invalid_argument);
}

TEST(SimulatedCube, PlaysAMotionScriptWithItsGripAsWritten) {
  const cubexr::testing::TempDir dir("cubexr_sim_script");
  const std::string with_grip = dir.file("grip.csv");
  {
    std::ofstream out(with_grip);
    out << "t_s,x_m,y_m,z_m,qw,qx,qy,qz,grip_n\n"
        << "0,0,0.5,0,1,0,0,0,0\n1,0,0.5,0,1,0,0,0,0\n1.5,0,0.5,0,1,0,0,0,9\n"
        << "3,0.1,0.5,0,0,0,0,1,9\n";
  }
  SimulatedCube::Params p;
  p.motion = "script:" + with_grip;
  p.start_hold_s = 3.0;  // does not apply to a script
  p.pause_every_s = 2.0;
  SimulatedCube cube(p);
  EXPECT_EQ(cube.grip().kind(), GripProfile::Kind::kScripted);
  EXPECT_EQ(cube.truth(0.5).p_W_B, Eigen::Vector3d(0, 0.5, 0));
  EXPECT_EQ(cube.truth(5.0).p_W_B, Eigen::Vector3d(0.1, 0.5, 0));
  for (int c = 0; c < SimulatedCube::kForceChannels; ++c) {
    EXPECT_EQ(cube.grip_force_n(c, 0.5), 0.0);
    EXPECT_EQ(cube.grip_force_n(c, 2.0), 3.0);  // 9 N spread over 3 sensors
  }
  EXPECT_GT(cube.fsr_adc(0, 2.0), cube.fsr_adc(0, 0.5));

  const std::string no_grip = dir.file("pose.csv");
  {
    std::ofstream out(no_grip);
    out << "t_s,x_m,y_m,z_m,qw,qx,qy,qz\n0,0,0.5,0,1,0,0,0\n1,0,0.5,0,1,0,0,0\n";
  }
  p.motion = "script:" + no_grip;
  p.grip = "constant";
  EXPECT_EQ(SimulatedCube(p).grip().kind(), GripProfile::Kind::kConstant);
  p.motion = "script:" + dir.file("missing.csv");
  EXPECT_THROW(SimulatedCube{p}, std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::sim

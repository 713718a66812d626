// One simulated cube: its ground-truth motion, its MPU-9250 physics, its grip and its three
// FSR-406 channels behind the multiplexer, all from one seed. The firmware host (sim board) reads
// the IMU through imu() and the force channels through fsr_adc(); tests and benchmarks score
// estimates against truth() and grip_force_n().
//
// Seeding: the motion uses `seed` itself (make_motion(motion, seed) reproduces truth()); the IMU
// errors, the grip profile, each FSR's part-to-part spread and the ADC noise use sub-seeds of it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "core/sim/a0_adc.hpp"
#include "core/sim/earth_field.hpp"
#include "core/sim/fsr_model.hpp"
#include "core/sim/grip_profile.hpp"
#include "core/sim/imu_error_model.hpp"
#include "core/sim/imu_simulator.hpp"
#include "core/sim/motion.hpp"
#include "firmware/host/imu_physics.hpp"

namespace cubexr::sim {

class SimulatedCube {
 public:
  static constexpr int kForceChannels = 3;  // FSR on the +x, +y, +z faces (cube model)
  static constexpr int kAuxChannel = 3;     // the multiplexer's fourth input
  static constexpr int kMuxChannels = 4;

  struct Params {
    // A name of motion_names(), or "script:FILE.csv" (a motion script, scripted_motion.hpp: played
    // as written on the simulation clock; start_hold_s and the pauses do not apply to it, the
    // script holds its own rests; when the file has a grip_n column it replaces `grip`).
    std::string motion = "slow";
    // > 0: the cube lies still at the motion's start pose this long, then eases into the motion
    // over 1 s (eased_start_motion.hpp), as a session starts with the cube put down in view.
    double start_hold_s = 0.0;
    // > 0: after the start the cube comes to rest now and then: pause_every_s of motion, then
    // pause_for_s still, repeating (pausing_motion.hpp, 1 s ramps, so pause_every_s >= 2), as a
    // user puts the cube down from time to time. 0: it never pauses.
    double pause_every_s = 0.0;
    double pause_for_s = 2.5;
    uint64_t seed = 1;
    std::string grip = "squeeze";  // a name of GripProfile::names()
    Eigen::Isometry3d T_B_I = Eigen::Isometry3d::Identity();
    ImuErrorModel::Params imu_errors;
    EarthField::Params earth;
    GripProfile::Params grip_params;
    FsrModel::Params fsr;
    A0Adc::Params adc;
    // The auxiliary input sits at mid-scale (a fixed divider on the board), a known reference.
    double aux_voltage_v = 1.6;
  };

  // Throws std::invalid_argument for an unknown motion or grip name, a bad motion script, or bad
  // pause parameters.
  explicit SimulatedCube(const Params& params);
  // Takes `motion` instead of a named one (e.g. a ScriptedMotion); params.motion is ignored, the
  // grip is params.grip.
  SimulatedCube(const Params& params, std::unique_ptr<Motion> motion);

  SimulatedCube(const SimulatedCube&) = delete;
  SimulatedCube& operator=(const SimulatedCube&) = delete;

  fwhost::ImuPhysics& imu() { return *imu_; }
  ImuSimulator& imu_simulator() { return *imu_; }
  const ImuSimulator& imu_simulator() const { return *imu_; }

  // ADC counts of multiplexer channel 0..3 at t_s (0..2 the FSRs, 3 the auxiliary reference);
  // std::out_of_range for other channels.
  uint16_t fsr_adc(int channel, double t_s) const;
  // Ground truth.
  MotionState truth(double t_s) const { return motion_->at(t_s); }
  double grip_force_n(int channel, double t_s) const { return grip_.force_n(channel, t_s); }

  const Motion& motion() const { return *motion_; }
  const FsrModel& fsr(int channel) const;
  const A0Adc& adc() const { return adc_; }
  const GripProfile& grip() const { return grip_; }
  const Params& params() const { return params_; }

 private:
  // The motion and the grip profile it comes with (a motion script's own grip).
  struct Parts {
    std::unique_ptr<Motion> motion;
    GripProfile grip;
  };
  SimulatedCube(const Params& params, Parts parts);

  Params params_;
  std::unique_ptr<Motion> motion_;
  std::unique_ptr<ImuSimulator> imu_;
  GripProfile grip_;
  std::array<FsrModel, kForceChannels> fsr_;
  A0Adc adc_;
};

}  // namespace cubexr::sim

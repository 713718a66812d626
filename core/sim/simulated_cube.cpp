#include "core/sim/simulated_cube.hpp"

#include <stdexcept>
#include <string>
#include <utility>

#include "core/sim/eased_start_motion.hpp"
#include "core/sim/pausing_motion.hpp"
#include "core/sim/rng.hpp"
#include "core/sim/scripted_motion.hpp"

namespace cubexr::sim {
namespace {

enum Stream : uint64_t { kImuStream = 101, kGripStream = 102, kAdcStream = 103, kFsrStream = 110 };

GripProfile::Params grip_params_for(const SimulatedCube::Params& params) {
  GripProfile::Params p = params.grip_params;
  p.channels = SimulatedCube::kForceChannels;
  return p;
}

GripProfile named_grip(const SimulatedCube::Params& params) {
  return GripProfile::from_name(params.grip, grip_params_for(params),
                                mix_seed(params.seed, kGripStream));
}

// The named motion, with its pauses inside the eased start: the start's rest lasts exactly
// start_hold_s of wall time, and the pause pattern begins when the cube first moves.
std::unique_ptr<Motion> make_cube_motion(const SimulatedCube::Params& params) {
  std::unique_ptr<Motion> motion = make_motion(params.motion, params.seed);
  // Negative values reach PausingMotion and throw there.
  if (params.pause_every_s != 0.0 && params.pause_for_s != 0.0) {
    motion = std::make_unique<PausingMotion>(
        std::move(motion), PausingMotion::Params{params.pause_every_s, params.pause_for_s, 1.0});
  }
  if (params.start_hold_s > 0.0) {
    motion = std::make_unique<EasedStartMotion>(std::move(motion),
                                                EasedStartMotion::Params{params.start_hold_s, 1.0});
  }
  return motion;
}

}  // namespace

SimulatedCube::SimulatedCube(const Params& params)
    : SimulatedCube(params, [&params]() -> Parts {
        if (!is_script_motion(params.motion)) return {make_cube_motion(params), named_grip(params)};
        // A script plays on the simulation clock as written: a time warp (eased start, pauses)
        // would move its poses away from its grip keys, and it holds its own rests.
        MotionScript script =
            read_motion_script(std::string(params.motion.substr(kScriptMotionPrefix.size())));
        auto motion = std::make_unique<ScriptedMotion>(std::move(script.poses));
        if (!script.has_grip()) return {std::move(motion), named_grip(params)};
        return {std::move(motion),
                GripProfile::scripted(std::move(script.grip), grip_params_for(params))};
      }()) {}

SimulatedCube::SimulatedCube(const Params& params, std::unique_ptr<Motion> motion)
    : SimulatedCube(params, Parts{std::move(motion), named_grip(params)}) {}

SimulatedCube::SimulatedCube(const Params& params, Parts parts)
    : params_(params),
      motion_(std::move(parts.motion)),
      grip_(std::move(parts.grip)),
      fsr_{FsrModel(params.fsr, mix_seed(params.seed, kFsrStream + 0)),
           FsrModel(params.fsr, mix_seed(params.seed, kFsrStream + 1)),
           FsrModel(params.fsr, mix_seed(params.seed, kFsrStream + 2))},
      adc_(params.adc, mix_seed(params.seed, kAdcStream)) {
  if (!motion_) throw std::invalid_argument("SimulatedCube: no motion");
  ImuSimulator::Params imu_params;
  imu_params.T_B_I = params.T_B_I;
  imu_params.errors = params.imu_errors;
  imu_params.earth = params.earth;
  imu_ = std::make_unique<ImuSimulator>(*motion_, imu_params, mix_seed(params.seed, kImuStream));
}

uint16_t SimulatedCube::fsr_adc(int channel, double t_s) const {
  if (channel < 0 || channel >= kMuxChannels) {
    throw std::out_of_range("SimulatedCube: multiplexer channel " + std::to_string(channel) +
                            " not in 0..3");
  }
  if (channel == kAuxChannel) return adc_.sample(params_.aux_voltage_v, channel, t_s);
  return adc_.sample(fsr(channel).voltage_v(grip_force_n(channel, t_s)), channel, t_s);
}

const FsrModel& SimulatedCube::fsr(int channel) const {
  if (channel < 0 || channel >= kForceChannels) {
    throw std::out_of_range("SimulatedCube: force channel " + std::to_string(channel) +
                            " not in 0..2");
  }
  return fsr_[static_cast<size_t>(channel)];
}

}  // namespace cubexr::sim

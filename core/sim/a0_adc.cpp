#include "core/sim/a0_adc.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

#include "core/sim/rng.hpp"

namespace cubexr::sim {
namespace {
constexpr uint64_t kAdcNoiseStream = 31;
}  // namespace

A0Adc::A0Adc(const Params& params, uint64_t seed)
    : params_(params), seed_(mix_seed(seed, kAdcNoiseStream)) {
  if (!(params.full_scale_v > 0.0) || params.max_count <= 0 || params.max_count > 65535 ||
      params.noise_lsb < 0) {
    throw std::invalid_argument("A0Adc: full_scale_v > 0, max_count in 1..65535, noise_lsb >= 0");
  }
}

double A0Adc::ideal_counts(double voltage_v) const {
  return voltage_v * params_.max_count / params_.full_scale_v;
}

uint16_t A0Adc::sample(double voltage_v, int channel, double t_s) const {
  int64_t counts = std::llround(std::clamp(ideal_counts(voltage_v), -1e6, 1e6));
  if (params_.noise_lsb > 0) {
    const uint64_t key =
        mix_seed(seed_ ^ std::bit_cast<uint64_t>(t_s), static_cast<uint64_t>(channel));
    const uint64_t span = 2 * static_cast<uint64_t>(params_.noise_lsb) + 1;
    counts += static_cast<int64_t>(key % span) - params_.noise_lsb;
  }
  return static_cast<uint16_t>(std::clamp<int64_t>(counts, 0, params_.max_count));
}

double A0Adc::voltage_from_counts(double counts) const {
  return counts * params_.full_scale_v / params_.max_count;
}

}  // namespace cubexr::sim

// Raw wire counts -> SI, with the full-scale ranges the device reported in its Hello.
#pragma once

#include <cstdint>
#include <string>

#include "core/protocol/samples.hpp"
#include "core/util/units.hpp"
#include "firmware/core/wire.hpp"

namespace cubexr::protocol {

using util::kStandardGravity;
// MPU-9250 TEMP_OUT: °C = raw / 333.87 + 21 (register map, TEMP_OUT).
inline constexpr double kTempSensitivityLsbPerC = 333.87;
inline constexpr double kTempOffsetC = 21.0;

// Why a Hello's scales cannot be used; empty when they can.
std::string check_full_scales(const wire::Hello& hello);

class SampleConverter {
 public:
  SampleConverter() = default;
  // Takes the scales of `hello` (check them with check_full_scales first: zero scales give
  // zero readings rather than a crash).
  explicit SampleConverter(const wire::Hello& hello);

  ImuSample convert(const wire::ImuSample& raw, int64_t device_time_us, int64_t host_time_ns) const;
  ForceSample convert(const wire::ForceReading& raw, int64_t device_time_us,
                      int64_t host_time_ns) const;

  double accel_m_s2_per_count() const { return accel_scale_; }
  double gyro_rad_s_per_count() const { return gyro_scale_; }
  double mag_uT_per_count() const { return mag_scale_; }
  double volts_per_count() const { return volts_scale_; }

 private:
  double accel_scale_ = 0;
  double gyro_scale_ = 0;
  double mag_scale_ = 0;
  double volts_scale_ = 0;
};

}  // namespace cubexr::protocol

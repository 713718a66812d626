#include "core/force/fsr_divider.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace cubexr::force {

FsrDividerParams divider_params_from_hello(uint16_t supply_mv, uint32_t divider_ohm,
                                           const FsrDividerParams& fallback) {
  FsrDividerParams params = fallback;
  if (supply_mv != 0) params.vcc_v = supply_mv / 1000.0;
  if (divider_ohm != 0) params.r_m_ohm = static_cast<double>(divider_ohm);
  return params;
}

FsrDivider::FsrDivider(const Params& params) : params_(params) {
  if (!(params.r_m_ohm > 0.0 && std::isfinite(params.r_m_ohm) && params.vcc_v > 0.0 &&
        std::isfinite(params.vcc_v) && params.open_v > 0.0 && params.open_v < params.vcc_v)) {
    throw std::invalid_argument(
        "FsrDivider: expected r_m_ohm > 0, vcc_v > 0 and 0 < open_v < vcc_v");
  }
}

FsrDivider::Reading FsrDivider::classify(double volts) const {
  if (!(volts >= 0.0)) return Reading::kInvalid;  // also NaN
  if (volts < params_.open_v) return Reading::kOpen;
  if (volts >= params_.vcc_v) return Reading::kSaturated;
  return Reading::kNormal;
}

double FsrDivider::resistance_ohm(double volts) const {
  switch (classify(volts)) {
    case Reading::kOpen:
      return std::numeric_limits<double>::infinity();
    case Reading::kSaturated:
      return 0.0;
    case Reading::kInvalid:
      return std::numeric_limits<double>::quiet_NaN();
    case Reading::kNormal:
      break;
  }
  return params_.r_m_ohm * (params_.vcc_v - volts) / volts;
}

double FsrDivider::voltage_v(double resistance_ohm) const {
  if (std::isinf(resistance_ohm) && resistance_ohm > 0.0) return 0.0;
  return params_.vcc_v * params_.r_m_ohm / (params_.r_m_ohm + resistance_ohm);
}

}  // namespace cubexr::force

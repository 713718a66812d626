// The FSR voltage divider of the seed's cube (dissertation §4.1.2, Fig. 4.6): the FSR from V_cc
// to the ADC node, R_M from the node to ground, so V = V_cc R_M / (R_M + R_FSR) rises with force.
// Inverted for the resistance:
//
//   R_FSR = R_M (V_cc - V) / V
//
// Two ends need care: V -> 0 (an untouched FSR is > 10 MOhm, a few mV at most, and the inverse
// blows up on ADC noise) reads as open, R = +inf; V >= V_cc (only an FSR shorted by an enormous
// force, or a supply below its nominal value) is clamped to R = 0.
#pragma once

#include <cstdint>

namespace cubexr::force {

struct FsrDividerParams {
  double r_m_ohm = 10e3;  // R_M (seed: 10 kOhm, Fig. 4.6)
  double vcc_v = 3.3;     // divider supply (the Wemos D1's 3.3 V rail)
  // Below this the FSR reads open. 10 mV = 3 LSB of the A0 input (3.2 V / 1023 counts) and
  // ~3.3 MOhm with the defaults: above what an open FSR gives (> 10 MOhm: < 3.3 mV, 1 LSB) plus
  // a count of noise, and far below a pressed FSR-406 (< 30 kOhm above its 0.2 N actuation
  // force: > 0.8 V).
  double open_v = 0.01;
};

// The divider the device reports in its hello (wire::Hello supply_mv, divider_ohm); a zero
// field (an old firmware that does not know) keeps the value of `fallback`.
FsrDividerParams divider_params_from_hello(uint16_t supply_mv, uint32_t divider_ohm,
                                           const FsrDividerParams& fallback = FsrDividerParams{});

class FsrDivider {
 public:
  using Params = FsrDividerParams;

  enum class Reading : uint8_t {
    kOpen,       // V < open_v: no touch, R = +inf
    kNormal,     // R from the divider equation
    kSaturated,  // V >= V_cc: clamped, R = 0
    kInvalid,    // NaN or negative: not a reading (R is NaN)
  };

  // Throws std::invalid_argument unless r_m_ohm > 0, vcc_v > 0 and 0 < open_v < vcc_v.
  explicit FsrDivider(const Params& params = Params{});

  Reading classify(double volts) const;
  // R_FSR for a divider voltage: +inf when open, 0 when saturated, NaN when invalid.
  double resistance_ohm(double volts) const;
  // The forward equation, V for an FSR resistance (+inf -> 0 V).
  double voltage_v(double resistance_ohm) const;

  const Params& params() const { return params_; }

 private:
  Params params_;
};

}  // namespace cubexr::force

// The positional PI of eq. (13), u(k) = Kp e(k) + Ki T sum_{j<=k} e(j), per axis, and the
// paper's fuzzy-adaptive law Kp = Kp0 + dKp, Ki = Ki0 + dKi (section 3.3). One axis is one
// coordinate of the pose error: x or y in nm, phi in bam. Integer-only, no state outside
// the caller's AxisState.
#pragma once

#include <cstdint>

#include "rrr/core/fixed.hpp"
#include "rrr/core/fuzzy.hpp"

namespace rrr::core {

enum class PiMode : uint8_t {
  conventional,  // Kp = Kp0, Ki = Ki0 (the paper's comparison: Kp0 = Ki0 = 1)
  fuzzy,         // Kp = Kp0 + dKp(e, ec), Ki = Ki0 + dKi(e, ec), clamped
};

// Gains and limits of one axis. "unit" is the axis unit: nm for x, y; bam for phi.
struct AxisGains {
  Q16 kp0 = Q16::from_int(1);
  Q16 ki0 = Q16::from_int(1);          // per second: the integral term is Ki * T * sum e
  int32_t e_range = 1;                 // e_1 (unit): k_e = n / e_1, eq. (14)
  int32_t ec_range = 1;                // ec_1 (unit per adjustment): k_ec = n / ec_1, eq. (15)
  Q16 dkp_range = Q16::ratio(1, 4);    // output factor: dKp = dKp_domain * dkp_range / n
  Q16 dki_range = Q16::ratio(1, 4);    // output factor: dKi = dKi_domain * dki_range / n
  Q16 kp_min = Q16::from_int(0), kp_max = Q16::from_int(2);
  Q16 ki_min = Q16::from_int(0), ki_max = Q16::from_int(2);
  int64_t integral_limit = 1;          // |sum e| <= this (unit); also the anti-windup clamp
  int32_t u_limit = 1;                 // |u| <= this (unit)
};

struct AxisState {
  int64_t e_sum = 0;     // sum of e(j), unit, |.| <= integral_limit
  int32_t e_prev = 0;    // e(k-1)
  bool has_prev = false; // false before the first adjustment of a move: ec = 0 then
  // Telemetry of the last update:
  int32_t ec = 0;        // e(k) - e(k-1), unit per adjustment (saturating)
  Q16 kp{}, ki{};        // gains used
  int32_t u = 0;         // output
  bool saturated = false;
};

// The fuzzy correction of the gains for (e, ec) in axis units: dKp, dKi in Q16.
struct GainDelta {
  Q16 dkp, dki;
};
GainDelta fuzzy_gain_delta(const AxisGains& g, int32_t e, int32_t ec) noexcept;

// One adjustment: e = r - y (unit), period_ms the T of eq. (13) in ms (> 0).
// ec is the change of e per adjustment (not per second): the controller's sampling instants are
// the adjustments, whose spacing depends on move length and settling, so dividing by wall time
// would make the gains depend on how long a correction move took.
// Scaling: Kp e is int64 (|e| < 2^31, |Kp.raw| < 2^31: < 2^62) rounded from Q16; Ki T sum e is
// (sum e * Ki.raw) Q16 -> unit, * T_ms / 1000, each step saturating; u = sum, clamped to
// +-u_limit. Anti-windup: the sum is clamped to +-integral_limit, and e(k) is not accumulated
// when u is already at its limit in the direction e would push it (conditional integration).
int32_t pi_update(AxisState& s, const AxisGains& g, PiMode mode, int32_t e,
                  int32_t period_ms) noexcept;

// Forget the history (a new target): sum 0, no previous error.
inline void pi_reset(AxisState& s) noexcept { s = AxisState{}; }

}  // namespace rrr::core

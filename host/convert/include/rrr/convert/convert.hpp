// Host-side conversions: doubles (mm, rad) to and from the wire units (nm, nrad, encoder counts)
// and the core's fixed-point formats (Q16, Bam32, PoseFx, ModelFx). The one set every host
// layer uses; the core never includes it (it needs <cmath> and common/'s StageModel).
//
// Every conversion from a double to an integer unit has the same rule: rounded to the nearest
// integer (ties to even, the default rounding mode), saturated at the integer type's limits
// (+-Inf too: an int32 nm saturates at +-2.147483647 m), and NaN refused: std::nullopt, which
// the caller must handle (a NaN pose is "no pose", a NaN target is not sent).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "rrr/core/fixed.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace rrr::convert {

// The core's fixed-point formats, converted here to and from doubles.
using core::Bam32;
using core::ChainFx;
using core::ModelFx;
using core::PoseFx;
using core::Q16;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kBamPerRadD = 4294967296.0 / (2.0 * kPi);
inline constexpr double kCountsPerTurnD = 16777216.0;  // 24-bit encoder counts

// ---- the rule: double -> integer, rounded, saturating, NaN refused ---------------------------

// v rounded to the nearest Int; +-Inf and values beyond the range give the nearest limit.
// int64: the largest double below 2^63 is 2^63 - 1024, so r >= 2^63 is the only overflow.
template <class Int>
std::optional<Int> round_sat(double v) noexcept {
  static_assert(std::numeric_limits<Int>::is_integer && std::numeric_limits<Int>::is_signed);
  if (std::isnan(v)) return std::nullopt;
  const double r = std::nearbyint(v);
  constexpr double hi = static_cast<double>(std::numeric_limits<Int>::max());  // 2^31-1 or 2^63
  constexpr double lo = static_cast<double>(std::numeric_limits<Int>::min());  // exact
  if (r >= hi) return std::numeric_limits<Int>::max();
  if (r <= lo) return std::numeric_limits<Int>::min();
  return static_cast<Int>(r);
}

// ---- wire units ------------------------------------------------------------------------------

// mm -> nm (int32 on the wire: +-2147.483647 mm).
inline std::optional<int32_t> nm_from_mm(double mm) noexcept { return round_sat<int32_t>(mm * 1e6); }
// rad -> nrad, int32 (+-2.147 rad: an orientation, a tolerance) or int64 (a model's angles).
inline std::optional<int32_t> nrad_from_rad(double rad) noexcept { return round_sat<int32_t>(rad * 1e9); }
inline std::optional<int64_t> nrad64_from_rad(double rad) noexcept { return round_sat<int64_t>(rad * 1e9); }
// rad -> 24-bit encoder counts, not wrapped (a following error can exceed a turn).
inline std::optional<int32_t> counts_from_rad(double rad) noexcept {
  return round_sat<int32_t>(rad * kCountsPerTurnD / (2.0 * kPi));
}

// Encoder counts on the 24-bit circle, as a single-turn encoder reports them: in [-2^23, 2^23).
inline int32_t wrap_counts(int64_t counts) noexcept {
  constexpr int64_t half = int64_t{1} << 23, turn = 2 * half;
  return static_cast<int32_t>(((counts + half) % turn + turn) % turn - half);
}
// a - b in encoder counts, the shortest way round the circle.
inline int32_t counts_diff(int64_t a, int64_t b) noexcept { return wrap_counts(a - b); }

inline double mm_from_nm(int64_t nm) noexcept { return static_cast<double>(nm) * 1e-6; }
inline double rad_from_nrad(int64_t nrad) noexcept { return static_cast<double>(nrad) * 1e-9; }
inline double rad_from_counts(int64_t counts) noexcept {
  return static_cast<double>(counts) * (2.0 * kPi) / kCountsPerTurnD;
}

// ---- the core's formats ----------------------------------------------------------------------

// rad -> binary angle, rounded, modulo one turn. NaN refused; +-Inf has no angle: refused too.
inline std::optional<Bam32> bam_from_rad_checked(double rad) noexcept {
  if (!std::isfinite(rad)) return std::nullopt;
  const double turns = rad / (2.0 * kPi);
  const double frac = turns - std::floor(turns);                    // [0, 1]
  const double raw = std::nearbyint(frac * 4294967296.0);
  return Bam32(static_cast<uint32_t>(static_cast<uint64_t>(raw) & 0xFFFFFFFFu));
}
// Binary angle -> rad in [-pi, pi).
inline double rad_from_bam(Bam32 a) noexcept { return a.signed_raw() / kBamPerRadD; }

inline double from_q16(Q16 q) noexcept { return q.raw() / 65536.0; }
// v in Q16.16, rounded, saturating at +-32768; NaN refused.
inline std::optional<Q16> q16_from(double v) noexcept {
  const std::optional<int32_t> r = round_sat<int32_t>(v * 65536.0);
  if (!r) return std::nullopt;
  return Q16::from_raw(*r);
}

// For callers that cannot carry "no value" on: the value, or std::invalid_argument naming it
// ("target x is not a number"). Never an invented number for a NaN.
template <class T>
T or_throw(const std::optional<T>& v, const char* what) {
  if (!v) throw std::invalid_argument(std::string(what) + " is not a number");
  return *v;
}

// ---- whole poses and models, for callers that hold finite values by construction ------------
// (a loaded, validated model; a test's poses): a refused value throws, as or_throw.

inline Bam32 bam_from_rad(double rad) { return or_throw(bam_from_rad_checked(rad), "angle"); }

inline PoseFx to_fixed(const rrr::Pose& p) {
  return {or_throw(nm_from_mm(p.x_mm), "pose x"),
          or_throw(nm_from_mm(p.y_mm), "pose y"), bam_from_rad(p.phi_rad).signed_raw()};
}
inline rrr::Pose to_double(const PoseFx& p) {
  return {mm_from_nm(p.x_nm), mm_from_nm(p.y_nm), p.phi_bam / kBamPerRadD};
}

// The core's copy of a stage model: lengths rounded to nm, angles to bam. The rounding error
// (0.5 nm, 0.7e-9 rad) is far below an encoder count.
inline ModelFx to_fixed(const rrr::StageModel& m) {
  ModelFx f;
  for (unsigned i = 0; i < 3; ++i) {
    const rrr::Chain& c = m.chains[i];
    ChainFx& o = f.chains[i];
    o.a_nm = or_throw(nm_from_mm(c.a_mm), "model length a");
    o.b_nm = or_throw(nm_from_mm(c.b_mm), "model length b");
    o.h_nm = or_throw(nm_from_mm(c.h_mm), "model length h");
    o.d_nm = or_throw(nm_from_mm(c.d_mm), "model length d");
    o.alpha = bam_from_rad(c.alpha_rad);
    o.beta = bam_from_rad(c.beta_rad);
    o.zero_offset = bam_from_rad(c.zero_offset_rad);
    o.elbow = static_cast<int8_t>(c.elbow);
    o.backlash_bam = or_throw(round_sat<int32_t>(c.backlash_rad * kBamPerRadD), "model backlash");
  }
  return f;
}

// Back to the double model (the host's checks of what the core will do, e.g. conditioning).
inline rrr::StageModel to_double(const ModelFx& f) {
  rrr::StageModel m;
  m.name = "control model (fixed point)";
  for (unsigned i = 0; i < 3; ++i) {
    const ChainFx& c = f.chains[i];
    rrr::Chain& o = m.chains[i];
    o.a_mm = mm_from_nm(c.a_nm);
    o.b_mm = mm_from_nm(c.b_nm);
    o.h_mm = mm_from_nm(c.h_nm);
    o.d_mm = mm_from_nm(c.d_nm);
    o.alpha_rad = rad_from_bam(c.alpha);
    o.beta_rad = rad_from_bam(c.beta);
    o.zero_offset_rad = rad_from_bam(c.zero_offset);
    o.elbow = c.elbow;
    o.backlash_rad = c.backlash_bam / kBamPerRadD;
  }
  return m;
}

// Joint angle a - b in encoder counts (2^24 per turn), shortest way round. b is rounded to
// bam first: that adds at most 0.5 bam = 0.002 count to the figure.
inline double counts_between(Bam32 a, double b_rad) {
  return bam_diff(a, bam_from_rad(b_rad)) / 256.0;
}

}  // namespace rrr::convert

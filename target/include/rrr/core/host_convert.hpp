// Host-side conversions between the core's fixed-point types and double, and the core model
// built from an rrr::StageModel. Header-only, for host code and tests: the core never includes
// it (it needs <cmath> and common/'s StageModel).
#pragma once

#include <cmath>
#include <cstdint>

#include "rrr/core/fixed.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace rrr::core::host {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kBamPerRadD = 4294967296.0 / (2.0 * kPi);

// rad -> binary angle, rounded, modulo one turn.
inline Bam32 bam_from_rad(double rad) {
  const double turns = rad / (2.0 * kPi);
  const double frac = turns - std::floor(turns);                    // [0, 1]
  const double raw = std::nearbyint(frac * 4294967296.0);
  return Bam32(static_cast<uint32_t>(static_cast<uint64_t>(raw) & 0xFFFFFFFFu));
}
// Binary angle -> rad in [-pi, pi).
inline double rad_from_bam(Bam32 a) { return a.signed_raw() / kBamPerRadD; }
inline int32_t signed_bam_from_rad(double rad) { return bam_from_rad(rad).signed_raw(); }

inline int32_t nm_from_mm(double mm) {
  const double nm = std::nearbyint(mm * 1e6);
  if (!(nm < 2147483647.0)) return INT32_MAX;
  if (!(nm > -2147483648.0)) return INT32_MIN;
  return static_cast<int32_t>(nm);
}
inline double mm_from_nm(int64_t nm) { return static_cast<double>(nm) * 1e-6; }

inline double from_q16(Q16 q) { return q.raw() / 65536.0; }
inline Q16 to_q16(double v) {
  const double r = std::nearbyint(v * 65536.0);
  return Q16::from_raw(r >= 2147483647.0 ? INT32_MAX : r <= -2147483648.0 ? INT32_MIN
                                                                          : static_cast<int32_t>(r));
}

inline PoseFx to_fixed(const rrr::Pose& p) {
  return {nm_from_mm(p.x_mm), nm_from_mm(p.y_mm), signed_bam_from_rad(p.phi_rad)};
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
    o.a_nm = nm_from_mm(c.a_mm);
    o.b_nm = nm_from_mm(c.b_mm);
    o.h_nm = nm_from_mm(c.h_mm);
    o.d_nm = nm_from_mm(c.d_mm);
    o.alpha = bam_from_rad(c.alpha_rad);
    o.beta = bam_from_rad(c.beta_rad);
    o.zero_offset = bam_from_rad(c.zero_offset_rad);
    o.elbow = static_cast<int8_t>(c.elbow);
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
  }
  return m;
}

// Joint angle a - b in encoder counts (2^24 per turn), shortest way round. b is rounded to
// bam first: that adds at most 0.5 bam = 0.002 count to the figure.
inline double counts_between(Bam32 a, double b_rad) {
  return bam_diff(a, bam_from_rad(b_rad)) / 256.0;
}
// Joint angle as 24-bit encoder counts, rounded (the servo interface's unit).
inline int32_t counts_from_bam(Bam32 a) {
  return static_cast<int32_t>(rshift_round(a.signed_raw(), 8));
}

}  // namespace rrr::core::host

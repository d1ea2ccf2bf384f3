// The wire units and the core's formats, converted in one place: lengths in nm (int32 on the
// wire and in the core), angles in nrad on the wire (int32 or int64) and as Bam32 in the core,
// joint angles in 24-bit encoder counts on the wire. Integer only, constexpr, noexcept; every
// conversion that can leave its range saturates and says so in its name. Host code converting
// from mm and rad (doubles) uses rrr/convert/convert.hpp, which refuses NaN and saturates the same way.
#pragma once

#include <cstdint>

#include "rrr/core/fixed.hpp"

namespace rrr::core::units {

// nrad -> bam modulo one turn, rounded: bam = nrad * 2^32 / (2 pi 1e9), with
// 2^32 / (2 pi) = kBamPerRad rounded. The product saturates in int64 beyond |nrad| ~ 1.3e10
// (about 2 turns); callers bound |nrad| first where that matters (a model's angles: 10 rad).
constexpr Bam32 bam_from_nrad_wrapping(int64_t nrad) noexcept {
  const int64_t bam = div_round(mul_sat_i64(nrad, kBamPerRad), 1000000000);
  return Bam32(static_cast<uint32_t>(static_cast<uint64_t>(bam)));
}

// bam (signed, [-pi, pi)) -> nrad, rounded, saturated to int32: the wire's int32 nrad fields
// hold +-2.147 rad, so an angle beyond that (an error of more than 123 deg) reads as the limit.
constexpr int32_t nrad_from_bam_sat(int32_t bam) noexcept {
  return sat_i32(div_round(static_cast<int64_t>(bam) * 1000000000, kBamPerRad));
}

// 2^24 counts a turn, 2^32 bam: a count is 256 bam; wraps modulo one turn (an angle).
constexpr Bam32 bam_from_counts_wrapping(int32_t counts) noexcept {
  return Bam32(static_cast<uint32_t>(counts) << 8);
}

// Nearest encoder count, in [-2^23, 2^23]; +2^23 and -2^23 are the same angle.
constexpr int32_t counts_from_bam(Bam32 a) noexcept {
  return static_cast<int32_t>(rshift_round(a.signed_raw(), 8));
}

// now - then in us for then <= now, exact for any int64 pair (a forged stamp cannot overflow it).
constexpr uint64_t age_us(int64_t now_us, int64_t then_us) noexcept {
  return static_cast<uint64_t>(now_us) - static_cast<uint64_t>(then_us);
}

// a + b in us without overflow: saturates at INT64_MAX / INT64_MIN.
constexpr int64_t add_us_sat(int64_t a, int64_t b) noexcept { return add_sat_i64(a, b); }

}  // namespace rrr::core::units

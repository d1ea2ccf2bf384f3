// Fixed-point vocabulary of the control core: binary angles, Q16.16 gains, saturating integer
// helpers and an integer square root. Everything here is integer-only, constexpr, noexcept and
// free of undefined behaviour for every input (signed overflow saturates, never wraps).
// Conversions to and from double live in rrr/convert/convert.hpp (host/convert), which the core
// never includes.
#pragma once

#include <cstdint>

namespace rrr::core {

inline constexpr int64_t kI64Max = INT64_MAX;
inline constexpr int64_t kI64Min = INT64_MIN;
inline constexpr int32_t kI32Max = INT32_MAX;
inline constexpr int32_t kI32Min = INT32_MIN;

// ---------------------------------------------------------------------------------------------
// Binary angle, 2^32 per turn (1 raw unit = 2 pi / 2^32 rad = 1.46e-9 rad; one 24-bit encoder
// count is 256 units). Stored unsigned: addition and subtraction wrap modulo one turn, which is
// the intended meaning (an angle is a point on the circle), and unsigned wrap is defined C++.
// signed_raw() views the same angle in [-2^31, 2^31), i.e. [-pi, pi).
class Bam32 {
 public:
  constexpr Bam32() noexcept = default;
  constexpr explicit Bam32(uint32_t raw) noexcept : raw_(raw) {}
  static constexpr Bam32 from_signed(int32_t s) noexcept { return Bam32(static_cast<uint32_t>(s)); }
  constexpr uint32_t raw() const noexcept { return raw_; }
  // Modular: C++20 defines the unsigned-to-signed conversion as modulo 2^32.
  constexpr int32_t signed_raw() const noexcept { return static_cast<int32_t>(raw_); }
  // Wrapping (modulo one turn) by design.
  friend constexpr Bam32 operator+(Bam32 a, Bam32 b) noexcept { return Bam32(a.raw_ + b.raw_); }
  friend constexpr Bam32 operator-(Bam32 a, Bam32 b) noexcept { return Bam32(a.raw_ - b.raw_); }
  friend constexpr bool operator==(Bam32 a, Bam32 b) noexcept { return a.raw_ == b.raw_; }

 private:
  uint32_t raw_ = 0;
};

// Shortest signed difference a - b in [-2^31, 2^31) bam (wraps, by design).
constexpr int32_t bam_diff(Bam32 a, Bam32 b) noexcept { return (a - b).signed_raw(); }

// 2^32 / (2 pi) rounded: bam per radian. Used only to turn a length ratio into an angle.
inline constexpr int64_t kBamPerRad = 683565276;
// One encoder count of the 24-bit encoders = 256 bam.
inline constexpr int32_t kBamPerCount = 256;

// ---------------------------------------------------------------------------------------------
// Saturating integer helpers. "sat" in a name means: the mathematically exact result, clamped
// to the range of the result type; never wraps, never UB.

constexpr int32_t sat_i32(int64_t v) noexcept {
  return v > kI32Max ? kI32Max : (v < kI32Min ? kI32Min : static_cast<int32_t>(v));
}
constexpr int64_t clamp_i64(int64_t v, int64_t lo, int64_t hi) noexcept {
  return v < lo ? lo : (v > hi ? hi : v);
}
constexpr int32_t clamp_i32(int32_t v, int32_t lo, int32_t hi) noexcept {
  return v < lo ? lo : (v > hi ? hi : v);
}
constexpr int32_t add_sat_i32(int32_t a, int32_t b) noexcept {
  return sat_i32(static_cast<int64_t>(a) + b);
}
constexpr int32_t sub_sat_i32(int32_t a, int32_t b) noexcept {
  return sat_i32(static_cast<int64_t>(a) - b);
}
constexpr int64_t add_sat_i64(int64_t a, int64_t b) noexcept {
  int64_t r = 0;
  if (__builtin_add_overflow(a, b, &r)) return b > 0 ? kI64Max : kI64Min;
  return r;
}
constexpr int64_t mul_sat_i64(int64_t a, int64_t b) noexcept {
  int64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r)) return ((a < 0) != (b < 0)) ? kI64Min : kI64Max;
  return r;
}
// |v| saturating (|INT64_MIN| -> INT64_MAX).
constexpr int64_t abs_sat_i64(int64_t v) noexcept { return v >= 0 ? v : (v == kI64Min ? kI64Max : -v); }
constexpr int32_t abs_sat_i32(int32_t v) noexcept { return v >= 0 ? v : (v == kI32Min ? kI32Max : -v); }

// v / 2^n rounded to nearest, ties away from zero (symmetric: f(-v) = -f(v)), 1 <= n <= 62.
// Exact for |v| < 2^63 - 2^(n-1); beyond that |v| + half saturates at INT64_MAX first, so
// INT64_MIN maps to -(2^(63-n) - 1) rather than -2^(63-n). Never UB.
constexpr int64_t rshift_round(int64_t v, int n) noexcept {
  const int64_t half = int64_t{1} << (n - 1);
  if (v >= 0) return add_sat_i64(v, half) >> n;
  return -(add_sat_i64(abs_sat_i64(v), half) >> n);
}
// n / d rounded to nearest, ties away from zero; d > 0 (precondition; d <= 0 returns 0).
constexpr int64_t div_round(int64_t n, int64_t d) noexcept {
  if (d <= 0) return 0;
  const int64_t an = abs_sat_i64(n);
  const int64_t q = an / d;
  const int64_t r = an - q * d;
  const int64_t m = (r >= d - r) ? q + 1 : q;  // r >= d/2 without overflow
  return n >= 0 ? m : -m;
}

// floor(sqrt(n)) for every uint64 n, bit by bit (at most 32 iterations, no division).
constexpr uint32_t isqrt_floor(uint64_t n) noexcept {
  uint64_t res = 0;
  if (n == 0) return 0;
  // Highest power of 4 not above n.
  uint64_t bit = uint64_t{1} << ((63 - __builtin_clzll(n)) & ~1);
  while (bit != 0) {
    if (n >= res + bit) {
      n -= res + bit;
      res = (res >> 1) + bit;
    } else {
      res >>= 1;
    }
    bit >>= 2;
  }
  return static_cast<uint32_t>(res);
}
// sqrt(n) rounded to nearest (n <= 2^62 so the result stays below 2^31).
constexpr uint32_t isqrt_round(uint64_t n) noexcept {
  const uint32_t r = isqrt_floor(n);
  const uint64_t r2 = static_cast<uint64_t>(r) * r;
  return (n - r2 > r) ? r + 1 : r;  // (r + 1/2)^2 = r^2 + r + 1/4
}

// ---------------------------------------------------------------------------------------------
// Q16.16 signed fixed point (a gain or a dimensionless factor): value = raw / 65536,
// range [-32768, 32768), resolution 1.5e-5.
class Q16 {
 public:
  static constexpr int kFrac = 16;
  static constexpr int32_t kOne = 1 << kFrac;
  constexpr Q16() noexcept = default;
  static constexpr Q16 from_raw(int32_t raw) noexcept { return Q16(raw); }
  static constexpr Q16 from_int(int16_t v) noexcept { return Q16(static_cast<int32_t>(v) * kOne); }
  // num / den rounded to Q16 (den > 0), saturating: a rational literal without floating point.
  static constexpr Q16 ratio(int64_t num, int64_t den) noexcept {
    return Q16(sat_i32(div_round(mul_sat_i64(num, kOne), den)));
  }
  constexpr int32_t raw() const noexcept { return raw_; }
  friend constexpr bool operator==(Q16 a, Q16 b) noexcept { return a.raw_ == b.raw_; }
  friend constexpr bool operator<(Q16 a, Q16 b) noexcept { return a.raw_ < b.raw_; }
  // Q16 + Q16 -> Q16, saturating to the Q16 range.
  friend constexpr Q16 add_sat(Q16 a, Q16 b) noexcept { return Q16(add_sat_i32(a.raw_, b.raw_)); }
  friend constexpr Q16 clamp(Q16 v, Q16 lo, Q16 hi) noexcept {
    return Q16(clamp_i32(v.raw_, lo.raw_, hi.raw_));
  }

 private:
  constexpr explicit Q16(int32_t raw) noexcept : raw_(raw) {}
  int32_t raw_ = 0;
};

// x * g: x an integer quantity in any unit (int64), g in Q16.16. Accumulator: the exact 96-bit
// product is never formed; the int64 product x * g.raw (Q16, same unit as x) saturates, then is
// rounded to the unit (ties away from zero). Result in x's unit, saturating to int64.
// Exact (to the rounding) whenever |x * g.raw| < 2^63, i.e. |x| < 2^47 for |g| < 1; past that
// the result saturates at +-(2^47 - 1), far beyond any axis limit.
constexpr int64_t mul_q16_sat(int64_t x, Q16 g) noexcept {
  return rshift_round(mul_sat_i64(x, g.raw()), Q16::kFrac);
}

}  // namespace rrr::core

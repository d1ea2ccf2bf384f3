// Integer trigonometry for the core: sine and cosine of a binary angle in Q2.30, and atan2 of
// two integers as a binary angle. Tables are generated at compile time by integer-only constexpr
// code (no floating point at compile time or run time), so the ARM and x86 builds hold the very
// same bits. Accuracy (tested in tests/target/test_trig.cpp against <cmath>):
//   sin/cos: |error| <= 3e-9 (about 3 units of Q30);  atan2: |error| <= 2 bam (3e-9 rad).
#pragma once

#include <array>
#include <cstdint>

#include "rrr/core/fixed.hpp"

namespace rrr::core {

// Angles inside the CORDIC are "turn62": 2^62 units per turn, int64 (range +-2 turns).
inline constexpr int64_t kTurn62PerRad = 733972625820500307;  // 2^62 / (2 pi), rounded
inline constexpr int kCordicSteps = 40;   // table length; the compile-time rotation uses all
inline constexpr int kVectorSteps = 34;   // run-time atan2: residual < 2^-33 rad = 0.2 bam

// atan(2^-i) in turn62 units, i = 0 .. kCordicSteps-1, from the alternating series
// atan(x) = sum (-1)^k x^(2k+1) / (2k+1), each term exact to one unit (x is a power of two).
constexpr std::array<int64_t, kCordicSteps> make_atan_table() noexcept {
  std::array<int64_t, kCordicSteps> t{};
  t[0] = int64_t{1} << 59;  // atan(1) = pi/4 = 1/8 turn, exactly
  for (int i = 1; i < kCordicSteps; ++i) {
    int64_t sum = 0;
    for (int k = 0;; ++k) {
      const int shift = i * (2 * k + 1);
      if (shift >= 62) break;
      const int64_t term = (kTurn62PerRad >> shift) / (2 * k + 1);
      sum += (k % 2 == 0) ? term : -term;
    }
    t[static_cast<unsigned>(i)] = sum;
  }
  return t;
}
inline constexpr std::array<int64_t, kCordicSteps> kAtanTurn62 = make_atan_table();

// CORDIC vectoring: the angle of (x, y) in turn62 units, in (-1/2, 1/2] turn; (0, 0) gives 0.
// Precondition |x|, |y| <= 2^62 (callers pass nm-scale values far below). The vector is first
// normalised so its larger component lies in [2^57, 2^58): CORDIC growth (1.65 * sqrt 2) keeps
// every intermediate below 2^60. Residual angle after 34 steps < 2^-33 rad (0.2 bam).
constexpr int64_t atan2_turn62(int64_t y, int64_t x) noexcept {
  if (x == 0 && y == 0) return 0;
  int64_t z = 0;
  if (x < 0) {  // rotate by -/+ a quarter turn into the right half-plane
    const int64_t t = x;
    if (y >= 0) { x = y; y = -t; z = int64_t{1} << 60; }
    else        { x = -y; y = t; z = -(int64_t{1} << 60); }
  }
  const uint64_t m = static_cast<uint64_t>(x > (y < 0 ? -y : y) ? x : (y < 0 ? -y : y));
  const int lz = __builtin_clzll(m);  // m > 0 here; 6 leading zeros puts m in [2^57, 2^58)
  const int sh = lz > 6 ? lz - 6 : 0;
  const int rsh = lz < 6 ? 6 - lz : 0;
  // Left shift of a possibly negative value is done on the magnitude to stay defined.
  auto scale = [&](int64_t v) -> int64_t {
    if (rsh > 0) return v >> rsh;
    const uint64_t u = static_cast<uint64_t>(v) << sh;  // modular, then reinterpreted
    return static_cast<int64_t>(u);
  };
  x = scale(x);
  y = scale(y);
  // Unrolled: on a 32-bit core a 64-bit shift by a constant is three instructions, by a
  // variable a branch and six (the firmware's IK runs this six times a request).
#pragma GCC unroll 34
  for (int i = 0; i < kVectorSteps; ++i) {
    const int64_t xs = x >> i, ys = y >> i;  // arithmetic shifts (defined in C++20)
    if (y > 0) { x += ys; y -= xs; z += kAtanTurn62[static_cast<unsigned>(i)]; }
    else       { x -= ys; y += xs; z -= kAtanTurn62[static_cast<unsigned>(i)]; }
  }
  return z;
}

// atan2(y, x) as a binary angle (rounded from turn62). Same precondition.
constexpr Bam32 atan2_bam(int64_t y, int64_t x) noexcept {
  const int64_t z = rshift_round(atan2_turn62(y, x), 30);  // in [-2^31, 2^31]
  return Bam32(static_cast<uint32_t>(static_cast<uint64_t>(z)));  // modular: +pi == -pi
}

// CORDIC rotation, used only at compile time to build the sine table: (cos a, sin a) in Q61
// for a in turn62 units, |a| <= 1/8 turn.
struct CosSinQ61 {
  int64_t c, s;
};
constexpr CosSinQ61 cordic_rotate_q61(int64_t a) noexcept {
  int64_t x = 1400229935014726477;  // 1/K (CORDIC gain inverse) in Q61
  int64_t y = 0;
  for (int i = 0; i < kCordicSteps; ++i) {
    const int64_t xs = x >> i, ys = y >> i;
    if (a >= 0) { x -= ys; y += xs; a -= kAtanTurn62[static_cast<unsigned>(i)]; }
    else        { x += ys; y -= xs; a += kAtanTurn62[static_cast<unsigned>(i)]; }
  }
  return {x, y};
}

// sin(2 pi i / 256) in Q2.30 for i = 0..255, built from the first octant by symmetry.
constexpr std::array<int32_t, 256> make_sin_table() noexcept {
  std::array<int32_t, 256> t{};
  for (int i = 0; i <= 32; ++i) {
    const CosSinQ61 cs = cordic_rotate_q61(static_cast<int64_t>(i) << 54);  // i/256 turn
    const int32_t s = static_cast<int32_t>(rshift_round(cs.s, 31));
    const int32_t c = static_cast<int32_t>(rshift_round(cs.c, 31));
    const auto u = [](int k) { return static_cast<unsigned>(k & 255); };
    t[u(i)] = s;            // sin(a)
    t[u(64 - i)] = c;       // sin(pi/2 - a) = cos(a)
    t[u(64 + i)] = c;       // sin(pi/2 + a)
    t[u(128 - i)] = s;      // sin(pi - a)
    t[u(128 + i)] = -s;     // sin(pi + a)
    t[u(192 - i)] = -c;
    t[u(192 + i)] = -c;
    t[u(256 - i)] = -s;
  }
  return t;
}
inline constexpr std::array<int32_t, 256> kSinQ30 = make_sin_table();

struct CosSinQ30 {
  int32_t cos_q30;
  int32_t sin_q30;
};

// cos and sin of a binary angle, Q2.30 (1.0 = 2^30). Table of 256 + angle addition with the
// Taylor series of the remainder d < 2 pi / 256 (d, d^2 .. d^5 in Q31; truncation < 1e-12).
// Products: Q30 * Q31 = Q61 in int64, sum < 2^62; result rounded to Q30. No overflow possible.
constexpr CosSinQ30 cos_sin(Bam32 a) noexcept {
  const uint32_t raw = a.raw();
  const unsigned i = raw >> 24;
  const int64_t f = static_cast<int64_t>(raw & 0xFFFFFFu);
  constexpr int64_t kPiQ32 = 13493037705;  // pi * 2^32
  const int64_t d = (f * kPiQ32) >> 32;     // remainder in rad, Q31 (< 5.3e7)
  const int64_t d2 = (d * d) >> 31;
  const int64_t d3 = (d2 * d) >> 31;
  const int64_t d4 = (d2 * d2) >> 31;
  const int64_t d5 = (d4 * d) >> 31;
  const int64_t cos_d = (int64_t{1} << 31) - d2 / 2 + d4 / 24;
  const int64_t sin_d = d - d3 / 6 + d5 / 120;
  const int64_t s0 = kSinQ30[i];
  const int64_t c0 = kSinQ30[(i + 64u) & 255u];
  const int64_t s = s0 * cos_d + c0 * sin_d;  // Q61
  const int64_t c = c0 * cos_d - s0 * sin_d;
  return {static_cast<int32_t>(rshift_round(c, 31)), static_cast<int32_t>(rshift_round(s, 31))};
}

}  // namespace rrr::core

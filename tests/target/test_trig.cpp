// Integer trig and helpers of the core against <cmath> and exact integer arithmetic.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rrr/core/fixed.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/core/trig.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;
using rrr::convert::kPi;

TEST(Trig, SinCosWithin3e9EverywhereOnAGrid) {
  double worst = 0;
  for (uint64_t k = 0; k < (uint64_t{1} << 32); k += 40009) {  // ~107k angles, all octants
    const core::Bam32 a(static_cast<uint32_t>(k));
    const double rad = a.raw() * (2.0 * kPi / 4294967296.0);
    const core::CosSinQ30 cs = core::cos_sin(a);
    const double ec = std::abs(cs.cos_q30 / 1073741824.0 - std::cos(rad));
    const double es = std::abs(cs.sin_q30 / 1073741824.0 - std::sin(rad));
    worst = std::max({worst, ec, es});
    ASSERT_LE(std::max(ec, es), 3e-9) << "raw 0x" << std::hex << a.raw();
  }
  std::printf("[ sin/cos ] max error %.3g (Q30 ulp 9.3e-10)\n", worst);
}

TEST(Trig, Atan2WithinTwoBam) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> v(-(int64_t{1} << 40), int64_t{1} << 40);
  double worst = 0;
  for (int n = 0; n < 200000; ++n) {
    int64_t x = v(rng), y = v(rng);
    if (n % 7 == 0) x >>= (n % 35);  // small and lopsided vectors too
    if (n % 11 == 0) y >>= (n % 40);
    const double ref = std::atan2(static_cast<double>(y), static_cast<double>(x));
    const double err = core::bam_diff(core::atan2_bam(y, x), convert::bam_from_rad(ref));
    worst = std::max(worst, std::abs(err));
    ASSERT_LE(std::abs(err), 2.0) << "y " << y << " x " << x;
  }
  std::printf("[ atan2 ] max error %.0f bam\n", worst);
  EXPECT_EQ(core::atan2_bam(0, 0).raw(), 0u);
  EXPECT_EQ(core::atan2_bam(0, -5).raw(), 0x80000000u);  // pi
  EXPECT_EQ(core::atan2_bam(7, 0).raw(), 0x40000000u);
  EXPECT_EQ(core::atan2_bam(-7, 0).raw(), 0xC0000000u);
}

TEST(Fixed, IsqrtExactForAllSizes) {
  std::mt19937_64 rng(5);
  for (int n = 0; n < 100000; ++n) {
    const uint64_t x = rng() >> (n % 64);
    const uint64_t r = core::isqrt_floor(x);
    ASSERT_LE(r * r, x);
    ASSERT_GT((r + 1) * (r + 1), x) << x;  // r < 2^32 so (r+1)^2 fits unless r = 2^32-1
  }
  EXPECT_EQ(core::isqrt_floor(UINT64_MAX), 0xFFFFFFFFu);
  EXPECT_EQ(core::isqrt_round(8), 3u);
  EXPECT_EQ(core::isqrt_round(6), 2u);
}

TEST(Fixed, SaturatingHelpers) {
  EXPECT_EQ(core::add_sat_i32(INT32_MAX, 1), INT32_MAX);
  EXPECT_EQ(core::sub_sat_i32(INT32_MIN, 1), INT32_MIN);
  EXPECT_EQ(core::add_sat_i64(INT64_MAX, INT64_MAX), INT64_MAX);
  EXPECT_EQ(core::add_sat_i64(INT64_MIN, -1), INT64_MIN);
  EXPECT_EQ(core::mul_sat_i64(INT64_MIN, -1), INT64_MAX);
  EXPECT_EQ(core::mul_sat_i64(INT64_MAX, -2), INT64_MIN);
  EXPECT_EQ(core::rshift_round(INT64_MIN, 16), -((int64_t{1} << 47) - 1));  // |v| saturates first
  EXPECT_EQ(core::rshift_round(-3, 1), -2);  // ties away from zero
  EXPECT_EQ(core::rshift_round(3, 1), 2);
  EXPECT_EQ(core::div_round(INT64_MIN, 1), -INT64_MAX);  // |INT64_MIN| saturates
  EXPECT_EQ(core::div_round(-7, 2), -4);
  EXPECT_EQ(core::div_round(5, 0), 0);
  EXPECT_EQ(core::Bam32(0xFFFFFFFFu) + core::Bam32(2), core::Bam32(1));  // wraps by design
  EXPECT_EQ(core::bam_diff(core::Bam32(5), core::Bam32(0xFFFFFFFBu)), 10);
}

}  // namespace

// The host's one set of conversions from doubles to wire units and core formats
// (host/convert): rounded to nearest, saturated at the integer's limits, NaN refused.
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "rrr/convert/convert.hpp"

namespace rrr::convert {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(HostConvert, NaNIsRefusedByEveryConversion) {
  EXPECT_FALSE(nm_from_mm(kNaN).has_value());
  EXPECT_FALSE(nm_from_mm(-kNaN).has_value());
  EXPECT_FALSE(nrad_from_rad(kNaN).has_value());
  EXPECT_FALSE(nrad64_from_rad(kNaN).has_value());
  EXPECT_FALSE(counts_from_rad(kNaN).has_value());
  EXPECT_FALSE(q16_from(kNaN).has_value());
  EXPECT_FALSE(bam_from_rad_checked(kNaN).has_value());
  EXPECT_THROW(to_fixed(rrr::Pose{kNaN, 0, 0}), std::invalid_argument);
  EXPECT_THROW(to_fixed(rrr::Pose{0, 0, kNaN}), std::invalid_argument);
  EXPECT_THROW(or_throw(nm_from_mm(kNaN), "x"), std::invalid_argument);
}

TEST(HostConvert, InfinitySaturates) {
  EXPECT_EQ(nm_from_mm(kInf), INT32_MAX);
  EXPECT_EQ(nm_from_mm(-kInf), INT32_MIN);
  EXPECT_EQ(nrad_from_rad(kInf), INT32_MAX);
  EXPECT_EQ(nrad_from_rad(-kInf), INT32_MIN);
  EXPECT_EQ(nrad64_from_rad(kInf), INT64_MAX);
  EXPECT_EQ(nrad64_from_rad(-kInf), INT64_MIN);
  EXPECT_EQ(counts_from_rad(kInf), INT32_MAX);
  EXPECT_EQ(counts_from_rad(-kInf), INT32_MIN);
  EXPECT_EQ(q16_from(kInf)->raw(), INT32_MAX);
  EXPECT_EQ(q16_from(-kInf)->raw(), INT32_MIN);
  // An angle has no value at infinity: refused, not saturated.
  EXPECT_FALSE(bam_from_rad_checked(kInf).has_value());
}

// int32 nm ends at +-2147.483647 mm: 2.15 m saturates instead of wrapping to about -2.145 m
// (what a static_cast of the rounded int64 gave).
TEST(HostConvert, LengthsBeyondTheInt32RangeSaturate) {
  EXPECT_EQ(nm_from_mm(2150.0), INT32_MAX);
  EXPECT_EQ(nm_from_mm(-2150.0), INT32_MIN);
  EXPECT_EQ(nm_from_mm(2147.483647), 2147483647);
  EXPECT_EQ(nm_from_mm(2147.483646), 2147483646);
  EXPECT_EQ(nm_from_mm(-2147.483648), INT32_MIN);
  EXPECT_EQ(nm_from_mm(-2147.483647), -2147483647);
  EXPECT_EQ(nm_from_mm(1e300), INT32_MAX);  // the product overflows to Inf: still the limit
  EXPECT_EQ(nrad_from_rad(2.15), INT32_MAX);
  EXPECT_EQ(nrad_from_rad(-2.15), INT32_MIN);
  EXPECT_EQ(nrad64_from_rad(2.15), 2150000000);
  EXPECT_EQ(nrad64_from_rad(-2.15), -2150000000);
  EXPECT_EQ(nrad64_from_rad(1e10), INT64_MAX);  // 1e19 nrad > 2^63
  EXPECT_EQ(nrad64_from_rad(-1e10), INT64_MIN);
}

TEST(HostConvert, RoundsToNearestTiesToEven) {
  EXPECT_EQ(round_sat<int32_t>(2.5), 2);
  EXPECT_EQ(round_sat<int32_t>(3.5), 4);
  EXPECT_EQ(round_sat<int32_t>(-2.5), -2);
  EXPECT_EQ(round_sat<int32_t>(-3.5), -4);
  EXPECT_EQ(round_sat<int32_t>(2.4999), 2);
  EXPECT_EQ(round_sat<int32_t>(-2.5001), -3);
  EXPECT_EQ(nm_from_mm(1.0000004), 1000000);
  EXPECT_EQ(nm_from_mm(1.0000006), 1000001);
  EXPECT_EQ(nm_from_mm(-1.0000006), -1000001);
  EXPECT_EQ(nrad_from_rad(0.1234567894), 123456789);
  EXPECT_EQ(nrad_from_rad(-0.1234567896), -123456790);
  EXPECT_EQ(q16_from(0.5 / 65536.0)->raw(), 0);  // exactly half a step: to even
  EXPECT_EQ(q16_from(1.5 / 65536.0)->raw(), 2);
  EXPECT_EQ(q16_from(-1.25)->raw(), -81920);
}

TEST(HostConvert, EncoderCountsAreTwoToThe24ATurnAndRoundTrip) {
  EXPECT_EQ(counts_from_rad(2.0 * kPi), 16777216);
  EXPECT_EQ(counts_from_rad(-kPi), -8388608);
  EXPECT_EQ(counts_from_rad(0.5 * 2.0 * kPi / 16777216.0), 0);  // half a count, to even
  for (int32_t k = -8388608; k <= 8388608; k += 4099) {
    ASSERT_EQ(counts_from_rad(rad_from_counts(k)), k) << "count " << k;
  }
  // Not wrapped: 200 turns is 3355443200 counts, beyond int32.
  EXPECT_EQ(counts_from_rad(200 * 2.0 * kPi), INT32_MAX);
}

TEST(HostConvert, WholePosesAndModelsRoundTripWithinTheRounding) {
  const rrr::Pose p{12.3456789, -7.654321, 0.0123456};
  const PoseFx f = to_fixed(p);
  EXPECT_EQ(f.x_nm, 12345679);
  EXPECT_EQ(f.y_nm, -7654321);
  const rrr::Pose back = to_double(f);
  EXPECT_NEAR(back.x_mm, p.x_mm, 0.5e-6);
  EXPECT_NEAR(back.y_mm, p.y_mm, 0.5e-6);
  EXPECT_NEAR(back.phi_rad, p.phi_rad, 0.5 / kBamPerRadD + 1e-15);
  // Binary angles wrap modulo one turn: 2 pi + x is x.
  EXPECT_EQ(bam_from_rad(2.0 * kPi + 0.25).raw(), bam_from_rad(0.25).raw());
}

}  // namespace
}  // namespace rrr::convert

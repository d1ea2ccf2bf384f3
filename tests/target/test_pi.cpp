// The per-axis PI of eq. (13) and its fuzzy-adaptive form against the double reference, and
// the clamps and anti-windup at extreme inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "reference_controller.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/core/pi.hpp"

namespace {

namespace core = rrr::core;

core::AxisGains gains_nm() {
  core::AxisGains g;
  g.kp0 = core::Q16::from_int(1);
  g.ki0 = core::Q16::from_int(1);
  g.e_range = 500000;   // 0.5 mm
  g.ec_range = 500000;  // 0.5 mm per adjustment
  g.dkp_range = core::Q16::ratio(1, 4);
  g.dki_range = core::Q16::ratio(1, 4);
  g.integral_limit = 5000000;
  g.u_limit = 2000000;
  return g;
}
rrr::ref::AxisGainsD as_double(const core::AxisGains& g) {
  namespace h = rrr::convert;
  return {h::from_q16(g.kp0), h::from_q16(g.ki0), double(g.e_range), double(g.ec_range),
          h::from_q16(g.dkp_range), h::from_q16(g.dki_range), h::from_q16(g.kp_min),
          h::from_q16(g.kp_max), h::from_q16(g.ki_min), h::from_q16(g.ki_max),
          double(g.integral_limit), double(g.u_limit)};
}

TEST(Pi, ConventionalIsEquation13) {
  core::AxisGains g = gains_nm();
  core::AxisState s;
  // Kp = Ki = 1, T = 0.5 s: u(1) = e1 + 0.5 e1; u(2) = e2 + 0.5 (e1 + e2).
  EXPECT_EQ(core::pi_update(s, g, core::PiMode::conventional, 100000, 500), 150000);
  EXPECT_EQ(s.ec, 0);  // no previous error in this move
  EXPECT_EQ(core::pi_update(s, g, core::PiMode::conventional, -40000, 500), -40000 + 30000);
  EXPECT_EQ(s.ec, -140000);
}

class PiModes : public ::testing::TestWithParam<core::PiMode> {};

TEST_P(PiModes, SequencesMatchDoubleReferenceWithinRounding) {
  const bool fuzzy = GetParam() == core::PiMode::fuzzy;
  const core::AxisGains g = gains_nm();
  const rrr::ref::AxisGainsD gd = as_double(g);
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<int32_t> err(-800000, 800000);
  double worst = 0;
  for (int seq = 0; seq < 2000; ++seq) {
    core::AxisState s;
    rrr::ref::AxisStateD sd;
    for (int k = 0; k < 8; ++k) {
      const int32_t e = err(rng) >> (k / 2);
      const int32_t u = core::pi_update(s, g, GetParam(), e, 1000);
      const double ud = rrr::ref::pi_update(sd, gd, fuzzy, e, 1.0);
      // Gains are Q16: the products differ from double by rounding to nm only, except where
      // the fuzzy output lands exactly on a set boundary (none here: the inputs are integers
      // and the domain mapping is rounded the same way in both, within 2^-17).
      worst = std::max(worst, std::abs(u - ud));
      ASSERT_LE(std::abs(u - ud), 2.0) << "seq " << seq << " k " << k << " e " << e;
    }
  }
  std::printf("[ %s ] max |u_fixed - u_double| = %.3f nm\n", fuzzy ? "fuzzy" : "conventional",
              worst);
}

INSTANTIATE_TEST_SUITE_P(Both, PiModes,
                         ::testing::Values(core::PiMode::conventional, core::PiMode::fuzzy));

TEST(Pi, FuzzyAdaptsGainsPerTables) {
  const core::AxisGains g = gains_nm();
  // e = PB (saturated), ec = Z: Table 1 says NS, Table 2 says PS: Kp = 1 - 1/8, Ki = 1 + 1/8.
  const core::GainDelta d = core::fuzzy_gain_delta(g, 500000, 0);
  EXPECT_EQ(d.dkp.raw(), -(1 << 16) / 8);
  EXPECT_EQ(d.dki.raw(), (1 << 16) / 8);
}

TEST(Pi, ExtremeErrorsSaturateAndDoNotWindUp) {
  const core::AxisGains g = gains_nm();
  for (core::PiMode mode : {core::PiMode::conventional, core::PiMode::fuzzy}) {
    core::AxisState s;
    for (int k = 0; k < 100; ++k) {
      EXPECT_EQ(core::pi_update(s, g, mode, INT32_MAX, 1000), g.u_limit);
      EXPECT_TRUE(s.saturated);
    }
    // The sum stayed at what it was when the output first saturated (here: zero, since the
    // first e alone saturates u), so reversing the error reverses u at once.
    EXPECT_LE(s.e_sum, g.integral_limit);
    const int32_t u = core::pi_update(s, g, mode, -100000, 1000);
    EXPECT_LT(u, 0) << "wound up: sum " << s.e_sum;
    // Alternating extremes: huge ec, still inside the limits every time.
    for (int k = 0; k < 50; ++k) {
      const int32_t e = (k % 2) ? INT32_MIN : INT32_MAX;
      const int32_t v = core::pi_update(s, g, mode, e, 1000);
      EXPECT_LE(std::abs(int64_t{v}), g.u_limit);
      EXPECT_LE(std::abs(s.e_sum), g.integral_limit);
      EXPECT_GE(s.kp.raw(), g.kp_min.raw());
      EXPECT_LE(s.kp.raw(), g.kp_max.raw());
      EXPECT_GE(s.ki.raw(), g.ki_min.raw());
      EXPECT_LE(s.ki.raw(), g.ki_max.raw());
    }
  }
}

// Gains at the edges of Q16.16 (raw INT32_MAX ~ 32768, INT32_MIN = -32768) against errors at
// the edges of int32: every product and sum saturates to the limits, none wraps to the other sign.
TEST(Pi, GainsAndErrorsAtTheirFormatLimitsSaturateWithTheRightSign) {
  EXPECT_EQ(core::mul_q16_sat(INT64_MAX, core::Q16::from_raw(INT32_MAX)), (int64_t{1} << 47) - 1);
  EXPECT_EQ(core::mul_q16_sat(INT64_MIN, core::Q16::from_raw(INT32_MAX)), -((int64_t{1} << 47) - 1));
  EXPECT_EQ(core::mul_q16_sat(INT64_MAX, core::Q16::from_raw(INT32_MIN)), -((int64_t{1} << 47) - 1));
  EXPECT_EQ(core::mul_q16_sat(INT32_MIN, core::Q16::from_raw(INT32_MIN)), int64_t{1} << 46);  // exact: 2^62 / 2^16
  EXPECT_EQ(add_sat(core::Q16::from_raw(INT32_MAX), core::Q16::from_int(1)).raw(), INT32_MAX);
  EXPECT_EQ(add_sat(core::Q16::from_raw(INT32_MIN), core::Q16::from_int(-1)).raw(), INT32_MIN);
  EXPECT_EQ(core::Q16::ratio(INT64_MAX, 1).raw(), INT32_MAX);
  EXPECT_EQ(core::Q16::ratio(INT64_MIN, 1).raw(), INT32_MIN);
  for (core::PiMode mode : {core::PiMode::conventional, core::PiMode::fuzzy}) {
    core::AxisGains g = gains_nm();
    g.kp0 = g.kp_max = g.ki0 = g.ki_max = core::Q16::from_raw(INT32_MAX);
    g.kp_min = g.ki_min = core::Q16::from_int(0);
    g.u_limit = INT32_MAX;
    g.integral_limit = INT64_MAX;
    for (int32_t e : {INT32_MAX, INT32_MIN, INT32_MAX - 1, INT32_MIN + 1, 1, -1}) {
      core::AxisState s;
      for (int k = 0; k < 5; ++k) {
        const int32_t u = core::pi_update(s, g, mode, e, INT32_MAX);
        EXPECT_EQ(u > 0, e > 0) << "e " << e << " step " << k << ": u " << u;
        EXPECT_EQ(u < 0, e < 0) << "e " << e << " step " << k << ": u " << u;
        if (std::abs(int64_t{e}) > 1000) {
          EXPECT_GE(std::abs(int64_t{u}), int64_t{INT32_MAX}) << "not saturated: e " << e << ", u " << u;
        }
        // Anti-windup may hold the sum (at zero here); it never takes the opposite sign.
        EXPECT_FALSE(e > 0 ? s.e_sum < 0 : s.e_sum > 0) << "the sum wrapped: " << s.e_sum;
      }
    }
  }
}

TEST(Pi, IntegralClampHolds) {
  core::AxisGains g = gains_nm();
  g.u_limit = INT32_MAX;  // only the integral clamp acts
  core::AxisState s;
  for (int k = 0; k < 100; ++k) core::pi_update(s, g, core::PiMode::conventional, 1000000, 1000);
  EXPECT_EQ(s.e_sum, g.integral_limit);
}

TEST(Pi, DegenerateParametersAreDefined) {
  core::AxisGains g = gains_nm();
  g.u_limit = -5;
  g.integral_limit = -1;
  g.e_range = 0;
  g.ec_range = -3;
  core::AxisState s;
  EXPECT_EQ(core::pi_update(s, g, core::PiMode::fuzzy, 12345, -10), 0);
  EXPECT_EQ(s.e_sum, 0);
}

}  // namespace

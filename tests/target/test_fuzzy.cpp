// The fixed-point fuzzy inference against its definition evaluated in double (reference_
// controller.hpp): on a 161 x 161 grid over the domain and at random points, for both tables.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "reference_controller.hpp"
#include "rrr/core/fuzzy.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/core/pi.hpp"

namespace {

namespace core = rrr::core;
constexpr double kHalfUlp = 0.5 / 65536.0;

// The core sees its inputs in Q16; the reference evaluates the definition at exactly that
// input (a Q16 value is exact in double), so the comparison measures the inference alone.
double fixed_at(const core::RuleTable& t, double e, double ec) {
  const auto q = [](double v) { return static_cast<int32_t>(std::nearbyint(v * 65536.0)); };
  return core::fuzzy_infer_q16(t, q(e), q(ec)) / 65536.0;
}
double ref_at(const core::RuleTable& t, double e, double ec) {
  const auto q = [](double v) { return std::nearbyint(v * 65536.0) / 65536.0; };
  return rrr::ref::fuzzy_infer(t, q(e), q(ec));
}

struct Table {
  const char* name;
  const core::RuleTable* rules;
};
class FuzzyTables : public ::testing::TestWithParam<Table> {};

TEST_P(FuzzyTables, Grid161x161MatchesDefinition) {
  const core::RuleTable& t = *GetParam().rules;
  double worst = 0;
  for (int i = 0; i <= 160; ++i)
    for (int k = 0; k <= 160; ++k) {
      const double e = -4.0 + i * 0.05, ec = -4.0 + k * 0.05;
      const double f = fixed_at(t, e, ec), r = ref_at(t, e, ec);
      worst = std::max(worst, std::abs(f - r));
      ASSERT_LE(std::abs(f - r), kHalfUlp) << GetParam().name << " at e=" << e << " ec=" << ec
                                           << ": fixed " << f << " ref " << r;
    }
  std::printf("[ %s ] 161x161 grid: max |fixed - double| = %.3g\n", GetParam().name, worst);
}

// The same grid with the reference fed the decimal grid values themselves (-4 + 0.05 i in
// double, not their Q16 roundings): the rounding of the input to Q16 changes no result either.
TEST_P(FuzzyTables, Grid161x161MatchesDefinitionAtUnroundedInputs) {
  const core::RuleTable& t = *GetParam().rules;
  for (int i = 0; i <= 160; ++i)
    for (int k = 0; k <= 160; ++k) {
      const double e = -4.0 + i * 0.05, ec = -4.0 + k * 0.05;
      const double f = fixed_at(t, e, ec), r = rrr::ref::fuzzy_infer(t, e, ec);
      ASSERT_LE(std::abs(f - r), kHalfUlp) << "e=" << e << " ec=" << ec << ": fixed " << f
                                           << " ref " << r;
    }
}

TEST_P(FuzzyTables, RandomPointsMatchDefinition) {
  const core::RuleTable& t = *GetParam().rules;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> in_domain(-4.0, 4.0), wide(-50.0, 50.0);
  for (int n = 0; n < 200000; ++n) {
    const double e = n % 4 == 0 ? wide(rng) : in_domain(rng);
    const double ec = n % 5 == 0 ? wide(rng) : in_domain(rng);
    const double f = fixed_at(t, std::clamp(e, -4.0, 4.0), std::clamp(ec, -4.0, 4.0));
    const double r = ref_at(t, e, ec);  // the reference clamps itself
    ASSERT_LE(std::abs(f - r), kHalfUlp) << "e=" << e << " ec=" << ec;
  }
}

TEST_P(FuzzyTables, HitsEveryCentreAndTieMeans) {
  // At the peaks (e, ec) = (2i-4, 2k-4) only one rule fires fully: the table cell itself.
  const core::RuleTable& t = *GetParam().rules;
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 5; ++k) {
      const double v = fixed_at(t, 2.0 * i - 4, 2.0 * k - 4);
      EXPECT_EQ(v, 2.0 * (static_cast<int>(t[static_cast<size_t>(i)][static_cast<size_t>(k)]) - 2));
    }
}

INSTANTIATE_TEST_SUITE_P(BothTables, FuzzyTables,
                         ::testing::Values(Table{"dKp", &core::kRulesKp}, Table{"dKi", &core::kRulesKi}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Fuzzy, TableTwoCornerIsTheMirrorOfItsOpposite) {
  // docs/errata.md: the "M" at e = NB, ec = PB reads Z, the negative of the cell e = PB, ec = NB.
  EXPECT_EQ(core::kRulesKi[0][4], core::FuzzySet::Z);
  EXPECT_EQ(static_cast<int>(core::kRulesKi[0][4]) - 2, 2 - static_cast<int>(core::kRulesKi[4][0]));
  // As printed, Table 2 is antisymmetric in every cell but one pair: (NS, PB) = Z against
  // (PS, NB) = NS. Kept as printed; this pins the data so a silent edit shows up.
  int broken = 0;
  for (size_t i = 0; i < 5; ++i)
    for (size_t k = 0; k < 5; ++k)
      broken += static_cast<int>(core::kRulesKi[i][k]) - 2 !=
                2 - static_cast<int>(core::kRulesKi[4 - i][4 - k]);
  EXPECT_EQ(broken, 2);
  EXPECT_EQ(core::kRulesKi[1][4], core::FuzzySet::Z);
  EXPECT_EQ(core::kRulesKi[3][0], core::FuzzySet::NS);
}

TEST(Fuzzy, TieIsMeanOfCentres) {
  // e = 1 is half NS-free: mu_Z = mu_PS = 1/2; with ec = 0 (mu_Z = 1) the rules (Z, Z) -> Z and
  // (PS, Z) -> NS fire at 1/2 each: dKp is the mean of 0 and -2.
  EXPECT_EQ(core::fuzzy_infer_q16(core::kRulesKp, 1 << 16, 0), -(1 << 16));
}

TEST(Fuzzy, DomainMappingClampsAndRounds) {
  EXPECT_EQ(core::to_domain_q16(50000, 100000), 2 << 16);          // e = e1/2 -> 2
  EXPECT_EQ(core::to_domain_q16(-100000, 100000), -(4 << 16));
  EXPECT_EQ(core::to_domain_q16(INT64_MAX, 100000), 4 << 16);      // saturated error
  EXPECT_EQ(core::to_domain_q16(INT64_MIN, 100000), -(4 << 16));
  EXPECT_EQ(core::to_domain_q16(123, 0), 0);                       // no range: no adaptation
  EXPECT_EQ(core::to_domain_q16(INT64_MIN, INT64_MAX), -(4 << 16));
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int32_t> v(-3000000, 3000000), r(1, 2000000);
  for (int n = 0; n < 100000; ++n) {
    const int32_t x = v(rng), range = r(rng);
    const double ref = std::clamp(x * 4.0 / range, -4.0, 4.0) * 65536.0;
    EXPECT_LE(std::abs(core::to_domain_q16(x, range) - ref), 0.5 + 1e-9) << x << "/" << range;
  }
  // Extreme inputs of the inference itself are clamped, not UB.
  EXPECT_EQ(core::fuzzy_infer_q16(core::kRulesKp, INT32_MAX, INT32_MIN),
            core::fuzzy_infer_q16(core::kRulesKp, 4 << 16, -(4 << 16)));
}

}  // namespace

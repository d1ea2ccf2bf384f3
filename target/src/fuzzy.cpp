#include "rrr/core/fuzzy.hpp"

namespace rrr::core {

int32_t to_domain_q16(int64_t value, int64_t range) noexcept {
  if (range <= 0) return 0;
  // Clamp first so the product stays small: |value| beyond range is clamped anyway.
  const int64_t v = clamp_i64(value, -range, range);
  // |v| <= range, so |v| * 2^18 / range <= 2^18: but v * 2^18 itself must not overflow.
  const int64_t q = range <= (int64_t{1} << 44)
                        ? div_round(v * (kDomainN << 16), range)
                        : div_round(v, rshift_round(range, 18) > 0 ? rshift_round(range, 18) : 1);
  return static_cast<int32_t>(clamp_i64(q, -kDomainMaxQ16, kDomainMaxQ16));
}

namespace {

// 2 mu_j(x) in Q16 for the set peaked at c_j = 2 (j - 2): 2 - |x - c_j|, floored at 0.
int32_t mu2_q16(int32_t x_q16, int j) noexcept {
  const int32_t c = (2 * (j - 2)) << 16;
  const int32_t d = x_q16 > c ? x_q16 - c : c - x_q16;  // <= 8 * 2^16, no overflow
  const int32_t m = (2 << 16) - d;
  return m > 0 ? m : 0;
}

}  // namespace

int32_t fuzzy_infer_q16(const RuleTable& rules, int32_t e_q16, int32_t ec_q16) noexcept {
  const int32_t e = clamp_i32(e_q16, -kDomainMaxQ16, kDomainMaxQ16);
  const int32_t ec = clamp_i32(ec_q16, -kDomainMaxQ16, kDomainMaxQ16);
  std::array<int32_t, 5> mu_e{}, mu_ec{}, strength{};
  for (int j = 0; j < 5; ++j) {
    mu_e[static_cast<unsigned>(j)] = mu2_q16(e, j);
    mu_ec[static_cast<unsigned>(j)] = mu2_q16(ec, j);
  }
  for (unsigned i = 0; i < 5; ++i) {
    if (mu_e[i] == 0) continue;
    for (unsigned k = 0; k < 5; ++k) {
      const int32_t w = mu_e[i] < mu_ec[k] ? mu_e[i] : mu_ec[k];
      const auto out = static_cast<unsigned>(rules[i][k]);
      if (w > strength[out]) strength[out] = w;
    }
  }
  int32_t best = 0;
  for (int32_t s : strength) best = s > best ? s : best;
  // Every point of [-4, 4] has membership >= 1/2 in some set, so best > 0 here.
  int64_t sum = 0;
  int64_t count = 0;
  for (int j = 0; j < 5; ++j) {
    if (strength[static_cast<unsigned>(j)] == best && best > 0) {
      sum += int64_t{2 * (j - 2)} << 16;
      ++count;
    }
  }
  return count > 0 ? static_cast<int32_t>(div_round(sum, count)) : 0;
}

}  // namespace rrr::core

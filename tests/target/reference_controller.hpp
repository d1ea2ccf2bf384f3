// The fuzzy inference and PI of section 3.3 written directly from their definition in double:
// the yardstick for the core's fixed-point version (tests) and the double baseline of the
// benchmark. Independent of the core's code paths; only the rule tables are shared data.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "rrr/core/fuzzy.hpp"

namespace rrr::ref {

inline double membership(double x, int j) {  // triangle peaked at 2 (j - 2), half-width 2
  return std::max(0.0, 1.0 - std::abs(x - 2.0 * (j - 2)) / 2.0);
}

inline double fuzzy_infer(const rrr::core::RuleTable& rules, double e, double ec) {
  e = std::clamp(e, -4.0, 4.0);
  ec = std::clamp(ec, -4.0, 4.0);
  std::array<double, 5> strength{};
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 5; ++k) {
      const double w = std::min(membership(e, i), membership(ec, k));
      const auto out = static_cast<size_t>(rules[static_cast<size_t>(i)][static_cast<size_t>(k)]);
      strength[out] = std::max(strength[out], w);
    }
  const double best = *std::max_element(strength.begin(), strength.end());
  double sum = 0;
  int n = 0;
  for (int j = 0; j < 5; ++j)
    if (strength[static_cast<size_t>(j)] == best) {
      sum += 2.0 * (j - 2);
      ++n;
    }
  return sum / n;
}

struct AxisGainsD {
  double kp0 = 1, ki0 = 1, e1 = 1, ec1 = 1, dkp1 = 0.25, dki1 = 0.25;
  double kp_min = 0, kp_max = 2, ki_min = 0, ki_max = 2, sum_limit = 1, u_limit = 1;
};
struct AxisStateD {
  double sum = 0, e_prev = 0;
  bool has_prev = false;
};

// Eq. (13) with the fuzzy law, the same clamps and conditional integration as the core.
inline double pi_update(AxisStateD& s, const AxisGainsD& g, bool fuzzy, double e, double T_s) {
  const double ec = s.has_prev ? e - s.e_prev : 0.0;
  double kp = g.kp0, ki = g.ki0;
  if (fuzzy) {
    kp += fuzzy_infer(rrr::core::kRulesKp, e * 4.0 / g.e1, ec * 4.0 / g.ec1) * g.dkp1 / 4.0;
    ki += fuzzy_infer(rrr::core::kRulesKi, e * 4.0 / g.e1, ec * 4.0 / g.ec1) * g.dki1 / 4.0;
  }
  kp = std::clamp(kp, g.kp_min, g.kp_max);
  ki = std::clamp(ki, g.ki_min, g.ki_max);
  double sum = std::clamp(s.sum + e, -g.sum_limit, g.sum_limit);
  double u = kp * e + ki * T_s * sum;
  if ((u > g.u_limit && e > 0) || (u < -g.u_limit && e < 0)) {
    sum = s.sum;
    u = kp * e + ki * T_s * sum;
  }
  s.sum = sum;
  s.e_prev = e;
  s.has_prev = true;
  return std::clamp(u, -g.u_limit, g.u_limit);
}

}  // namespace rrr::ref

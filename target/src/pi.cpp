#include "rrr/core/pi.hpp"

namespace rrr::core {

namespace {

// dK = domain value (Q16, |.| <= 4) * range (Q16) / n: int64 product < 2^50, rounded to Q16.
Q16 scale_output(int32_t dom_q16, Q16 range) noexcept {
  const int64_t p = static_cast<int64_t>(dom_q16) * range.raw();  // Q32
  return Q16::from_raw(sat_i32(div_round(p, int64_t{kDomainN} << 16)));
}

int64_t integral_term(int64_t sum, Q16 ki, int32_t period_ms) noexcept {
  return div_round(mul_sat_i64(mul_q16_sat(sum, ki), period_ms), 1000);
}

}  // namespace

GainDelta fuzzy_gain_delta(const AxisGains& g, int32_t e, int32_t ec) noexcept {
  const int32_t e_dom = to_domain_q16(e, g.e_range);
  const int32_t ec_dom = to_domain_q16(ec, g.ec_range);
  return {scale_output(fuzzy_infer_q16(kRulesKp, e_dom, ec_dom), g.dkp_range),
          scale_output(fuzzy_infer_q16(kRulesKi, e_dom, ec_dom), g.dki_range)};
}

int32_t pi_update(AxisState& s, const AxisGains& g, PiMode mode, int32_t e,
                  int32_t period_ms) noexcept {
  const int32_t ec = s.has_prev ? sub_sat_i32(e, s.e_prev) : 0;
  Q16 kp = g.kp0, ki = g.ki0;
  if (mode == PiMode::fuzzy) {
    const GainDelta d = fuzzy_gain_delta(g, e, ec);
    kp = add_sat(kp, d.dkp);
    ki = add_sat(ki, d.dki);
  }
  kp = clamp(kp, g.kp_min, g.kp_max);
  ki = clamp(ki, g.ki_min, g.ki_max);
  const int64_t lim_i = g.integral_limit > 0 ? g.integral_limit : 0;
  const int64_t lim_u = g.u_limit > 0 ? g.u_limit : 0;
  const int32_t t_ms = period_ms > 0 ? period_ms : 0;

  const int64_t p_term = mul_q16_sat(e, kp);
  const int64_t sum_new = clamp_i64(add_sat_i64(s.e_sum, e), -lim_i, lim_i);
  int64_t u = add_sat_i64(p_term, integral_term(sum_new, ki, t_ms));
  int64_t sum = sum_new;
  // Conditional integration: if the output is saturated and e pushes it further, keep the
  // old sum (the integrator cannot wind up past what the output can deliver).
  if ((u > lim_u && e > 0) || (u < -lim_u && e < 0)) {
    sum = s.e_sum;
    u = add_sat_i64(p_term, integral_term(sum, ki, t_ms));
  }
  s.saturated = u > lim_u || u < -lim_u;
  u = clamp_i64(u, -lim_u, lim_u);
  s.e_sum = sum;
  s.e_prev = e;
  s.has_prev = true;
  s.ec = ec;
  s.kp = kp;
  s.ki = ki;
  s.u = static_cast<int32_t>(u);
  return s.u;
}

}  // namespace rrr::core

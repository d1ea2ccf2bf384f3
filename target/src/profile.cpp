#include "rrr/core/profile.hpp"

namespace rrr::core {

namespace {

constexpr int64_t kUsPerS = 1000000;

int64_t div_ceil_pos(int64_t n, int64_t d) noexcept { return n <= 0 ? 0 : (n + d - 1) / d; }

// Distance of the rising curve at tau (bam).
int64_t up(const Profile& p, int64_t tau) noexcept {
  if (tau <= 0) return 0;
  const int64_t ta = tau < p.t_accel_us ? tau : p.t_accel_us;
  const int64_t v_ta = mul_sat_i64(p.accel, ta) / kUsPerS;           // <= speed
  const int64_t ramp = mul_sat_i64(v_ta, ta) / (2 * kUsPerS);         // a ta^2 / 2
  if (tau <= p.t_accel_us) return ramp;
  return add_sat_i64(ramp, mul_sat_i64(p.speed, tau - p.t_accel_us) / kUsPerS);
}

}  // namespace

int64_t profile_distance(const Profile& p, int64_t tau_us) noexcept {
  if (tau_us >= p.t_total_us) return p.lead_bam;
  if (tau_us <= 0) return 0;
  // up() accelerates then cruises for ever: it is the true profile up to the end of the cruise,
  // and its mirror D - up(T - tau) is the true profile from the end of the ramp on. The middle
  // T/2 lies in both; the two halves meet there to within v * 1 us (the cruise time is rounded
  // up), and the later half waits at the earlier one's value so s stays monotone.
  const int64_t half = p.t_total_us / 2;
  const int64_t rise = up(p, tau_us <= half ? tau_us : half);
  if (tau_us <= half) return clamp_i64(rise, 0, p.lead_bam);
  const int64_t fall = p.lead_bam - up(p, p.t_total_us - tau_us);
  return clamp_i64(fall > rise ? fall : rise, 0, p.lead_bam);
}

bool plan_profile(Profile& p, const Joints& start, const Joints& goal, int64_t speed,
                  int64_t accel) noexcept {
  if (speed < 1 || speed > kMaxJointSpeed || accel < 1 || accel > kMaxJointAccel) return false;
  Profile q;
  q.start = start;
  for (unsigned i = 0; i < 3; ++i) {
    q.delta_bam[i] = bam_diff(goal[i], start[i]);
    const int64_t d = q.delta_bam[i] < 0 ? -int64_t{q.delta_bam[i]} : q.delta_bam[i];
    if (d > q.lead_bam) q.lead_bam = d;
  }
  q.accel = accel;
  q.speed = speed;
  if (q.lead_bam > 0) {
    q.t_accel_us = div_ceil_pos(speed * kUsPerS, accel);   // < 2^52
    if (q.t_accel_us > kMaxMoveUs) return false;
    const int64_t d_accel = up(q, q.t_accel_us);
    int64_t t_cruise = 0;
    if (2 * d_accel >= q.lead_bam) {
      // Triangle: peak speed sqrt(a D) (a D <= 2^63), reached at the middle.
      q.speed = isqrt_floor(static_cast<uint64_t>(accel) * static_cast<uint64_t>(q.lead_bam));
      if (q.speed < 1) q.speed = 1;
      q.t_accel_us = div_ceil_pos(q.speed * kUsPerS, accel);
    } else {
      t_cruise = div_ceil_pos((q.lead_bam - 2 * d_accel) * kUsPerS, q.speed);
    }
    q.t_total_us = 2 * q.t_accel_us + t_cruise;
    if (q.t_total_us > kMaxMoveUs) return false;
  }
  p = q;
  return true;
}

Joints sample_profile(const Profile& p, int64_t tau_us) noexcept {
  Joints out = p.start;
  if (p.lead_bam == 0) return out;
  const int64_t s = profile_distance(p, tau_us);
  for (unsigned i = 0; i < 3; ++i) {
    const int64_t step = div_round(int64_t{p.delta_bam[i]} * s, p.lead_bam);  // |.| <= |delta|
    out[i] = p.start[i] + Bam32::from_signed(static_cast<int32_t>(step));
  }
  return out;
}

}  // namespace rrr::core

// Joint-space move profile: trapezoidal velocity for the joint with the longest travel, the
// other two scaled to it so all three start and arrive together. Sampled at any time; integer
// only (bam, us). The profile never overshoots and ends exactly on the goal.
#pragma once

#include <array>
#include <cstdint>

#include "rrr/core/fixed.hpp"

namespace rrr::core {

using Joints = std::array<Bam32, 3>;

// Limits accepted by plan_profile: speed in [1, 2^31] bam/s (180 deg/s), acceleration in
// [1, 2^32] bam/s^2; a move longer than kMaxMoveUs is refused.
inline constexpr int64_t kMaxJointSpeed = int64_t{1} << 31;
inline constexpr int64_t kMaxJointAccel = int64_t{1} << 32;
inline constexpr int64_t kMaxMoveUs = int64_t{1} << 32;  // 71 minutes

struct Profile {
  Joints start{};
  std::array<int32_t, 3> delta_bam{};  // shortest signed travel of each joint
  int64_t lead_bam = 0;                // D = max |delta|
  int64_t speed = 0;                   // cruise (or peak) speed of the lead joint, bam/s
  int64_t accel = 0;                   // bam/s^2
  int64_t t_accel_us = 0;              // duration of the acceleration ramp
  int64_t t_total_us = 0;
};

// Plans start -> goal. Each joint takes the short way round (|delta| <= pi).
// Lead-joint distance travelled by time tau (s = lead distance):
//   up(tau)   = a tau^2 / 2 for tau < t_a, then up(t_a) + v (tau - t_a)
//   s(tau)    = up(tau) for tau <= T/2, then max(D - up(T - tau), up(T/2)), clamped to [0, D]
// (the rising curve, then the mirrored falling one: monotone, continuous to v * 1 us).
// Scaling: a tau / 1e6 <= v <= 2^31 bam/s, times tau <= 2^32 us, saturating; joint i is at
// start_i + delta_i * s / D (int64, < 2^62), rounded. Returns false (profile untouched) when the
// limits are out of range or the move would exceed kMaxMoveUs.
bool plan_profile(Profile& p, const Joints& start, const Joints& goal, int64_t speed_bam_per_s,
                  int64_t accel_bam_per_s2) noexcept;

// Setpoints at tau_us after the start (tau < 0 gives start, tau >= T gives the goal).
Joints sample_profile(const Profile& p, int64_t tau_us) noexcept;

// Lead-joint distance at tau (bam), exposed for tests.
int64_t profile_distance(const Profile& p, int64_t tau_us) noexcept;

}  // namespace rrr::core

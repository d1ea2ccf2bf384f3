// The joint-space trapezoid: the three joints start and arrive together, the lead joint keeps
// to its speed and acceleration limits, the motion is monotone and ends exactly on the goal.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rrr/core/profile.hpp"

namespace {

namespace core = rrr::core;

TEST(Profile, JointsArriveTogetherWithinLimits) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int32_t> d(-600000000, 600000000);  // up to 50 deg
  const int64_t v = 715827883, a = 3579139413;                       // 60 deg/s, 300 deg/s^2
  for (int n = 0; n < 200; ++n) {
    core::Joints start{core::Bam32(static_cast<uint32_t>(rng())), core::Bam32(static_cast<uint32_t>(rng())),
                       core::Bam32(static_cast<uint32_t>(rng()))};
    core::Joints goal = start;
    for (auto& g : goal) g = g + core::Bam32::from_signed(d(rng) >> (n % 20));
    core::Profile p;
    ASSERT_TRUE(core::plan_profile(p, start, goal, v, a));
    const int64_t dt = 1000;
    double prev_v = 0;
    core::Joints prev = start;
    for (int64_t t = 0; t <= p.t_total_us + dt; t += dt) {
      const core::Joints s = core::sample_profile(p, t);
      for (unsigned i = 0; i < 3; ++i) {
        const int32_t step = core::bam_diff(s[i], prev[i]);
        // monotone: never against the direction of travel
        ASSERT_GE(int64_t{step} * p.delta_bam[i], 0) << "joint " << i << " t " << t;
      }
      const double dist = static_cast<double>(core::profile_distance(p, t));
      const double vel = (dist - static_cast<double>(core::profile_distance(p, t - dt))) / (dt * 1e-6);
      ASSERT_LE(vel, v * 1.0001 + 1e3) << "t " << t;
      ASSERT_LE(std::abs(vel - prev_v) / (dt * 1e-6), a * 1.02 + 2e6) << "t " << t;
      prev_v = vel;
      prev = s;
    }
    EXPECT_EQ(core::sample_profile(p, p.t_total_us), goal);  // all three, exactly, at T
    EXPECT_EQ(core::sample_profile(p, p.t_total_us - 1 - p.t_total_us / 3)[0] == goal[0] &&
                  p.delta_bam[0] != 0,
              false);
  }
}

TEST(Profile, DurationMatchesTrapezoidFormula) {
  // 30 deg at 60 deg/s, 300 deg/s^2: ramps of 0.2 s covering 6 deg each, cruise 18 deg in 0.3 s.
  core::Joints start{}, goal{core::Bam32(357913941u), core::Bam32(0), core::Bam32::from_signed(-178956971)};
  core::Profile p;
  ASSERT_TRUE(core::plan_profile(p, start, goal, 715827883, 3579139413));
  EXPECT_NEAR(static_cast<double>(p.t_total_us), 700000.0, 2.0);
  EXPECT_NEAR(static_cast<double>(p.t_accel_us), 200000.0, 1.0);
  // Halfway in time is halfway in distance (symmetric profile), for every joint.
  const core::Joints mid = core::sample_profile(p, p.t_total_us / 2);
  EXPECT_NEAR(mid[0].raw(), 357913941.0 / 2, 3000);
  EXPECT_NEAR(mid[2].signed_raw(), -178956971.0 / 2, 3000);
}

TEST(Profile, TriangleAndZeroAndLimits) {
  core::Joints start{}, goal{core::Bam32(1000), core::Bam32(0), core::Bam32(0)};
  core::Profile p;
  ASSERT_TRUE(core::plan_profile(p, start, goal, 715827883, 3579139413));
  EXPECT_GT(p.t_total_us, 0);
  EXPECT_LE(p.speed, 715827883);
  EXPECT_EQ(core::sample_profile(p, p.t_total_us), goal);
  ASSERT_TRUE(core::plan_profile(p, start, start, 715827883, 3579139413));
  EXPECT_EQ(p.t_total_us, 0);
  EXPECT_EQ(core::sample_profile(p, 0), start);
  EXPECT_FALSE(core::plan_profile(p, start, goal, 0, 100));
  EXPECT_FALSE(core::plan_profile(p, start, goal, 100, core::kMaxJointAccel + 1));
  // 180 deg at 1 bam/s would take longer than the longest move: refused, not overflowed.
  const core::Joints far{core::Bam32(0x7FFFFFFFu), core::Bam32(0), core::Bam32(0)};
  EXPECT_FALSE(core::plan_profile(p, start, far, 1, 1));
  // Largest legal limits and travel.
  ASSERT_TRUE(core::plan_profile(p, start, far, core::kMaxJointSpeed, core::kMaxJointAccel));
  EXPECT_EQ(core::sample_profile(p, p.t_total_us), far);
  EXPECT_EQ(core::sample_profile(p, INT64_MAX), far);
  EXPECT_EQ(core::sample_profile(p, INT64_MIN), start);
}

}  // namespace

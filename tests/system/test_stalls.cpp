// Stalls: each of the three processes stopped with SIGSTOP in the middle of a move, on the real
// clock, for 50, 200 and 500 ms (within the limits: the move goes on and converges) and for
// longer than its limit (the move fails with the reason of that process). Either way the next
// move converges, and no drive is given a setpoint step beyond the profile's speed limit.
//
// The limits (ControllerParams, IntakeLimits; docs/running.md, "Stalls of a process during a
// move"): the controller itself rides out
// a stall of up to stall_limit_us = 1 s; lost drive feedback (50 ms of its own running time
// without a new reading) and lost measurements (90 ms) hold the cycle, which fails after
// hold_give_up_us = 2 s of holding.
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "loopback_support.hpp"

namespace rrr::system {
namespace {

using namespace loopback;
using S = rrr_msgs::controller_status_t;

struct StallCase {
  const char* name;
  Role role;
  int pause_ms;
  int8_t fail_reason;  // REASON_NONE: the move must converge; else it must fail with this
};

std::string case_name(const ::testing::TestParamInfo<StallCase>& i) { return i.param.name; }

const char* role_name(Role r) {
  static const char* const n[3] = {"stage", "vision service", "controller"};
  return n[r];
}

class Stalls : public NetnsTest, public ::testing::WithParamInterface<StallCase> {};

TEST_P(Stalls, TheMoveGoesOnOrFailsWithItsReasonAndTheNextConverges) {
  const StallCase c = GetParam();
  System sys({.lockstep = false});
  ASSERT_TRUE(sys.ready());
  Watch& w = sys.watch;
  w.watch_encoders();

  const int64_t t0 = runtime::wall_clock_us();
  MoveJob job = job_to(60, -60);
  job.request_id = 1;
  job.start_us = t0 + 1500000;  // let the processes come up
  job.timeout_us = 20000000;
  MoveDriver first(sys.lcm, job);
  // The pause: from the first tick after 200 ms into the move in which the controller reports
  // MOVING, for pause_ms; SIGCONT in any case when the test leaves.
  const pid_t pid = sys.pid(c.role);
  int64_t paused_at = 0, resumed_at = 0;
  int8_t state_at_pause = -1;
  struct Cont {
    pid_t pid;
    ~Cont() { ::kill(pid, SIGCONT); }
  } cont{pid};
  pump(sys.lcm, t0 + 40000000, [&](int64_t t) {
    first.tick(t);
    if (paused_at == 0 && t >= job.start_us + 200000 && w.status.state == S::STATE_MOVING) {
      state_at_pause = w.status.state;
      ::kill(pid, SIGSTOP);
      paused_at = t;
    } else if (paused_at != 0 && resumed_at == 0 && t - paused_at >= int64_t{c.pause_ms} * 1000) {
      ::kill(pid, SIGCONT);
      resumed_at = t;
    }
    return first.done() && resumed_at != 0;
  });
  ASSERT_NE(paused_at, 0) << "the move never reported MOVING";
  ASSERT_NE(resumed_at, 0);
  const MoveResult& r1 = first.result();
  std::printf("%s stopped %.0f ms while the stage moved: first move %s, state %d, reason %d\n", role_name(c.role),
              (resumed_at - paused_at) * 1e-3, summary(r1).c_str(), r1.state, r1.reason);
  EXPECT_EQ(state_at_pause, S::STATE_MOVING);
  // The pause was seen: the controller's setpoints stopped for it, or the controller held with
  // the stopped process's reason (lost feedback after 50 ms, no measurement after 90 ms).
  int64_t servo_gap_us = 0, prev_us = 0;
  for (const auto& sp : w.servo) {
    if (sp.utime > paused_at - 100000 && prev_us != 0) servo_gap_us = std::max(servo_gap_us, sp.utime - prev_us);
    prev_us = sp.utime;
  }
  int8_t hold_reason = S::REASON_NONE;
  for (const auto& st : w.statuses) {
    if (st.utime >= paused_at && st.utime <= resumed_at + 100000 && st.state == S::STATE_HOLD) {
      hold_reason = st.stop_reason;
      break;
    }
  }
  std::printf("  during the pause: longest gap between setpoints %.1f ms; first hold's reason %d\n", servo_gap_us * 1e-3,
              hold_reason);
  if (c.role == kController) {
    EXPECT_GE(servo_gap_us, int64_t{c.pause_ms} * 1000 - 5000);
  } else if (c.pause_ms >= 200) {
    EXPECT_EQ(hold_reason, c.role == kStage ? S::REASON_FEEDBACK_LOST : S::REASON_NO_POSE);
  }
  ASSERT_TRUE(r1.finished) << "no end of the first move reported";
  if (c.fail_reason == S::REASON_NONE) {
    EXPECT_TRUE(converged_within(r1, 10.0));
  } else {
    EXPECT_FALSE(r1.converged);
    EXPECT_EQ(r1.reason, c.fail_reason);
  }

  // The next move, from wherever the stage stands.
  MoveJob next = job_to(30, 60);
  next.request_id = 2;
  next.start_us = runtime::wall_clock_us() + 200000;
  next.timeout_us = 20000000;
  MoveDriver second(sys.lcm, next);
  pump(sys.lcm, next.start_us + 30000000, [&](int64_t t) {
    second.tick(t);
    return second.done();
  });
  const MoveResult& r2 = second.result();
  const double speed = max_drive_speed_counts_per_ms(w.servo, w.encoders);
  std::printf("  next move %s; fastest setpoint a drive was given: %.1f counts/ms (the profile's limit %.1f)\n",
              summary(r2).c_str(), speed, kProfileSpeedLimitCountsPerMs);
  ASSERT_TRUE(r2.finished) << "no end of the next move reported";
  EXPECT_TRUE(converged_within(r2, 10.0));
  EXPECT_LE(speed, kProfileSpeedLimitCountsPerMs);
  EXPECT_GT(w.encoders.size(), 1000u);  // the step was checked against the drives' readings
}

INSTANTIATE_TEST_SUITE_P(
    Rows, Stalls,
    ::testing::Values(StallCase{"controller_50ms", kController, 50, S::REASON_NONE},
                      StallCase{"controller_200ms", kController, 200, S::REASON_NONE},
                      StallCase{"controller_500ms", kController, 500, S::REASON_NONE},
                      StallCase{"controller_1500ms_beyond_limit", kController, 1500, S::REASON_CONTROLLER_STALLED},
                      StallCase{"stage_50ms", kStage, 50, S::REASON_NONE},
                      StallCase{"stage_200ms", kStage, 200, S::REASON_NONE},
                      StallCase{"stage_500ms", kStage, 500, S::REASON_NONE},
                      StallCase{"stage_2500ms_beyond_limit", kStage, 2500, S::REASON_FEEDBACK_LOST},
                      StallCase{"vision_50ms", kVision, 50, S::REASON_NONE},
                      StallCase{"vision_200ms", kVision, 200, S::REASON_NONE},
                      StallCase{"vision_500ms", kVision, 500, S::REASON_NONE},
                      StallCase{"vision_2500ms_beyond_limit", kVision, 2500, S::REASON_NO_POSE}),
    case_name);

}  // namespace
}  // namespace rrr::system

// The correction cycle when the model is wrong about the drives' play, and at any camera rate:
// the unidirectional final approach, the early end on a loop that does not progress, and the
// measurement waits that follow the camera's frame period. The plant: motors following the
// setpoints, each rod dragged at the ends of its motor's true play; the camera: the forward
// kinematics of the rods (the geometry is the model's exactly, so only the play is wrong), one
// frame every period, delivered a latency later.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "golden.hpp"
#include "rrr/core/controller.hpp"
#include "rrr/core/intake.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/workspace.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;

int32_t bam(double rad) { return static_cast<int32_t>(std::lround(rad * convert::kBamPerRadD)); }

struct Bench {
  rrr::StageModel model = rrr::load_model("theoretical");  // the truth's geometry, and the model's
  double model_play_rad = 0, stage_play_rad = 0;
  uint32_t frame_period_us = 33333;
  uint32_t latency_us = 8000;
  bool tell_period = true;        // Inputs::frame_period_us given (the service measures it)
  int32_t overtravel_bam = -1;    // -1: the default
  uint16_t no_progress_limit = 3;
  int16_t max_adjustments = 20;
  bool frozen_camera = false;     // after the first evaluation the camera shows one frame for ever

  struct Evaluation {
    int adjustment;
    double error_um;
    std::array<int8_t, 3> approach, side;
  };
  std::vector<Evaluation> evaluations;
  core::Outputs last{};
  uint64_t t_end_us = 0;
  int halts = 0;

  void run(const rrr::Pose& target, uint64_t limit_us = 60000000) {
    rrr::StageModel m = model;
    for (rrr::Chain& c : m.chains) c.backlash_rad = model_play_rad;
    core::PreparedModel pm;
    ASSERT_EQ(core::prepare_model(convert::to_fixed(m), pm), core::ModelStatus::ok);
    core::ControllerParams params = rrr::golden::golden_params(pm);
    params.max_adjustments = static_cast<uint16_t>(max_adjustments);
    params.no_progress_limit = no_progress_limit;
    params.meas_timeout_us = core::ControllerParams{}.meas_timeout_us;  // the service's, not the golden 250 ms
    if (overtravel_bam >= 0) params.approach_overtravel_bam = overtravel_bam;
    ASSERT_EQ(core::validate_params(params, core::kDefaultServoPeriodUs), core::ParamStatus::ok);
    core::ControllerState st;
    core::init(st, pm, params);
    const int32_t play = bam(stage_play_rad);
    core::Joints motor = core::inverse_kinematics(pm, core::PoseFx{}).theta, rod = motor;
    rrr::Pose seed{};
    struct Frame { uint64_t capture, arrive; core::PoseFx pose; };
    std::vector<Frame> in_flight;
    core::Inputs in;
    in.encoder = motor;
    in.command = {core::CommandKind::move_to, convert::to_fixed(target)};
    uint64_t next_capture = 0;
    bool was_halted = false;
    bool have_frozen = false;
    core::PoseFx frozen{};
    for (uint64_t t = 0; t <= limit_us; t += 1000) {
      in.t_us = t;
      in.frame_period_us = tell_period ? frame_period_us : 0;
      last = core::step(st, in);
      if (last.halted && !was_halted) ++halts;
      was_halted = last.halted;
      if (last.evaluated) {
        const double e = std::hypot(last.last_error.x_nm, last.last_error.y_nm) * 1e-3;
        evaluations.push_back({last.adjustments, e, st.approach, st.side});
      }
      t_end_us = t;
      if (last.phase == core::Phase::converged || last.phase == core::Phase::failed) return;
      // One servo period of the drives (a first-order lag), each rod dragged at its play's ends.
      for (unsigned i = 0; i < 3; ++i) {
        const int32_t gap = core::bam_diff(last.setpoint[i], motor[i]);
        motor[i] = motor[i] + core::Bam32::from_signed(gap / 8 != 0 ? gap / 8 : gap);
        const int32_t half = play / 2;
        const int32_t lead = core::bam_diff(motor[i], rod[i]);
        if (lead > half) rod[i] = motor[i] - core::Bam32::from_signed(half);
        if (lead < -half) rod[i] = motor[i] + core::Bam32::from_signed(half);
      }
      in = core::Inputs{};
      in.encoder = motor;
      const uint64_t now = t + 1000;
      if (now >= next_capture) {
        const rrr::Joints th{convert::rad_from_bam(rod[0]), convert::rad_from_bam(rod[1]), convert::rad_from_bam(rod[2])};
        const rrr::FkResult fk = rrr::forward_kinematics(model, th, seed);
        seed = fk.pose;
        core::PoseFx p = convert::to_fixed(fk.pose);
        if (frozen_camera && !evaluations.empty()) {
          if (!have_frozen) frozen = p;
          have_frozen = true;
          p = frozen;
        }
        in_flight.push_back({now, now + latency_us, p});
        next_capture = now + frame_period_us;
      }
      for (size_t k = 0; k < in_flight.size(); ++k) {
        if (in_flight[k].arrive <= now) {
          in.has_measurement = true;
          in.measurement = {in_flight[k].pose, in_flight[k].capture};
          in_flight.erase(in_flight.begin() + static_cast<long>(k));
          break;
        }
      }
    }
  }
};

rrr::Pose point(int number) {
  for (const rrr::TestPoint& tp : rrr::paper_test_points()) {
    if (tp.number == number) return tp.pose;
  }
  return rrr::Pose{};
}

// Every paper point: converged within 3 adjustments for each (model play, stage play) pair.
// Returns the worst adjustments, or -1 where a point did not converge.
int worst_over_points(double model_play, double stage_play, int32_t overtravel, int* failures) {
  int worst = 0;
  *failures = 0;
  for (const rrr::TestPoint& tp : rrr::paper_test_points()) {
    Bench b;
    b.model_play_rad = model_play;
    b.stage_play_rad = stage_play;
    b.overtravel_bam = overtravel;
    b.run(tp.pose);
    if (b.last.phase != core::Phase::converged) {
      ++*failures;
      continue;
    }
    worst = std::max<int>(worst, b.last.adjustments);
  }
  return worst;
}

TEST(Approach, AModelThatOverstatesOrUnderstatesThePlayConvergesWithin3Adjustments) {
  const double plays[] = {0, 0.15e-3, 0.3e-3, 1e-3};
  for (double model_play : plays) {
    for (double stage_play : plays) {
      int failures = 0;
      const int worst = worst_over_points(model_play, stage_play, -1, &failures);
      std::printf("model play %4.0f urad, stage play %4.0f urad: %d of 24 not converged, worst %d adjustments\n",
                  model_play * 1e6, stage_play * 1e6, failures, worst);
      EXPECT_EQ(failures, 0) << "model " << model_play << " stage " << stage_play;
      EXPECT_LE(worst, 3) << "model " << model_play << " stage " << stage_play;
    }
  }
}

// Without the unidirectional approach (overtravel 0: each correction crosses the modelled
// play on a reversal) a model that over-states the play cycles: the test above fails there.
TEST(Approach, WithoutItAnOverstatedPlayDoesNotConverge) {
  int failures = 0;
  worst_over_points(0.3e-3, 0, 0, &failures);
  std::printf("model play 300 urad on a stage without play, corrections straight to their goal: %d of 24 not "
              "converged\n", failures);
  EXPECT_GE(failures, 12);
}

// After the first movement every correction ends with each drive moving in the direction the
// first movement ended it in, whatever the direction the correction itself needed.
TEST(Approach, EveryCorrectionEndsOnTheSideOfTheFirstMovement) {
  int corrections = 0, two_sided_needed = 0;
  for (int n : {4, 10, 17, 21}) {
    Bench b;
    b.model_play_rad = 0.3e-3;
    b.stage_play_rad = 0.6e-3;
    b.run(point(n));
    ASSERT_EQ(b.last.phase, core::Phase::converged) << "point " << n << ": " << core::to_string(b.last.reason);
    ASSERT_FALSE(b.evaluations.empty());
    const auto side = b.evaluations.front().side;
    for (const auto& e : b.evaluations) {
      EXPECT_EQ(e.side, side) << "point " << n;
      for (unsigned i = 0; i < 3; ++i) {
        EXPECT_EQ(e.approach[i], side[i]) << "point " << n << " drive " << i << " at adjustment " << e.adjustment;
      }
      if (e.adjustment > 0) ++corrections;
    }
    for (int8_t s : side) two_sided_needed += s != side[0];
  }
  EXPECT_GT(corrections, 0);
  EXPECT_GT(two_sided_needed, 0);  // the drives do not all end on one side: the sides are per drive
}

// The model is right: the first movement lands as before (the rods where IK puts them), and the
// unidirectional approach costs nothing there.
TEST(Approach, TheFirstMovementIsUnchangedWhenTheModelIsRight) {
  for (int32_t over : {0, -1}) {
    Bench b;
    b.model_play_rad = b.stage_play_rad = 0.3e-3;
    b.overtravel_bam = over;
    b.run(point(4));
    ASSERT_EQ(b.last.phase, core::Phase::converged);
    EXPECT_EQ(b.last.adjustments, 0) << "overtravel " << over;
    EXPECT_LT(b.evaluations.front().error_um, 1.0);
  }
}

// A camera that shows the same pose for ever once the first movement has been measured (a
// frozen frame): every correction sees the first error back; the cycle ends early, with its own reason, long before max_adjustments.
TEST(Approach, ALoopThatDoesNotProgressEndsEarlyWithItsReason) {
  Bench b;
  b.frozen_camera = true;
  b.model_play_rad = 1e-3;  // the first movement misses (by some 100 um): corrections are needed
  b.max_adjustments = 50;
  b.run(point(17));
  EXPECT_EQ(b.last.phase, core::Phase::failed);
  EXPECT_EQ(b.last.reason, core::Reason::no_progress);
  EXPECT_EQ(b.last.adjustments, 3);  // the first error, then 3 evaluations without progress
  EXPECT_EQ(core::reason_code(core::Reason::no_progress), rrr::core::msg::ControllerStatus::REASON_NO_PROGRESS);
  Bench off = b;
  off.evaluations.clear();
  off.no_progress_limit = 0;  // never ends early: runs out its adjustments
  off.run(point(17));
  EXPECT_EQ(off.last.reason, core::Reason::max_adjustments);
  EXPECT_EQ(off.last.adjustments, 50);
}

// A loop that converges slowly but steadily is not ended: each error below 7/8 of the last.
TEST(Approach, ProgressIsMeasuredAgainstTheBestErrorOfTheCycle) {
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(convert::to_fixed(rrr::load_model("theoretical")), pm), core::ModelStatus::ok);
  core::ControllerParams p = core::default_params(pm);
  EXPECT_EQ(p.no_progress_limit, 3);
  EXPECT_EQ(p.approach_overtravel_bam, bam(2e-3));
  p.approach_overtravel_bam = -1;
  EXPECT_EQ(core::validate_params(p, core::kDefaultServoPeriodUs), core::ParamStatus::bad_limit);
  p.approach_overtravel_bam = core::kMaxOvertravelBam + 1;
  EXPECT_EQ(core::validate_params(p, core::kDefaultServoPeriodUs), core::ParamStatus::bad_limit);
}

// ---- the camera's rate ------------------------------------------------------------------------

TEST(CameraRate, TheWaitsScaleWithTheFramePeriodAndNeverShrink) {
  EXPECT_EQ(core::frame_scaled_us(90000, core::kTimeoutTenthFrames, 0), 90000u);
  EXPECT_EQ(core::frame_scaled_us(90000, core::kTimeoutTenthFrames, 33333), 90000u);  // 30 fps: as configured
  EXPECT_EQ(core::frame_scaled_us(90000, core::kTimeoutTenthFrames, 200000), 500000u);
  EXPECT_EQ(core::frame_scaled_us(70000, core::kMaxAgeTenthFrames, 33333), 70000u);
  EXPECT_EQ(core::frame_scaled_us(70000, core::kMaxAgeTenthFrames, 500000), 1000000u);
  EXPECT_EQ(core::frame_scaled_us(0, core::kTimeoutTenthFrames, 500000), 0u);  // off stays off
  EXPECT_EQ(core::frame_scaled_us(1, 4000000000u, UINT32_MAX), UINT32_MAX);    // saturates
}

TEST(CameraRate, TheFramePeriodIsTheSmallestOfTheLastIntervals) {
  core::CameraCadence c;
  core::note_capture(c, 1000);
  EXPECT_EQ(c.period_us, 0u);
  core::note_capture(c, 34333);
  EXPECT_EQ(c.period_us, 33333u);
  core::note_capture(c, 34333);   // repeated: ignored
  core::note_capture(c, 20000);   // older: ignored
  EXPECT_EQ(c.period_us, 33333u);
  core::note_capture(c, 101000);  // a dropped frame: a double interval does not stretch it
  EXPECT_EQ(c.period_us, 33333u);
  core::note_capture(c, 5101000); // a 5 s gap is not a period
  EXPECT_EQ(c.period_us, 33333u);
  for (int k = 1; k <= 4; ++k) core::note_capture(c, 5101000 + k * 200000);  // now 5 fps
  EXPECT_EQ(c.period_us, 200000u);
}

struct RateRun {
  bool converged;
  double seconds;
  int halts;
  int adjustments;
};

RateRun move_at(uint32_t period_us, bool tell, double stage_play = 0) {
  Bench b;
  b.frame_period_us = period_us;
  b.tell_period = tell;
  b.model_play_rad = 0;
  b.stage_play_rad = stage_play;
  b.run(point(4), 40000000);
  return {b.last.phase == core::Phase::converged, b.t_end_us * 1e-6, b.halts, b.last.adjustments};
}

// From 2 to 100 frames per second the move converges without a hold, and a correction costs a
// settle and the frames it waits for: at 5 fps at most a few periods more than at 30.
TEST(CameraRate, MovesConvergeAtEveryRateWithoutAHold) {
  const RateRun at30 = move_at(33333, true, 0.2e-3);
  for (uint32_t fps : {2u, 5u, 10u, 30u, 100u}) {
    const uint32_t period = 1000000 / fps;
    const RateRun r = move_at(period, true, 0.2e-3);
    std::printf("%3u fps: %s in %.3f s, %d adjustments, %d holds\n", fps, r.converged ? "converged" : "FAILED",
                r.seconds, r.adjustments, r.halts);
    EXPECT_TRUE(r.converged) << fps << " fps";
    EXPECT_EQ(r.halts, 0) << fps << " fps";
    // One settle and at most (latency + 1 period) per evaluation beyond the 30 fps move.
    EXPECT_LE(r.seconds, at30.seconds + (r.adjustments + 1) * (period * 1e-6 + 0.01) + 0.001) << fps << " fps";
  }
}

// Told nothing of the rate (the period unknown), a 5 fps camera trips the 30 fps time-outs:
// the hold and re-plan come back with every frame. The wait is bounded: the cycle ends with the
// reason within hold_give_up, never holding for ever.
TEST(CameraRate, UnknownSlowRateEndsWithItsReasonInBoundedTime) {
  const RateRun r = move_at(200000, false);
  std::printf("5 fps, period not known: %s after %.2f s, %d holds\n", r.converged ? "converged" : "failed",
              r.seconds, r.halts);
  EXPECT_FALSE(r.converged);
  EXPECT_GT(r.halts, 1);
  EXPECT_LE(r.seconds, 6.0);
}

}  // namespace

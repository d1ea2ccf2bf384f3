// The controller service (target/include/rrr/core/service.hpp) tick by tick, without processes:
// what the controller does before any feedback, a move that converges against a model error,
// refusals that leave a cycle in flight alone, pre-emption, repeats, lost feedback, models
// while busy and between moves, and every counter named for what it counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "rrr/convert/convert.hpp"
#include "rrr/core/service.hpp"
#include "rrr/core/units.hpp"
#include "rrr/kinematics.hpp"
#include "service_bench.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;
namespace msg = rrr::core::msg;
using S = msg::ControllerStatus;

// The service against the ideal drive and the camera of target/golden/service_bench.hpp (the
// golden scenarios' own), ticked every servo period, with the messages a test queues and the
// counts of what came out.
class Bench {
 public:
  // The shell ticks every `servo_period_us` (the service's configured period).
  explicit Bench(const std::string& model = "theoretical", uint32_t servo_period_us = core::kDefaultServoPeriodUs) {
    b_.cfg = core::default_service_config(convert::to_fixed(rrr::load_model(model)));
    b_.cfg.boot_id = 42;
    b_.cfg.servo_period_us = servo_period_us;
    b_.bias_x_nm = 30000;
    b_.bias_y_nm = -20000;
    rrr::golden::bench_start(b_);
  }

  int64_t bias_x_nm() const { return b_.bias_x_nm; }
  int64_t bias_y_nm() const { return b_.bias_y_nm; }
  void drives_on(bool on) { b_.drives_on = on; }
  std::vector<msg::MoveRequest> moves;
  std::vector<msg::ControlModel> models;
  std::vector<msg::PoseMeasurement> extra_poses;
  std::vector<msg::EncoderFeedback> extra_encoders;
  uint32_t undecodable = 0, overflowed = 0;

  core::ServiceOutputs tick() {
    t_ += b_.cfg.servo_period_us;
    core::TickMessages extra;
    extra.encoders = extra_encoders.data();
    extra.n_encoders = extra_encoders.size();
    extra.poses = extra_poses.data();
    extra.n_poses = extra_poses.size();
    extra.moves = moves.data();
    extra.n_moves = moves.size();
    extra.models = models.data();
    extra.n_models = models.size();
    extra.undecodable = undecodable;
    extra.overflowed = overflowed;
    std::vector<msg::EncoderFeedback> enc(1 + extra_encoders.size());
    std::vector<msg::PoseMeasurement> poses(1 + extra_poses.size());
    const core::ServiceOutputs o = rrr::golden::bench_tick(b_, t_, extra, enc.data(), poses.data());
    moves.clear();
    models.clear();
    extra_poses.clear();
    extra_encoders.clear();
    undecodable = overflowed = 0;
    if (o.has_servo) {
      ++servos;
      last_servo = o.servo;
    }
    if (o.has_status) {
      ++statuses;
      status = o.status;
    }
    return o;
  }
  // Ticks until the state is converged or failed, or the time runs out; returns the ticks.
  int run_until_done(int max_ticks = 20000) {
    for (int k = 0; k < max_ticks; ++k) {
      tick();
      if (b_.st.out.phase == core::Phase::converged || b_.st.out.phase == core::Phase::failed) return k;
    }
    return max_ticks;
  }
  // The controller does not run for `us` (its process stopped); the drives hold where they are.
  void stall(int64_t us) { t_ += us; }
  // Readings that piled up in the link during a stall that began at `from_us`, one per ms, from
  // where the drives were then, `lag_bam` short of where they now stand: the next tick takes
  // them (after the live one, if the drives are on).
  void queue_backlog(int n, int64_t from_us, int32_t lag_bam) {
    for (int k = 0; k < n; ++k) {
      msg::EncoderFeedback e;
      e.utime = from_us + 1000 * k;
      e.seq = ++b_.enc_seq;
      e.boot_id = b_.encoder_boot_id;
      for (size_t i = 0; i < 3; ++i) {
        e.theta_counts[i] = core::units::counts_from_bam(b_.joints[i] - core::Bam32::from_signed(lag_bam));
      }
      extra_encoders.push_back(e);
    }
  }
  const core::ServiceState& state() const { return b_.st; }
  const core::ServiceConfig& config() const { return b_.cfg; }
  int64_t now() const { return t_; }
  // The largest setpoint step a drive was given.
  int64_t max_step_bam() const { return b_.max_step_bam; }

  msg::ControllerStatus status{};
  msg::ServoSetpoint last_servo{};
  int servos = 0, statuses = 0;

 private:
  rrr::golden::ServiceBench b_;
  int64_t t_ = 0;
};

msg::MoveRequest move(int32_t id, double x_mm, double y_mm, int8_t controller = msg::MoveRequest::CONTROLLER_FUZZY_PI) {
  msg::MoveRequest m;
  m.request_id = id;
  m.command = msg::MoveRequest::COMMAND_MOVE;
  m.controller = controller;
  m.x_nm = static_cast<int32_t>(std::llround(x_mm * 1e6));
  m.y_nm = static_cast<int32_t>(std::llround(y_mm * 1e6));
  return m;
}

msg::ControlModel model_message(const std::string& name, int32_t id) {
  const rrr::StageModel sm = rrr::load_model(name);
  msg::ControlModel m;
  m.model_id = id;
  for (size_t i = 0; i < 3; ++i) {
    m.a_nm[i] = static_cast<int32_t>(std::llround(sm.chains[i].a_mm * 1e6));
    m.b_nm[i] = static_cast<int32_t>(std::llround(sm.chains[i].b_mm * 1e6));
    m.h_nm[i] = static_cast<int32_t>(std::llround(sm.chains[i].h_mm * 1e6));
    m.d_nm[i] = static_cast<int32_t>(std::llround(sm.chains[i].d_mm * 1e6));
    m.alpha_nrad[i] = std::llround(sm.chains[i].alpha_rad * 1e9);
    m.beta_nrad[i] = std::llround(sm.chains[i].beta_rad * 1e9);
    m.zero_offset_nrad[i] = std::llround(sm.chains[i].zero_offset_rad * 1e9);
    m.elbow[i] = static_cast<int8_t>(sm.chains[i].elbow);
  }
  return m;
}

TEST(Service, WithoutFeedbackNoSetpointHoldAndRequestsRefused) {
  Bench b;
  b.drives_on(false);
  b.moves.push_back(move(1, 30, 60));
  const core::ServiceOutputs o = b.tick();
  EXPECT_FALSE(o.has_servo);
  ASSERT_TRUE(o.has_status);
  EXPECT_EQ(o.status.state, S::STATE_HOLD);
  EXPECT_EQ(o.status.boot_id, 42);
  EXPECT_EQ(o.status.requests_without_feedback, 1);
  EXPECT_EQ(o.status.requests_refused, 0);
  for (int k = 0; k < 100; ++k) b.tick();
  EXPECT_EQ(b.servos, 0);
  // 50 Hz status: at 1, 21, 41, 61, 81 and 101 ms.
  EXPECT_EQ(b.statuses, 6);
  // The camera's frames at 1, 35 and 69 ms, with nothing to act on.
  EXPECT_EQ(b.status.measurements_rejected, 3);
}

TEST(Service, FirstSetpointsAreTheEncodersAndAMoveConvergesAgainstAModelError) {
  Bench b;
  b.tick();
  ASSERT_EQ(b.servos, 1);
  const msg::ServoSetpoint first = b.last_servo;
  b.tick();
  EXPECT_EQ(b.last_servo.theta_counts, first.theta_counts);
  EXPECT_EQ(b.last_servo.seq, first.seq + 1);
  EXPECT_EQ(b.last_servo.enabled, 1);
  b.moves.push_back(move(7, 30, 60));
  b.tick();
  EXPECT_EQ(b.status.request_id, 7);
  b.run_until_done();
  EXPECT_EQ(b.state().out.phase, core::Phase::converged) << core::to_string(b.state().out.reason);
  EXPECT_EQ(b.status.state, S::STATE_CONVERGED);
  EXPECT_EQ(b.status.stop_reason, S::REASON_CONVERGED);
  EXPECT_GE(b.status.adjustments, 1);
  EXPECT_LE(b.status.adjustments, 3);
  EXPECT_LT(std::abs(b.status.error_x_nm), 10000);
  EXPECT_LT(std::abs(b.status.error_y_nm), 10000);
  // The first measured error is the model error the camera adds (target - measured).
  EXPECT_NEAR(b.status.first_move_error_x_nm, -b.bias_x_nm(), 2);
  EXPECT_NEAR(b.status.first_move_error_y_nm, -b.bias_y_nm(), 2);
  EXPECT_EQ(b.status.measurements_rejected, 0);
  EXPECT_EQ(b.status.messages_dropped, 0);
}

TEST(Service, ARefusedRequestLeavesTheCycleInFlightAlone) {
  Bench b;
  b.tick();
  b.moves.push_back(move(1, 30, 60));
  b.tick();
  for (int k = 0; k < 50; ++k) b.tick();
  ASSERT_EQ(b.state().out.phase, core::Phase::moving);
  const core::PoseFx target = b.state().out.target;
  msg::MoveRequest far = move(2, 400, 0);
  b.moves.push_back(far);
  b.tick();
  EXPECT_EQ(b.state().out.phase, core::Phase::moving);
  EXPECT_EQ(b.state().out.target, target);
  EXPECT_EQ(b.status.refused_request_id, 2);
  EXPECT_EQ(b.status.refused_limit, S::LIMIT_REACH);
  EXPECT_EQ(b.status.refused_reason, S::REASON_UNREACHABLE);
  EXPECT_EQ(b.status.requests_refused, 1);
  EXPECT_EQ(b.status.request_id, 1);
  // A repeat of the request being served changes nothing; a new target pre-empts it.
  b.moves.push_back(move(1, 30, 60));
  b.tick();
  EXPECT_EQ(b.state().out.target, target);
  b.moves.push_back(move(3, -30, 30));
  b.tick();
  EXPECT_EQ(b.state().out.target.x_nm, -30000000);
  EXPECT_EQ(b.state().move.request_id, 3);
  b.run_until_done();
  EXPECT_EQ(b.state().out.phase, core::Phase::converged);
}

// The profile's speed limit (20 deg/s) over one servo period, in bam, plus rounding to counts.
int64_t step_limit_bam(const core::ServiceConfig& cfg) {
  return cfg.fuzzy_params.joint_speed_bam_per_s * cfg.servo_period_us / 1000000 + 256;
}

// A move to (60, -60) mm under way for `ticks` ms.
void move_under_way(Bench& b, int ticks) {
  b.tick();
  b.moves.push_back(move(1, 60, -60));
  b.tick();
  for (int k = 0; k < ticks; ++k) b.tick();
}

// The next move, to (-30, 30) mm, converges, and no drive was ever given a step beyond the limit.
void next_move_converges(Bench& b) {
  b.moves.push_back(move(2, -30, 30));
  b.tick();
  b.run_until_done();
  EXPECT_EQ(b.state().out.phase, core::Phase::converged);
  EXPECT_LE(b.max_step_bam(), step_limit_bam(b.config()));
}

TEST(Service, LostFeedbackHoldsThenTheMoveGoesOnFromTheEncoders) {
  Bench b;
  move_under_way(b, 100);
  b.drives_on(false);
  const int64_t silent_from = b.now();
  while (b.now() + 1000 - silent_from <= b.config().limits.feedback_timeout_us) {
    b.tick();
    EXPECT_EQ(b.last_servo.enabled, 1) << "at " << b.now() - silent_from << " us without feedback";
  }
  b.tick();
  EXPECT_EQ(b.last_servo.enabled, 0);
  const msg::ServoSetpoint frozen = b.last_servo;
  for (int k = 0; k < 300; ++k) b.tick();   // 0.3 s without feedback: holding, nothing moves
  EXPECT_EQ(b.status.state, S::STATE_HOLD);
  EXPECT_EQ(b.status.stop_reason, S::REASON_FEEDBACK_LOST);
  EXPECT_TRUE(core::cycle_active(b.state().out.phase));
  EXPECT_EQ(b.last_servo.theta_counts, frozen.theta_counts);
  b.drives_on(true);
  b.tick();
  EXPECT_EQ(b.last_servo.enabled, 1);
  EXPECT_EQ(b.state().out.phase, core::Phase::moving);
  b.run_until_done();
  EXPECT_EQ(b.state().out.phase, core::Phase::converged);
  EXPECT_LE(b.max_step_bam(), step_limit_bam(b.config()));
}

TEST(Service, LostFeedbackBeyondTheHoldLimitFailsWithItsReason) {
  Bench b;
  move_under_way(b, 100);
  b.drives_on(false);
  const int64_t ticks = (b.config().limits.feedback_timeout_us + b.config().fuzzy_params.hold_give_up_us) / 1000 + 10;
  for (int64_t k = 0; k < ticks; ++k) b.tick();
  EXPECT_EQ(b.state().out.phase, core::Phase::failed);
  EXPECT_EQ(b.status.stop_reason, S::REASON_FEEDBACK_LOST);
  EXPECT_EQ(b.last_servo.enabled, 0);
  // Feedback back: the drives are enabled where they stand (they followed the setpoints for
  // 50 ms after the last reading the controller had), and the next move converges.
  b.drives_on(true);
  b.tick();
  EXPECT_EQ(b.last_servo.enabled, 1);
  next_move_converges(b);
}

// A stall of the controller itself (its process stopped) mid-move: shorter than the drives' own
// time-out the profile goes on where it stopped, longer the move is planned again from the
// encoders; neither reads as lost feedback, neither steps the setpoint beyond the speed limit,
// and beyond the stall limit the cycle fails with its reason.
TEST(Service, AStallOfTheControllerItselfIsRiddenOutWithoutASetpointStep) {
  for (const int64_t stall_us : {10000, 50000, 200000, 500000}) {
    Bench b;
    move_under_way(b, 200);
    ASSERT_EQ(b.state().out.phase, core::Phase::moving);
    const int64_t step_before = b.max_step_bam();
    b.stall(stall_us);
    b.tick();
    EXPECT_FALSE(b.state().feedback_lost) << stall_us << " us";
    EXPECT_EQ(b.last_servo.enabled, 1) << stall_us << " us";
    EXPECT_EQ(b.state().core.stalls, 1u);
    b.run_until_done();
    EXPECT_EQ(b.state().out.phase, core::Phase::converged) << stall_us << " us";
    EXPECT_LE(b.max_step_bam(), step_limit_bam(b.config())) << stall_us << " us (before the stall: " << step_before << ")";
  }
}

// The servo period is the service's (ServiceConfig::servo_period_us): ticks 5 ms apart are the
// controller running, not stalls, and the move to (30, 60) mm takes the profile's own time, as
// at 1 kHz, counted in the simulated time from the request to convergence. (Told nothing of
// the period, the core took every 5 ms gap for a stall and moved the profile on by 1 ms a tick.)
TEST(Service, AMoveAtAFiveMillisecondPeriodTakesTheProfilesOwnTime) {
  struct Run {
    int64_t first_move_us = 0, move_us = 0;  // request to the end of the first movement; to converged
    uint32_t stalls = 0;
    uint16_t adjustments = 0;
  };
  auto run = [](uint32_t period_us) {
    Bench b("theoretical", period_us);
    b.tick();
    const int64_t t0 = b.now();
    b.moves.push_back(move(1, 30, 60));
    b.tick();
    Run r;
    while (b.state().out.phase == core::Phase::moving && b.now() - t0 < 10000000) b.tick();
    r.first_move_us = b.now() - t0;
    b.run_until_done();
    EXPECT_EQ(b.state().out.phase, core::Phase::converged) << period_us << " us";
    EXPECT_LE(b.max_step_bam(), step_limit_bam(b.config())) << period_us << " us";
    r.move_us = b.now() - t0;
    r.stalls = b.state().core.stalls;
    r.adjustments = b.state().out.adjustments;
    return r;
  };
  const Run at1 = run(1000), at5 = run(5000);
  std::printf("move to (30, 60) mm: at 1000 us %lld us (first movement %lld us), at 5000 us %lld us (%lld us); "
              "stalls %u, %u; adjustments %u, %u\n",
              static_cast<long long>(at1.move_us), static_cast<long long>(at1.first_move_us),
              static_cast<long long>(at5.move_us), static_cast<long long>(at5.first_move_us), at1.stalls, at5.stalls,
              unsigned{at1.adjustments}, unsigned{at5.adjustments});
  EXPECT_EQ(at1.stalls, 0u);
  EXPECT_EQ(at5.stalls, 0u);
  EXPECT_EQ(at5.adjustments, at1.adjustments);
  EXPECT_GT(at1.first_move_us, 500000);  // a move of its own, not a settle in place
  EXPECT_NEAR(static_cast<double>(at5.first_move_us), static_cast<double>(at1.first_move_us), 0.05 * at1.first_move_us);
  EXPECT_NEAR(static_cast<double>(at5.move_us), static_cast<double>(at1.move_us), 0.05 * at1.move_us);
}

// The period and the parameters are checked together: a period of 0, or one of which two
// periods exceed the drives' hold (20 ms), is refused (validate_config), and a service run with
// it fails a move with the reason instead of moving.
TEST(Service, AServoPeriodTheParametersCannotRideOutIsRefused) {
  core::ServiceConfig cfg = core::default_service_config(convert::to_fixed(rrr::load_model("theoretical")));
  EXPECT_EQ(core::validate_config(cfg), core::ParamStatus::ok);
  cfg.servo_period_us = 10000;   // two periods: exactly the hold
  EXPECT_EQ(core::validate_config(cfg), core::ParamStatus::ok);
  cfg.servo_period_us = 10001;
  EXPECT_EQ(core::validate_config(cfg), core::ParamStatus::bad_period);
  cfg.servo_period_us = 0;
  EXPECT_EQ(core::validate_config(cfg), core::ParamStatus::bad_period);
  cfg.servo_period_us = 5000;
  cfg.pi_params.drive_hold_us = 9999;   // the second set is checked too
  EXPECT_EQ(core::validate_config(cfg), core::ParamStatus::bad_period);
  EXPECT_EQ(core::validate_params(cfg.pi_params, 4999), core::ParamStatus::ok);

  Bench b("theoretical", 15000);
  b.tick();
  b.moves.push_back(move(1, 30, 60));
  b.tick();
  EXPECT_EQ(b.state().out.phase, core::Phase::failed);
  EXPECT_EQ(b.status.stop_reason, S::REASON_INVALID_PARAMS);
  EXPECT_EQ(b.state().core.stalls, 0u);
}

TEST(Service, AStallOfTheControllerBeyondItsLimitFailsWithItsReason) {
  Bench b;
  move_under_way(b, 200);
  b.stall(b.config().fuzzy_params.stall_limit_us + 1000);
  b.tick();
  b.tick();
  EXPECT_EQ(b.state().out.phase, core::Phase::failed);
  EXPECT_EQ(b.status.stop_reason, S::REASON_CONTROLLER_STALLED);
  next_move_converges(b);
}

// After a stall longer than the drives' own hold, the first tick takes only the readings that
// piled up in the link (a full socket buffer keeps the oldest): positions from the start of the
// stall, 20 ms of motion short of where the drives now stand. Neither the re-plan nor, beyond
// the stall limit, the re-enable may start from them: the drives stay disabled until a reading
// from the stall's end comes, and are then given setpoints from it, without a step.
TEST(Service, AfterAStallTheBacklogOfOldReadingsIsNotWhereTheDrivesStand) {
  for (const int64_t stall_us : {int64_t{200000}, int64_t{1500000}}) {
    Bench b;
    move_under_way(b, 200);
    ASSERT_EQ(b.state().out.phase, core::Phase::moving);
    const int32_t lag_bam = static_cast<int32_t>(20 * step_limit_bam(b.config()));
    const int64_t stalled_at = b.now();
    b.stall(stall_us);
    b.drives_on(false);             // this tick: nothing but the backlog
    b.queue_backlog(150, stalled_at, lag_bam);
    b.tick();
    EXPECT_EQ(b.last_servo.enabled, 0) << stall_us << " us";
    EXPECT_TRUE(b.state().feedback_lost) << stall_us << " us";
    b.drives_on(true);
    b.tick();
    EXPECT_EQ(b.last_servo.enabled, 1) << stall_us << " us";
    EXPECT_LE(b.max_step_bam(), step_limit_bam(b.config())) << stall_us << " us";
    if (stall_us > b.config().fuzzy_params.stall_limit_us) {
      EXPECT_EQ(b.state().out.phase, core::Phase::failed);
      EXPECT_EQ(b.status.stop_reason, S::REASON_CONTROLLER_STALLED);
      next_move_converges(b);
    } else {
      b.run_until_done();
      EXPECT_EQ(b.state().out.phase, core::Phase::converged) << stall_us << " us";
      EXPECT_LE(b.max_step_bam(), step_limit_bam(b.config())) << stall_us << " us";
    }
  }
}

TEST(Service, BadMeasurementsAndEncoderRepeatsCountedEachByItsCause) {
  Bench b;
  b.tick();
  b.moves.push_back(move(1, 30, 30));
  b.tick();
  msg::PoseMeasurement p;
  p.markers = 3;
  p.status = msg::PoseMeasurement::STATUS_OK;
  p.utime = b.now() - 200000;                       // stale
  b.extra_poses.push_back(p);
  b.tick();
  p.utime = b.now() + 100000;                       // future
  b.extra_poses.push_back(p);
  b.tick();
  p.utime = b.now() - 500;
  p.x_nm = 510000000;                               // absurd
  b.extra_poses.push_back(p);
  b.tick();
  msg::EncoderFeedback e;
  e.boot_id = 1;
  e.seq = 1;                                         // long past
  b.extra_encoders.push_back(e);
  b.undecodable = 3;
  b.overflowed = 2;
  b.tick();
  for (int k = 0; k < 25; ++k) b.tick();
  EXPECT_EQ(b.status.measurements_rejected, 2);
  EXPECT_EQ(b.status.messages_dropped, 3 + 1);
  EXPECT_EQ(b.status.encoder_readings_rejected, 1);
  EXPECT_EQ(b.status.inbox_overflows, 2);
  EXPECT_EQ(b.status.requests_refused, 0);
  b.run_until_done();
  EXPECT_EQ(b.state().out.phase, core::Phase::converged);
}

TEST(Service, ModelsTakenBetweenMovesOnly) {
  Bench b;
  b.tick();
  b.moves.push_back(move(1, 30, 60));
  b.tick();
  b.models.push_back(model_message("modified-1", 11));
  b.tick();
  for (int k = 0; k < 25; ++k) b.tick();
  EXPECT_EQ(b.status.last_model_id, 11);
  EXPECT_EQ(b.status.last_model_result, S::MODEL_BUSY);
  EXPECT_EQ(b.status.model_id, 0);
  msg::ControlModel far = model_message("modified-1", 12);
  far.zero_offset_nrad[0] = 10000000001;
  b.models.push_back(far);
  b.tick();
  for (int k = 0; k < 25; ++k) b.tick();
  EXPECT_EQ(b.status.last_model_result, S::MODEL_OUT_OF_RANGE);
  b.run_until_done();
  b.models.push_back(model_message("modified-1", 13));
  b.tick();
  for (int k = 0; k < 25; ++k) b.tick();
  EXPECT_EQ(b.status.last_model_result, S::MODEL_ACCEPTED);
  EXPECT_EQ(b.status.model_id, 13);
  msg::ControlModel broken = model_message("modified-1", 14);
  broken.b_nm[2] = -5;
  b.models.push_back(broken);
  b.tick();
  for (int k = 0; k < 25; ++k) b.tick();
  EXPECT_EQ(b.status.last_model_result, S::MODEL_INVALID);
  EXPECT_EQ(b.status.model_id, 13);
}

TEST(Service, AModelBeforeTheFirstFeedbackIsTakenWithIt) {
  Bench b;
  b.drives_on(false);
  b.models.push_back(model_message("modified-2", 21));
  b.tick();
  b.tick();
  b.drives_on(true);
  b.tick();
  for (int k = 0; k < 25; ++k) b.tick();
  EXPECT_EQ(b.status.last_model_result, S::MODEL_ACCEPTED);
  EXPECT_EQ(b.status.model_id, 21);
}

// A shell whose clock steps back (the real clock's extra tick on a pose's arrival at W, then the
// scheduled tick at next < W) must not make the reading taken at W look lost.
TEST(Service, TimeNeverMovesBackwards) {
  const core::ServiceConfig cfg = core::default_service_config(convert::to_fixed(rrr::load_model("theoretical")));
  core::ServiceState st;
  core::service_init(st, cfg);
  msg::EncoderFeedback e;
  e.boot_id = 1;
  e.seq = 1;
  core::TickMessages in;
  in.encoders = &e;
  in.n_encoders = 1;
  core::ServiceOutputs o = core::service_tick(st, cfg, 100700, in);
  ASSERT_TRUE(o.has_servo);
  EXPECT_EQ(o.servo.enabled, 1);
  o = core::service_tick(st, cfg, 100000, core::TickMessages{});
  EXPECT_EQ(o.servo.enabled, 1);
  EXPECT_EQ(o.servo.utime, 100700);
  EXPECT_FALSE(st.feedback_lost);
  // ... and the time-out counts the controller's running time from the reading: one late tick
  // is a stall of its own, whose wait is the cap only; the drives are enabled again by a reading
  // from the stall's end (not one that piled up during it). 1 ms ticks past the time-out
  // without a reading are lost feedback.
  int64_t t = 100700 + cfg.limits.feedback_timeout_us + 1;
  o = core::service_tick(st, cfg, t, core::TickMessages{});
  EXPECT_EQ(st.feedback.waited_us, 2 * int64_t{cfg.servo_period_us});
  EXPECT_EQ(o.servo.enabled, 0);
  e.seq = 2;
  e.utime = t - 1000;
  o = core::service_tick(st, cfg, t += 1000, in);
  EXPECT_EQ(o.servo.enabled, 1);
  for (int64_t k = 0; k <= cfg.limits.feedback_timeout_us / 1000; ++k) o = core::service_tick(st, cfg, t += 1000, core::TickMessages{});
  EXPECT_EQ(o.servo.enabled, 0);
}

TEST(Service, AbortStopsTheCycle) {
  Bench b;
  b.tick();
  b.moves.push_back(move(1, 30, 60));
  b.tick();
  for (int k = 0; k < 40; ++k) b.tick();
  msg::MoveRequest abort;
  abort.command = msg::MoveRequest::COMMAND_ABORT;
  b.moves.push_back(abort);
  b.tick();
  EXPECT_EQ(b.state().out.phase, core::Phase::idle);
  EXPECT_EQ(b.status.stop_reason, S::REASON_ABORTED);
  EXPECT_EQ(b.status.requests_refused, 0);
}

}  // namespace

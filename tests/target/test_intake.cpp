// The controller's gate (target/include/rrr/core/intake.hpp) without processes: every request
// bound at and past its edge, measurement gating by range, stamp order and age (with stamps at
// the ends of int64), encoder sequencing and its time-out, control-model conversion, the wire
// units, and one status code per reason.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "rrr/core/intake.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/core/units.hpp"
#include "rrr/kinematics.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;
namespace msg = rrr::core::msg;
using StatusMsg = msg::ControllerStatus;

// The normal 1 kHz servo period; a gap between two ticks counts at most two of it (2 ms) towards
// the wait for the drives' next reading.
constexpr uint32_t kPeriodUs = core::kDefaultServoPeriodUs;
constexpr int64_t kCapUs = 2000;

core::PreparedModel prepared(const std::string& name) {
  core::PreparedModel pm;
  EXPECT_EQ(core::prepare_model(convert::to_fixed(rrr::load_model(name)), pm), core::ModelStatus::ok);
  return pm;
}

msg::MoveRequest request(double x_mm, double y_mm, double phi_rad) {
  msg::MoveRequest m;
  m.request_id = 1;
  m.command = msg::MoveRequest::COMMAND_MOVE;
  m.controller = msg::MoveRequest::CONTROLLER_FUZZY_PI;
  m.x_nm = static_cast<int32_t>(std::llround(x_mm * 1e6));
  m.y_nm = static_cast<int32_t>(std::llround(y_mm * 1e6));
  m.phi_nrad = static_cast<int32_t>(std::llround(phi_rad * 1e9));
  return m;
}

TEST(Intake, ASaneRequestPasses) {
  const core::IntakeLimits lim;
  const core::PreparedModel pm = prepared("theoretical");
  for (double x : {-60.0, 0.0, 60.0}) {
    for (double y : {-60.0, 0.0, 60.0}) {
      const core::Refusal r = core::check_request(lim, pm, request(x, y, 0.1));
      EXPECT_FALSE(r.refused()) << x << ", " << y << ": limit " << int(r.limit) << " value " << r.value;
    }
  }
}

TEST(Intake, CommandControllerToleranceAndAdjustmentBoundsAtTheirEdges) {
  const core::IntakeLimits lim;
  const core::PreparedModel pm = prepared("theoretical");
  struct Case {
    const char* what;
    msg::MoveRequest m;
    int8_t limit;   // LIMIT_NONE: must pass
    int32_t value;
  };
  std::vector<Case> cases;
  auto add = [&](const char* what, auto edit, int8_t limit, int32_t value) {
    msg::MoveRequest m = request(30, 60, 0);
    edit(m);
    cases.push_back({what, m, limit, value});
  };
  add("abort is not a move", [](msg::MoveRequest& m) { m.command = msg::MoveRequest::COMMAND_ABORT; },
      StatusMsg::LIMIT_COMMAND, msg::MoveRequest::COMMAND_ABORT);
  add("unknown command", [](msg::MoveRequest& m) { m.command = 7; }, StatusMsg::LIMIT_COMMAND, 7);
  add("unknown controller", [](msg::MoveRequest& m) { m.controller = 2; }, StatusMsg::LIMIT_COMMAND, 1);
  add("tolerance 1 mm", [](msg::MoveRequest& m) { m.tolerance_xy_nm = 1000000; }, StatusMsg::LIMIT_NONE, 0);
  add("tolerance 1 mm + 1 nm", [](msg::MoveRequest& m) { m.tolerance_xy_nm = 1000001; }, StatusMsg::LIMIT_TOLERANCE,
      1000001);
  add("tolerance -1 nm", [](msg::MoveRequest& m) { m.tolerance_xy_nm = -1; }, StatusMsg::LIMIT_TOLERANCE, -1);
  add("phi tolerance 10 mrad", [](msg::MoveRequest& m) { m.tolerance_phi_nrad = 10000000; }, StatusMsg::LIMIT_NONE,
      0);
  add("phi tolerance 10 mrad + 1", [](msg::MoveRequest& m) { m.tolerance_phi_nrad = 10000001; },
      StatusMsg::LIMIT_TOLERANCE, 10000001);
  add("phi tolerance -1", [](msg::MoveRequest& m) { m.tolerance_phi_nrad = -1; }, StatusMsg::LIMIT_TOLERANCE, -1);
  add("100 adjustments", [](msg::MoveRequest& m) { m.max_adjustments = 100; }, StatusMsg::LIMIT_NONE, 0);
  add("101 adjustments", [](msg::MoveRequest& m) { m.max_adjustments = 101; }, StatusMsg::LIMIT_ADJUSTMENTS, 101);
  add("-1 adjustments", [](msg::MoveRequest& m) { m.max_adjustments = -1; }, StatusMsg::LIMIT_ADJUSTMENTS, -1);
  for (const Case& c : cases) {
    const core::Refusal r = core::check_request(lim, pm, c.m);
    EXPECT_EQ(r.limit, c.limit) << c.what;
    if (c.limit != StatusMsg::LIMIT_NONE) {
      EXPECT_EQ(r.reason, StatusMsg::REASON_BAD_REQUEST) << c.what;
      EXPECT_EQ(r.value, c.value) << c.what;
    }
  }
  // The controller field is checked with the command: an unknown controller's value is the command.
  EXPECT_EQ(cases[2].value, 1);
}

TEST(Intake, ReachAndElbowAtTheBoundaryFoundByBisection) {
  const core::IntakeLimits lim;
  const core::PreparedModel pm = prepared("theoretical");
  // Along +x at phi = 0: the last x the core's IK reaches, to 1 um.
  double in = 0, out = 500;
  while (out - in > 1e-3) {
    const double mid = 0.5 * (in + out);
    const core::IkFx ik = core::inverse_kinematics(pm, convert::to_fixed(rrr::Pose{mid, 0, 0}));
    (ik.status == core::IkStatus::ok ? in : out) = mid;
  }
  const core::Refusal beyond = core::check_request(lim, pm, request(out + 0.01, 0, 0));
  EXPECT_EQ(beyond.limit, StatusMsg::LIMIT_REACH);
  EXPECT_EQ(beyond.reason, StatusMsg::REASON_UNREACHABLE);
  EXPECT_GE(beyond.chain, 1);
  EXPECT_LE(beyond.chain, 3);
  // Just inside: reachable, but a chain is nearly stretched: refused by the elbow margin, with the
  // chain and its elbow sine x 1000 below 50.
  const core::Refusal inside = core::check_request(lim, pm, request(in - 0.001, 0, 0));
  EXPECT_EQ(inside.limit, StatusMsg::LIMIT_ELBOW);
  EXPECT_EQ(inside.reason, StatusMsg::REASON_SINGULAR);
  EXPECT_GE(inside.chain, 1);
  EXPECT_LT(inside.value, lim.min_elbow_sine_milli);
  EXPECT_GE(inside.value, 0);
  std::printf("reach boundary along +x at %.3f mm; 1 um inside: chain %d, elbow sine %.3f\n", in, inside.chain,
              inside.value / 1000.0);
}

TEST(Intake, ConditionBoundRefusesWithTheConditionNumber) {
  core::IntakeLimits lim;
  const core::PreparedModel pm = prepared("theoretical");
  const msg::MoveRequest m = request(30, 60, 0);
  const core::IkFx ik = core::inverse_kinematics(pm, core::request_target(m));
  const int32_t cond = core::condition_milli(pm, core::request_target(m), ik);
  ASSERT_GT(cond, 1000);     // a condition number is >= 1
  ASSERT_LT(cond, 2700);     // the test square's conditioning (docs/kinematics.md: below 2.7)
  lim.max_condition_milli = cond;
  EXPECT_FALSE(core::check_request(lim, pm, m).refused());
  lim.max_condition_milli = cond - 1;
  const core::Refusal r = core::check_request(lim, pm, m);
  EXPECT_EQ(r.limit, StatusMsg::LIMIT_CONDITION);
  EXPECT_EQ(r.reason, StatusMsg::REASON_SINGULAR);
  EXPECT_EQ(r.value, cond);
}

TEST(Intake, ExtremeTargetsAreRefusedNotWrapped) {
  const core::IntakeLimits lim;
  const core::PreparedModel pm = prepared("modified-1");
  msg::MoveRequest m = request(0, 0, 0);
  for (int32_t x : {INT32_MIN, INT32_MAX}) {
    for (int32_t phi : {INT32_MIN, 0, INT32_MAX}) {
      m.x_nm = x;
      m.y_nm = x == INT32_MIN ? INT32_MAX : INT32_MIN;  // the opposite extreme
      m.phi_nrad = phi;
      EXPECT_EQ(core::check_request(lim, pm, m).limit, StatusMsg::LIMIT_REACH) << x << " " << phi;
    }
  }
}

msg::PoseMeasurement pose_at(int64_t capture_us) {
  msg::PoseMeasurement p;
  p.utime = capture_us;
  p.x_nm = 1000;
  p.markers = 3;
  p.status = msg::PoseMeasurement::STATUS_OK;
  return p;
}

TEST(Intake, MeasurementsGatedByRangeOrderAndAge) {
  const core::IntakeLimits lim;
  const uint32_t max_age_us = core::ControllerParams{}.meas_max_age_us;
  using V = core::PoseVerdict;
  const int64_t now = 10000000;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(now), now, max_age_us), V::take);
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(now - max_age_us), now, max_age_us), V::take);
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(now - max_age_us - 1), now, max_age_us), V::stale);
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(now + 1), now, max_age_us), V::future);
  EXPECT_EQ(core::gate_pose(lim, now - 5, pose_at(now - 5), now, max_age_us), V::not_newer);
  EXPECT_EQ(core::gate_pose(lim, now - 5, pose_at(now - 6), now, max_age_us), V::not_newer);
  EXPECT_EQ(core::gate_pose(lim, now - 5, pose_at(now - 4), now, max_age_us), V::take);
  // Forged stamps at the ends of int64: defined, refused (UBSan runs this test too).
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(INT64_MIN + 1), now, max_age_us), V::stale);
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(INT64_MAX), now, max_age_us), V::future);
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(INT64_MIN + 1), INT64_MAX, max_age_us), V::stale);
  msg::PoseMeasurement p = pose_at(now);
  p.x_nm = lim.max_pose_nm;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::take);
  p.x_nm = lim.max_pose_nm + 1;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::absurd);
  p = pose_at(now);
  p.y_nm = INT32_MIN;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::absurd);
  p = pose_at(now);
  p.phi_nrad = -lim.max_pose_phi_nrad - 1;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::absurd);
  p = pose_at(now);
  p.sigma_y_nm = -1;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::absurd);
  p = pose_at(now);
  p.markers = 2;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::absurd);
  p.status = msg::PoseMeasurement::STATUS_TWO_MARKERS;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::take);
  p.markers = 1;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::absurd);
  p = pose_at(now);
  p.status = msg::PoseMeasurement::STATUS_NO_POSE;
  p.markers = 0;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::no_pose);
  p.status = 9;
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, p, now, max_age_us), V::no_pose);
}

// One age rule for the gate and the watchdog (measurement_too_old): 70 ms, or two frame periods
// of a slower camera; the gate refuses exactly what the core would find too old.
TEST(Intake, TheGateRefusesByTheControllersAgeRule) {
  const core::IntakeLimits lim;
  const uint32_t max_age_us = core::ControllerParams{}.meas_max_age_us;
  EXPECT_EQ(max_age_us, 70000u);
  const int64_t now = 10000000;
  struct Case {
    uint32_t frame_period_us;
    int64_t limit_us;
  };
  // 30 fps: two periods (66.7 ms) are below 70 ms, which governs; 20 fps: 100 ms.
  for (const Case c : {Case{0, 70000}, Case{33333, 70000}, Case{50000, 100000}}) {
    for (const int64_t age : {c.limit_us - 1, c.limit_us, c.limit_us + 1}) {
      const bool too_old = core::measurement_too_old(max_age_us, static_cast<uint64_t>(age), c.frame_period_us);
      EXPECT_EQ(too_old, age > c.limit_us) << c.frame_period_us << " us period, age " << age;
      EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(now - age), now, max_age_us, c.frame_period_us),
                too_old ? core::PoseVerdict::stale : core::PoseVerdict::take)
          << c.frame_period_us << " us period, age " << age;
    }
  }
  // Zero is no limit, as for the core's watchdog.
  EXPECT_FALSE(core::measurement_too_old(0, 10000000, 0));
  EXPECT_EQ(core::gate_pose(lim, INT64_MIN, pose_at(now - 10000000), now, 0), core::PoseVerdict::take);
}

TEST(Intake, PosePublicationStampSaturates) {
  msg::PoseMeasurement p = pose_at(INT64_MAX - 5);
  p.processing_us = 100;
  EXPECT_EQ(core::pose_published_us(p), INT64_MAX);
  p = pose_at(1000);
  p.processing_us = -50;   // a negative processing time does not move the stamp back
  EXPECT_EQ(core::pose_published_us(p), 1000);
  p.processing_us = 250;
  EXPECT_EQ(core::pose_published_us(p), 1250);
}

TEST(Intake, EncoderFeedbackInSequenceWithinABootAndItsTimeOut) {
  const core::IntakeLimits lim;
  core::FeedbackState fb;
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
  msg::EncoderFeedback e;
  e.boot_id = 4;
  e.seq = 10;
  e.theta_counts = {1, -1, 1 << 23};
  EXPECT_TRUE(core::take_feedback(fb, e, 1000));
  EXPECT_EQ(fb.encoder[0].raw(), 256u);
  EXPECT_EQ(fb.encoder[1].signed_raw(), -256);
  EXPECT_EQ(fb.encoder[2].raw(), 1u << 31);
  EXPECT_FALSE(core::take_feedback(fb, e, 2000));    // repeated
  e.seq = 9;
  EXPECT_FALSE(core::take_feedback(fb, e, 2000));    // older
  EXPECT_EQ(fb.taken_at_us, 1000);
  e.boot_id = 5;                                      // the drives restarted: counts from 1 again
  e.seq = 1;
  EXPECT_TRUE(core::take_feedback(fb, e, 3000));
  EXPECT_EQ(fb.waited_us, 0);
  // The wait is the controller's running time, one tick at a time: 1 ms ticks up to the time-out.
  for (int64_t k = 0; k < lim.feedback_timeout_us / 1000; ++k) core::feedback_wait(fb, 1000, kPeriodUs);
  EXPECT_TRUE(core::feedback_fresh(lim, fb));
  core::feedback_wait(fb, 1, kPeriodUs);
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
}

TEST(Intake, AStallOfTheControllerIsNotLostFeedback) {
  const core::IntakeLimits lim;
  core::FeedbackState fb;
  msg::EncoderFeedback e;
  e.boot_id = 1;
  e.seq = 1;
  e.utime = 1000;
  ASSERT_TRUE(core::take_feedback(fb, e, 1000));
  // The controller did not run for 500 ms: that gap counts as one capped step, not 500 ms.
  core::feedback_wait(fb, 500000, kPeriodUs);
  EXPECT_EQ(fb.waited_us, kCapUs);
  EXPECT_TRUE(core::feedback_fresh(lim, fb));
  // A reading with a new sequence number but the same drive stamp (a drive whose own loop
  // stopped) does not restart the wait; a later stamp does.
  core::feedback_wait(fb, 1000, kPeriodUs);
  e.seq = 2;
  ASSERT_TRUE(core::take_feedback(fb, e, 502000));
  EXPECT_EQ(fb.waited_us, kCapUs + 1000);
  e.seq = 3;
  e.utime = 2000;
  ASSERT_TRUE(core::take_feedback(fb, e, 503000));
  EXPECT_EQ(fb.waited_us, 0);
  // The drives' process stalls: the controller runs 1 ms ticks without a reading.
  for (int k = 0; k <= lim.feedback_timeout_us / 1000; ++k) core::feedback_wait(fb, 1000, kPeriodUs);
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
  // A gap given as the largest value still adds only the cap, and the wait saturates.
  fb.waited_us = INT64_MAX - 1;
  core::feedback_wait(fb, UINT64_MAX, kPeriodUs);
  EXPECT_EQ(fb.waited_us, INT64_MAX);
}

// At a 5 ms servo period a tick's gap is the controller running, counted whole; the cap is two
// periods (10 ms), so the 50 ms time-out is 50 ms of running time at any period.
TEST(Intake, TheFeedbackWaitFollowsTheServoPeriod) {
  const core::IntakeLimits lim;
  core::FeedbackState fb;
  msg::EncoderFeedback e;
  e.boot_id = 1;
  e.seq = 1;
  e.utime = 1000;
  ASSERT_TRUE(core::take_feedback(fb, e, 1000));
  core::feedback_wait(fb, 5000, 5000);
  EXPECT_EQ(fb.waited_us, 5000);
  core::feedback_wait(fb, 500000, 5000);
  EXPECT_EQ(fb.waited_us, 15000);
  for (int k = 0; k < 7; ++k) core::feedback_wait(fb, 5000, 5000);
  EXPECT_EQ(fb.waited_us, 50000);
  EXPECT_TRUE(core::feedback_fresh(lim, fb));
  core::feedback_wait(fb, 5000, 5000);
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
}

// After a stall of the controller, the readings that piled up during it (oldest first) are
// taken, in sequence, but the feedback is fresh again only with one stamped at the end of the
// gap, less the margin and 1/64 of the gap; a restart of the drives clears the wait.
TEST(Intake, AfterAStallOnlyAReadingFromItsEndIsFresh) {
  const core::IntakeLimits lim;
  core::FeedbackState fb;
  msg::EncoderFeedback e;
  e.boot_id = 1;
  e.seq = 100;
  e.utime = 1000000;
  core::feedback_after_stall(lim, fb, 1500000);  // nothing taken yet: nothing to wait for
  EXPECT_EQ(fb.catch_up_us, INT64_MIN);
  ASSERT_TRUE(core::take_feedback(fb, e, 1000000));
  const uint64_t gap = 1500000;
  core::feedback_wait(fb, gap, kPeriodUs);
  core::feedback_after_stall(lim, fb, gap);
  const int64_t need = 1000000 + static_cast<int64_t>(gap) - lim.stall_catch_up_margin_us - static_cast<int64_t>(gap / 64);
  EXPECT_EQ(fb.catch_up_us, need);
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
  for (int k = 1; k <= 300; ++k) {   // 300 ms of backlog from the start of the stall
    e.seq = 100 + k;
    e.utime = 1000000 + 1000 * k;
    ASSERT_TRUE(core::take_feedback(fb, e, 2500000));
  }
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
  e.seq = 1000;
  e.utime = need - 1;
  ASSERT_TRUE(core::take_feedback(fb, e, 2500000));
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
  e.seq = 1001;
  e.utime = need;
  ASSERT_TRUE(core::take_feedback(fb, e, 2501000));
  EXPECT_TRUE(core::feedback_fresh(lim, fb));
  // A gap within the margin asks for nothing newer than what was taken.
  const int64_t before = fb.catch_up_us;
  core::feedback_after_stall(lim, fb, static_cast<uint64_t>(lim.stall_catch_up_margin_us));
  EXPECT_EQ(fb.catch_up_us, before);
  // The drives restart during a stall: their new boot's first reading is taken and fresh.
  core::feedback_after_stall(lim, fb, 800000);
  EXPECT_FALSE(core::feedback_fresh(lim, fb));
  e.boot_id = 2;
  e.seq = 1;
  e.utime = 5;
  ASSERT_TRUE(core::take_feedback(fb, e, 3400000));
  EXPECT_TRUE(core::feedback_fresh(lim, fb));
  // The largest gap and stamp saturate instead of overflowing.
  fb.drive_us = INT64_MAX - 10;
  core::feedback_after_stall(lim, fb, UINT64_MAX);
  EXPECT_EQ(fb.catch_up_us, INT64_MAX);
}

TEST(Intake, ControlModelAnglesBoundedThenConvertedExactly) {
  const core::IntakeLimits lim;
  msg::ControlModel m;
  m.a_nm = {245000000, 245000000, 245000000};
  m.alpha_nrad = {3665191429, 5759586532, 1570796327};   // 210, 330, 90 deg
  m.elbow = {1, 1, -1};
  core::ModelFx f;
  ASSERT_TRUE(core::model_from_msg(lim, m, f));
  EXPECT_EQ(f.chains[2].elbow, -1);
  EXPECT_EQ(f.chains[0].a_nm, 245000000);
  // 90 deg = 2^30 bam (the nrad value is rounded: within 1 bam).
  EXPECT_NEAR(static_cast<double>(f.chains[2].alpha.raw()), 1073741824.0, 1.0);
  m.beta_nrad[1] = lim.max_model_angle_nrad;
  EXPECT_TRUE(core::model_from_msg(lim, m, f));
  m.beta_nrad[1] = lim.max_model_angle_nrad + 1;
  EXPECT_FALSE(core::model_from_msg(lim, m, f));
  m.beta_nrad[1] = INT64_MIN;
  EXPECT_FALSE(core::model_from_msg(lim, m, f));
}

TEST(Intake, WireUnitsRoundAndWrapAsDocumented) {
  namespace u = core::units;
  EXPECT_EQ(u::bam_from_nrad_wrapping(0).raw(), 0u);
  // kBamPerRad = 2^32 / (2 pi) rounded to an integer is 6.2e-10 too large: 0.62 bam per rad of
  // angle on top of the final rounding (0.5 bam) and of the nrad's own (0.7 bam): the bound is
  // 1.2 + 0.62 |rad| bam. pi is off by 2 bam, -pi/2 by 1, a whole turn by 3.
  EXPECT_NEAR(static_cast<double>(u::bam_from_nrad_wrapping(3141592654).raw()), 2147483648.0, 1.2 + 0.62 * 3.15);
  EXPECT_NEAR(u::bam_from_nrad_wrapping(-1570796327).signed_raw(), -1073741824, 1.2 + 0.62 * 1.58);
  EXPECT_LE(std::abs(u::bam_from_nrad_wrapping(6283185307).signed_raw()), 1.2 + 0.62 * 6.29);
  for (int32_t bam : {0, 1, -1, 1000000, -1073741824, 1073741824}) {
    const int32_t nrad = u::nrad_from_bam_sat(bam);
    EXPECT_LE(std::abs(u::bam_from_nrad_wrapping(nrad).signed_raw() - bam), 1) << bam;
  }
  // Beyond +-2.147 rad the int32 nrad of the wire saturates instead of wrapping.
  EXPECT_EQ(u::nrad_from_bam_sat(INT32_MAX), INT32_MAX);
  EXPECT_EQ(u::nrad_from_bam_sat(INT32_MIN), INT32_MIN);
  for (int32_t c : {0, 1, -1, 8388607, -8388608}) {
    EXPECT_EQ(u::counts_from_bam(u::bam_from_counts_wrapping(c)), c);
  }
  EXPECT_EQ(u::age_us(INT64_MAX, INT64_MIN), UINT64_MAX);
  EXPECT_EQ(u::age_us(5, 5), 0u);
  EXPECT_EQ(u::add_us_sat(INT64_MAX, 1), INT64_MAX);
}

TEST(Intake, OneStatusCodePerReason) {
  using R = core::Reason;
  const R all[] = {R::none, R::converged, R::max_adjustments, R::target_unreachable, R::correction_unreachable,
                   R::implausible_error, R::settle_timeout, R::following_error, R::move_too_long, R::stopped,
                   R::no_model, R::invalid_params, R::stale_measurement, R::no_measurement, R::feedback_lost,
                   R::controller_stalled, R::no_progress};
  std::set<int8_t> codes;
  for (R r : all) codes.insert(core::reason_code(r));
  // Only the two kinds of unreachable (target, corrected pose) share a code.
  EXPECT_EQ(codes.size(), std::size(all) - 1);
  EXPECT_EQ(core::reason_code(R::implausible_error), StatusMsg::REASON_IMPLAUSIBLE_ERROR);
  EXPECT_EQ(core::reason_code(R::move_too_long), StatusMsg::REASON_PROFILE_REFUSED);
  EXPECT_EQ(core::reason_code(R::invalid_params), StatusMsg::REASON_INVALID_PARAMS);
  EXPECT_EQ(core::reason_code(R::no_model), StatusMsg::REASON_NO_MODEL);
  EXPECT_EQ(core::reason_code(R::feedback_lost), StatusMsg::REASON_FEEDBACK_LOST);
  EXPECT_EQ(core::reason_code(R::controller_stalled), StatusMsg::REASON_CONTROLLER_STALLED);
  EXPECT_EQ(core::reason_code(R::no_progress), StatusMsg::REASON_NO_PROGRESS);
  EXPECT_EQ(codes.count(StatusMsg::REASON_BAD_REQUEST), 0u);   // kept for requests that break a bound
  EXPECT_EQ(core::state_code(core::Phase::moving, true), StatusMsg::STATE_HOLD);
  EXPECT_EQ(core::state_code(core::Phase::converged, false), StatusMsg::STATE_CONVERGED);
}

}  // namespace

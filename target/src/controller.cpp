#include "rrr/core/controller.hpp"

namespace rrr::core {

const char* to_string(ParamStatus s) noexcept {
  switch (s) {
    case ParamStatus::ok: return "ok";
    case ParamStatus::bad_profile_limits: return "bad_profile_limits";
    case ParamStatus::bad_threshold: return "bad_threshold";
    case ParamStatus::bad_limit: return "bad_limit";
    case ParamStatus::bad_period: return "bad_period";
  }
  return "unknown";
}

const char* to_string(Phase p) noexcept {
  switch (p) {
    case Phase::idle: return "idle";
    case Phase::moving: return "moving";
    case Phase::settling: return "settling";
    case Phase::measuring: return "measuring";
    case Phase::converged: return "converged";
    case Phase::failed: return "failed";
  }
  return "unknown";
}

const char* to_string(Reason r) noexcept {
  switch (r) {
    case Reason::none: return "none";
    case Reason::converged: return "converged";
    case Reason::max_adjustments: return "max_adjustments";
    case Reason::target_unreachable: return "target_unreachable";
    case Reason::correction_unreachable: return "correction_unreachable";
    case Reason::implausible_error: return "implausible_error";
    case Reason::settle_timeout: return "settle_timeout";
    case Reason::following_error: return "following_error";
    case Reason::move_too_long: return "move_too_long";
    case Reason::stopped: return "stopped";
    case Reason::no_model: return "no_model";
    case Reason::invalid_params: return "invalid_params";
    case Reason::stale_measurement: return "stale_measurement";
    case Reason::no_measurement: return "no_measurement";
    case Reason::feedback_lost: return "feedback_lost";
    case Reason::controller_stalled: return "controller_stalled";
    case Reason::no_progress: return "no_progress";
  }
  return "unknown";
}

ParamStatus validate_params(const ControllerParams& p, uint32_t servo_period_us) noexcept {
  if (p.joint_speed_bam_per_s < 1 || p.joint_speed_bam_per_s > kMaxJointSpeed ||
      p.joint_accel_bam_per_s2 < 1 || p.joint_accel_bam_per_s2 > kMaxJointAccel) {
    return ParamStatus::bad_profile_limits;
  }
  if (p.threshold_x_nm <= 0 || p.threshold_y_nm <= 0 || p.threshold_phi_bam <= 0 ||
      p.settle_tolerance_bam < 0) {
    return ParamStatus::bad_threshold;
  }
  if (p.max_offset_nm < 0 || p.max_offset_bam < 0 || p.max_error_nm <= 0 || p.max_error_bam <= 0 ||
      p.max_following_error_bam <= 0) {
    return ParamStatus::bad_limit;
  }
  for (const AxisGains& g : p.axis) {
    if (g.u_limit < 0 || g.integral_limit < 0 || g.e_range <= 0 || g.ec_range <= 0 ||
        g.kp_max < g.kp_min || g.ki_max < g.ki_min) {
      return ParamStatus::bad_limit;
    }
  }
  if (p.approach_overtravel_bam < 0 || p.approach_overtravel_bam > kMaxOvertravelBam) return ParamStatus::bad_limit;
  if (p.pi_period_ms <= 0) return ParamStatus::bad_period;
  if (servo_period_us == 0 || p.drive_hold_us < longest_running_gap_us(servo_period_us) ||
      p.stall_limit_us < p.drive_hold_us) {
    return ParamStatus::bad_period;
  }
  return ParamStatus::ok;
}

uint32_t frame_scaled_us(uint32_t configured_us, uint32_t tenth_frames, uint32_t frame_period_us) noexcept {
  if (configured_us == 0) return 0;
  const uint64_t scaled = uint64_t{frame_period_us} * tenth_frames / 10;  // < 2^36
  return scaled > configured_us ? (scaled > UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(scaled)) : configured_us;
}

bool measurement_too_old(uint32_t max_age_us, uint64_t age_us, uint32_t frame_period_us) noexcept {
  const uint32_t limit_us = frame_scaled_us(max_age_us, kMaxAgeTenthFrames, frame_period_us);
  return limit_us != 0 && age_us > limit_us;
}

namespace {

// A length in nm seen at the platform radius h, as a rotation in bam: len / h rad.
int32_t bam_for_length(int64_t len_nm, int32_t h_nm) noexcept {
  if (h_nm <= 0) return 0;
  return sat_i32(div_round(mul_sat_i64(len_nm, kBamPerRad), h_nm));
}

int32_t platform_radius_nm(const PreparedModel& model) noexcept { return model.valid ? model.mean_h_nm : 112000000; }

}  // namespace

int32_t phi_bam_for_length(int64_t len_nm, const PreparedModel& model) noexcept {
  return bam_for_length(len_nm, platform_radius_nm(model));
}

ControllerParams default_params(const PreparedModel& model) noexcept {
  ControllerParams p;
  const int32_t h = platform_radius_nm(model);
  AxisGains xy;
  xy.kp0 = Q16::from_int(1);
  xy.ki0 = Q16::from_int(1);
  // The first movement with a Table 5 control model misses by 1-2.5 mm (and up to ~1 deg):
  // the ranges and limits below are sized so that it is corrected without clamping.
  xy.e_range = 2000000;       // e_1 = 2 mm
  xy.ec_range = 2000000;      // ec_1 = 2 mm per adjustment
  xy.dkp_range = Q16::ratio(1, 4);
  xy.dki_range = Q16::ratio(1, 4);
  xy.kp_min = Q16::from_int(0);
  xy.kp_max = Q16::from_int(2);
  xy.ki_min = Q16::from_int(0);
  xy.ki_max = Q16::from_int(2);
  xy.integral_limit = 10000000;  // 10 mm
  xy.u_limit = 5000000;          // 5 mm per correction
  AxisGains ph = xy;
  ph.e_range = bam_for_length(xy.e_range, h);
  ph.ec_range = bam_for_length(xy.ec_range, h);
  ph.integral_limit = bam_for_length(xy.integral_limit, h);
  ph.u_limit = bam_for_length(xy.u_limit, h);
  p.axis = {xy, xy, ph};
  p.threshold_phi_bam = bam_for_length(p.threshold_x_nm, h);
  p.max_offset_bam = bam_for_length(p.max_offset_nm, h);
  p.max_error_bam = bam_for_length(p.max_error_nm, h);
  return p;
}

void init(ControllerState& s, const PreparedModel& model, const ControllerParams& params) noexcept {
  // Field by field rather than s = ControllerState{}: no 800-byte temporary on the MCU stack.
  s.model = model;
  s.params = params;
  s.initialized = false;
  s.phase = Phase::idle;
  s.reason = Reason::none;
  s.halted = false;
  s.halt_reason = Reason::none;
  s.target = s.commanded = s.last_error = PoseFx{};
  s.setpoint = s.goal = Joints{};
  s.profile = Profile{};
  s.t_move_start_us = s.t_settle_start_us = s.t_settled_us = s.t_last_fresh_us = s.t_prev_us = 0;
  s.t_halted_us = 0;
  for (AxisState& a : s.axis) pi_reset(a);
  s.adjustments = 0;
  s.side = {};
  s.via_pending = false;
  s.final_goal = Joints{};
  s.best_error_q10 = -1;
  s.stalled_evaluations = 0;
  s.waiting_for_measurement = false;
  s.t_wait_start_us = 0;
}

bool cycle_active(Phase p) noexcept {
  return p == Phase::moving || p == Phase::settling || p == Phase::measuring;
}

namespace {

uint64_t elapsed(uint64_t now, uint64_t since) noexcept { return now > since ? now - since : 0; }

void finish(ControllerState& s, Phase phase, Reason reason) noexcept {
  s.phase = phase;
  s.reason = reason;
  s.halted = false;
  s.halt_reason = Reason::none;
  s.feedback_held = false;
  s.goal = s.setpoint;  // hold where we are
  s.via_pending = false;
  s.waiting_for_measurement = false;
}

// Start a movement from the current setpoints to `goal` (motor angles) at time t. Each
// drive's profile is monotone, so its direction of motion is that of goal - setpoint.
void start_move(ControllerState& s, const Joints& goal, uint64_t t) noexcept {
  Profile p;
  if (!plan_profile(p, s.setpoint, goal, s.params.joint_speed_bam_per_s,
                    s.params.joint_accel_bam_per_s2)) {
    finish(s, Phase::failed, Reason::move_too_long);
    return;
  }
  for (unsigned i = 0; i < 3; ++i) {
    const int32_t d = bam_diff(goal[i], s.setpoint[i]);
    if (d != 0) s.approach[i] = d > 0 ? 1 : -1;
  }
  s.profile = p;
  s.goal = goal;
  s.t_move_start_us = t;
  s.phase = Phase::moving;
  s.reason = Reason::none;
}

// The motor angles that put the drive rods at `rod` (IK's angles): the rod stands half the play
// behind the motor after a move (below it after a + move), so each drive aims half the play
// beyond the rod's goal in the direction it will move; a rod already there stays.
Joints motor_goal(const ControllerState& s, const Joints& rod) noexcept {
  Joints g = rod;
  for (unsigned i = 0; i < 3; ++i) {
    const int32_t half = s.model.chains[i].half_backlash_bam;
    if (half == 0) continue;
    const Bam32 stands = s.setpoint[i] - Bam32::from_signed(s.approach[i] * half);
    const int32_t d = bam_diff(rod[i], stands);
    g[i] = d > 0 ? rod[i] + Bam32::from_signed(half) : d < 0 ? rod[i] - Bam32::from_signed(half) : s.setpoint[i];
  }
  return g;
}

// A correction to the rods' angles `rod` (IK's), every drive ending on its side of the cycle:
// straight there where the drive goes on in the direction of that side, else in two legs, the
// first approach_overtravel past the goal. With the overtravel zero, straight (motor_goal).
void start_correction(ControllerState& s, const Joints& rod, uint64_t t) noexcept {
  const int32_t over = s.params.approach_overtravel_bam;
  if (over == 0) return start_move(s, motor_goal(s, rod), t);
  Joints goal{}, via{};
  bool two_legs = false;
  for (unsigned i = 0; i < 3; ++i) {
    if (s.side[i] == 0) s.side[i] = 1;
    const int32_t side = s.side[i];
    goal[i] = rod[i] + Bam32::from_signed(side * s.model.chains[i].half_backlash_bam);
    const int32_t d = bam_diff(goal[i], s.setpoint[i]);
    const bool onward = s.approach[i] == side && (d == 0 || (d > 0) == (side > 0));
    via[i] = onward ? goal[i] : goal[i] - Bam32::from_signed(side * over);
    two_legs = two_legs || !onward;
  }
  if (!two_legs) return start_move(s, goal, t);
  start_move(s, via, t);
  s.final_goal = goal;
  s.via_pending = s.phase == Phase::moving;
}

// Max over the axes of |e| / threshold, x 1024: below 1024 on every axis is converged.
// |e| < 2^31 and thresholds >= 1 (validate_params): < 2^41, no overflow.
int64_t normalised_error_q10(const PoseFx& e, const ControllerParams& params) noexcept {
  const int32_t ev[3] = {e.x_nm, e.y_nm, e.phi_bam};
  const int32_t th[3] = {params.threshold_x_nm, params.threshold_y_nm, params.threshold_phi_bam};
  int64_t r = 0;
  for (unsigned i = 0; i < 3; ++i) {
    const int64_t q = (int64_t{abs_sat_i32(ev[i])} << 10) / th[i];
    if (q > r) r = q;
  }
  return r;
}

// Whether the cycle still makes progress after the error `e`: a new smallest error (below 7/8
// of the previous one) resets the count, anything else adds to it.
bool progressing(ControllerState& s, const PoseFx& e) noexcept {
  const int64_t r = normalised_error_q10(e, s.params);
  if (s.best_error_q10 < 0 || r * 8 < s.best_error_q10 * 7) {
    s.best_error_q10 = r;
    s.stalled_evaluations = 0;
    return true;
  }
  ++s.stalled_evaluations;
  return s.params.no_progress_limit == 0 || s.stalled_evaluations < s.params.no_progress_limit;
}

int32_t clamp_offset(int32_t commanded, int32_t target, int32_t max_offset) noexcept {
  const int64_t lo = int64_t{target} - max_offset, hi = int64_t{target} + max_offset;
  return sat_i32(clamp_i64(commanded, lo, hi));
}

bool below(int32_t e, int32_t threshold) noexcept { return abs_sat_i32(e) < threshold; }

// Steps 3-5: evaluate a measurement taken after settling; converge, give up, or correct.
void evaluate(ControllerState& s, const Measurement& m, uint64_t t, Outputs& out) noexcept {
  const ControllerParams& params = s.params;
  out.evaluated = true;
  const PoseFx e{sub_sat_i32(s.target.x_nm, m.pose.x_nm), sub_sat_i32(s.target.y_nm, m.pose.y_nm),
                 sub_sat_i32(s.target.phi_bam, m.pose.phi_bam)};
  s.last_error = e;
  if (!below(e.x_nm, params.max_error_nm) || !below(e.y_nm, params.max_error_nm) ||
      !below(e.phi_bam, params.max_error_bam)) {
    finish(s, Phase::failed, Reason::implausible_error);
    return;
  }
  if (below(e.x_nm, params.threshold_x_nm) && below(e.y_nm, params.threshold_y_nm) &&
      below(e.phi_bam, params.threshold_phi_bam)) {
    finish(s, Phase::converged, Reason::converged);
    return;
  }
  if (s.adjustments >= params.max_adjustments) {
    finish(s, Phase::failed, Reason::max_adjustments);
    return;
  }
  if (!progressing(s, e)) {
    finish(s, Phase::failed, Reason::no_progress);
    return;
  }
  const int32_t ev[3] = {e.x_nm, e.y_nm, e.phi_bam};
  int32_t u[3] = {};
  for (unsigned i = 0; i < 3; ++i) {
    u[i] = pi_update(s.axis[i], params.axis[i], params.mode, ev[i], params.pi_period_ms);
  }
  const PoseFx base = params.form == CorrectionForm::incremental ? s.commanded : s.target;
  PoseFx c{add_sat_i32(base.x_nm, u[0]), add_sat_i32(base.y_nm, u[1]),
           add_sat_i32(base.phi_bam, u[2])};
  c.x_nm = clamp_offset(c.x_nm, s.target.x_nm, params.max_offset_nm);
  c.y_nm = clamp_offset(c.y_nm, s.target.y_nm, params.max_offset_nm);
  c.phi_bam = clamp_offset(c.phi_bam, s.target.phi_bam, params.max_offset_bam);
  const IkFx ik = inverse_kinematics(s.model, c);
  if (ik.status != IkStatus::ok) {
    finish(s, Phase::failed, Reason::correction_unreachable);
    return;
  }
  s.commanded = c;
  ++s.adjustments;
  s.waiting_for_measurement = false;
  start_correction(s, ik.theta, t);
}

void begin_cycle(ControllerState& s, const PoseFx& target, const IkFx* target_ik, uint32_t servo_period_us,
                 uint64_t t) noexcept {
  s.target = target;
  s.commanded = target;
  s.last_error = PoseFx{};
  s.adjustments = 0;
  for (AxisState& a : s.axis) pi_reset(a);
  s.halted = false;
  s.halt_reason = Reason::none;
  s.feedback_held = false;
  s.via_pending = false;
  s.best_error_q10 = -1;
  s.stalled_evaluations = 0;
  s.waiting_for_measurement = false;
  s.t_last_fresh_us = t;  // the watchdog's grace starts with the command
  if (!s.model.valid) return finish(s, Phase::failed, Reason::no_model);
  if (validate_params(s.params, servo_period_us) != ParamStatus::ok) {
    return finish(s, Phase::failed, Reason::invalid_params);
  }
  const IkFx ik = target_ik != nullptr ? *target_ik : inverse_kinematics(s.model, target);
  if (ik.status != IkStatus::ok) return finish(s, Phase::failed, Reason::target_unreachable);
  const Joints goal = motor_goal(s, ik.theta);
  // The side each drive ends on, for every movement of this cycle: the first movement's.
  for (unsigned i = 0; i < 3; ++i) {
    const int32_t d = bam_diff(goal[i], s.setpoint[i]);
    s.side[i] = d > 0 ? int8_t{1} : d < 0 ? int8_t{-1} : s.approach[i];
  }
  start_move(s, goal, t);  // step 2: the first movement
}

void halt(ControllerState& s, Reason why, uint64_t t) noexcept {
  s.halted = true;
  s.halt_reason = why;
  s.t_halted_us = t;
}

// After a hold (the drives disabled, stopped where they were) or a stall of the controller
// longer than the drives' own time-out: the setpoints start from the encoders, at rest, and the
// movement to the goal is planned again; its end settles again, since the stage stood still for
// an unknown time under an unknown disturbance. No setpoint steps: the first is where the
// drives are.
void replan_from_encoders(ControllerState& s, const Joints& encoder, uint64_t t) noexcept {
  if (!cycle_active(s.phase)) return;
  s.setpoint = encoder;
  start_move(s, s.goal, t);
}

// A fresh measurement after the watchdog's halt: resume, unless the feedback hold still lasts
// (its end re-plans).
void resume(ControllerState& s, const Joints& encoder, uint64_t t) noexcept {
  s.halted = false;
  s.halt_reason = Reason::none;
  if (!s.feedback_held) replan_from_encoders(s, encoder, t);
}

// The controller did not run for `gap` (more than two servo periods): see ControllerParams.
void ride_out_stall(ControllerState& s, const Joints& encoder, uint64_t gap, uint32_t servo_period_us,
                    uint64_t t) noexcept {
  const ControllerParams& params = s.params;
  if (gap > params.stall_limit_us) {
    s.setpoint = encoder;  // the drives held on their own, where they stood
    finish(s, Phase::failed, Reason::controller_stalled);
    return;
  }
  ++s.stalls;
  // The watchdogs count the time the controller ran: what it missed is not a measurement's or
  // the feedback's absence.
  const uint64_t missed = gap - servo_period_us;  // gap > 2 periods: no wrap
  s.t_last_fresh_us += missed;
  if (s.waiting_for_measurement) s.t_wait_start_us += missed;
  if (s.halted) s.t_halted_us += missed;
  if (s.feedback_held) s.t_feedback_held_us += missed;
  if (gap <= params.drive_hold_us) {
    // The drives went on following the last setpoint: the profile goes on from it.
    if (s.phase == Phase::moving) s.t_move_start_us += missed;
  } else if (!s.halted && !s.feedback_held) {
    replan_from_encoders(s, encoder, t);
  }
}

// The hold for lost feedback (only while a cycle is active): setpoints frozen until fresh
// readings come, then a new plan from them; fails after hold_give_up.
void watch_feedback(ControllerState& s, const Inputs& in, uint64_t t) noexcept {
  if (!cycle_active(s.phase)) {
    s.feedback_held = false;
    return;
  }
  const ControllerParams& params = s.params;
  if (!in.feedback_fresh) {
    if (!s.feedback_held) {
      s.feedback_held = true;
      s.t_feedback_held_us = t;
    } else if (params.hold_give_up_us != 0 && elapsed(t, s.t_feedback_held_us) > params.hold_give_up_us) {
      finish(s, Phase::failed, Reason::feedback_lost);
    }
  } else if (s.feedback_held) {
    s.feedback_held = false;
    if (!s.halted) replan_from_encoders(s, in.encoder, t);
  }
}

}  // namespace

namespace {

// Replacements of model and parameters: between cycles only.
void take_replacements(ControllerState& s, const Inputs& in, bool active, Outputs& out) noexcept {
  if (in.new_model != nullptr) {
    if (active) {
      out.model_update = ReplaceStatus::rejected_busy;
    } else {
      out.model_status = prepare_model(*in.new_model, s.model);
      out.model_update = out.model_status == ModelStatus::ok ? ReplaceStatus::accepted
                                                             : ReplaceStatus::rejected_invalid;
    }
  }
  if (in.new_params != nullptr) {
    if (active) {
      out.params_update = ReplaceStatus::rejected_busy;
    } else if (validate_params(*in.new_params, in.servo_period_us) != ParamStatus::ok) {
      out.params_update = ReplaceStatus::rejected_invalid;
    } else {
      s.params = *in.new_params;
      out.params_update = ReplaceStatus::accepted;
    }
  }
}

void take_command(ControllerState& s, const Command& c, uint32_t servo_period_us, uint64_t t) noexcept {
  if (c.kind == CommandKind::stop) {
    if (cycle_active(s.phase)) finish(s, Phase::idle, Reason::stopped);
  } else if (c.kind == CommandKind::move_to) {
    begin_cycle(s, c.target, c.target_ik, servo_period_us, t);
  }
}

// Measurement freshness and the watchdog (only while a cycle is active): halts on a stale or
// missing measurement, resumes on a fresh one, gives up after hold_give_up. Returns whether
// this step's measurement is fresh.
bool watch_measurements(ControllerState& s, const Inputs& in, uint64_t t) noexcept {
  const ControllerParams& params = s.params;
  bool fresh = false;
  if (in.has_measurement) {
    const bool future = in.measurement.t_capture_us > t;
    fresh = !future && !measurement_too_old(params.meas_max_age_us, elapsed(t, in.measurement.t_capture_us),
                                            in.frame_period_us);
    if (fresh) {
      s.t_last_fresh_us = t;
    } else if (cycle_active(s.phase) && !s.halted) {
      halt(s, Reason::stale_measurement, t);
    }
  }
  if (cycle_active(s.phase)) {
    const uint32_t timeout = frame_scaled_us(params.meas_timeout_us, kTimeoutTenthFrames, in.frame_period_us);
    if (s.halted && fresh) {
      resume(s, in.encoder, t);
    } else if (!s.halted && timeout != 0 && elapsed(t, s.t_last_fresh_us) > timeout) {
      halt(s, Reason::no_measurement, t);
    } else if (s.halted && params.hold_give_up_us != 0 && elapsed(t, s.t_halted_us) > params.hold_give_up_us) {
      // No measurement came back: the cycle ends where the stage stands, saying why.
      finish(s, Phase::failed, s.halt_reason);
    }
  }
  // The wait for an evaluation after a movement, however often halts and re-plans came between:
  // bounded, so a camera whose measurements never serve ends the cycle with the reason.
  const uint32_t wait_limit =
      frame_scaled_us(params.hold_give_up_us, kMeasureWaitTenthFrames, in.frame_period_us);
  if (cycle_active(s.phase) && s.waiting_for_measurement && wait_limit != 0 &&
      elapsed(t, s.t_wait_start_us) > wait_limit) {
    finish(s, Phase::failed, s.halted ? s.halt_reason : Reason::no_measurement);
  }
  return fresh;
}

// The drives must follow: beyond the limit, stop where the setpoint is.
void check_following(ControllerState& s, const Joints& encoder) noexcept {
  for (unsigned i = 0; i < 3; ++i) {
    if (abs_sat_i32(bam_diff(encoder[i], s.setpoint[i])) > s.params.max_following_error_bam) {
      finish(s, Phase::failed, Reason::following_error);
      return;
    }
  }
}

// Along the profile; at its end, settle.
void advance_move(ControllerState& s, uint64_t t) noexcept {
  const int64_t tau = static_cast<int64_t>(elapsed(t, s.t_move_start_us) > uint64_t{kMaxMoveUs}
                                               ? uint64_t{kMaxMoveUs}
                                               : elapsed(t, s.t_move_start_us));
  s.setpoint = sample_profile(s.profile, tau);
  if (tau >= s.profile.t_total_us) {
    s.setpoint = s.goal;
    if (s.via_pending) {  // the first leg of a two-leg correction: on to the final goal
      s.via_pending = false;
      start_move(s, s.final_goal, t);
      return;
    }
    s.phase = Phase::settling;
    s.t_settle_start_us = t;
  }
}

// Settled when every encoder is within tolerance of its setpoint for settle_time.
void advance_settling(ControllerState& s, const Joints& encoder, uint64_t t) noexcept {
  const ControllerParams& params = s.params;
  bool close = true;
  for (unsigned i = 0; i < 3; ++i) {
    close = close && abs_sat_i32(bam_diff(encoder[i], s.setpoint[i])) <= params.settle_tolerance_bam;
  }
  const uint64_t waited = elapsed(t, s.t_settle_start_us);
  if (close && waited >= params.settle_time_us) {
    s.phase = Phase::measuring;
    s.t_settled_us = t;
    if (!s.waiting_for_measurement) {
      s.waiting_for_measurement = true;
      s.t_wait_start_us = t;
    }
  } else if (waited > params.settle_timeout_us) {
    finish(s, Phase::failed, Reason::settle_timeout);
  }
}

void report(const ControllerState& s, Outputs& out) noexcept {
  out.setpoint = s.setpoint;
  out.phase = s.phase;
  out.reason = s.reason;
  out.enabled = s.enabled;
  out.halted = s.halted || s.feedback_held;
  out.halt_reason = s.feedback_held ? Reason::feedback_lost : s.halt_reason;
  out.adjustments = s.adjustments;
  out.target = s.target;
  out.commanded = s.commanded;
  out.last_error = s.last_error;
}

}  // namespace

Outputs step(ControllerState& s, const Inputs& in) noexcept {
  Outputs out;
  const uint64_t t = in.t_us > s.t_prev_us ? in.t_us : s.t_prev_us;  // never backwards
  const uint64_t gap = s.initialized ? t - s.t_prev_us : 0;
  s.t_prev_us = t;
  if (!s.initialized) {
    s.setpoint = in.encoder;  // no jump at start-up
    s.goal = in.encoder;
    s.initialized = true;
  }
  if (cycle_active(s.phase) && gap > longest_running_gap_us(in.servo_period_us)) {
    ride_out_stall(s, in.encoder, gap, in.servo_period_us, t);
  }
  take_replacements(s, in, cycle_active(s.phase), out);
  take_command(s, in.command, in.servo_period_us, t);
  watch_feedback(s, in, t);
  const bool fresh = watch_measurements(s, in, t);
  const bool held = s.halted || s.feedback_held;
  if (cycle_active(s.phase) && !held) check_following(s, in.encoder);
  if (!held) {
    switch (s.phase) {
      case Phase::moving: advance_move(s, t); break;
      case Phase::settling: advance_settling(s, in.encoder, t); break;
      case Phase::measuring:
        // Step 3 needs a frame exposed after the stage settled: earlier ones show it moving.
        if (fresh && in.measurement.t_capture_us >= s.t_settled_us) evaluate(s, in.measurement, t, out);
        break;
      case Phase::idle:
      case Phase::converged:
      case Phase::failed:
        break;
    }
  }
  // The drives are enabled while the feedback is fresh and nothing holds. Enabled again outside
  // a cycle (after a hold that ended the cycle, or feedback that came back), they stand where
  // they stopped, not at the frozen setpoint: the setpoint goes there, so that nothing moves.
  // (Within a cycle the end of a hold plans again from the encoders.)
  const bool enable = in.feedback_fresh && !s.halted && !s.feedback_held;
  if (enable && !s.enabled && !cycle_active(s.phase)) {
    s.setpoint = in.encoder;
    s.goal = in.encoder;
  }
  s.enabled = enable;
  report(s, out);
  return out;
}

}  // namespace rrr::core

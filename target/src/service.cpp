#include "rrr/core/service.hpp"

#include "rrr/core/units.hpp"

namespace rrr::core {
namespace {

using StatusMsg = msg::ControllerStatus;
using MoveMsg = msg::MoveRequest;

int32_t add_count(int32_t counter, uint32_t n) noexcept {
  return sat_i32(static_cast<int64_t>(counter) + static_cast<int64_t>(n));
}
int32_t link_count(uint32_t n) noexcept { return sat_i32(static_cast<int64_t>(n)); }

bool busy(const ServiceState& s) noexcept { return cycle_active(s.out.phase); }

void note_refusal(ServiceState& s, const msg::MoveRequest& m, const Refusal& r) noexcept {
  s.move.refused_request_id = m.request_id;
  s.move.refusal = r;
  s.counters.requests_refused = add_count(s.counters.requests_refused, 1);
  s.status.forced = true;
}

// A new control model (after a calibration): converted here, checked by the core at the step.
void take_models(ServiceState& s, const ServiceConfig& cfg, const TickMessages& in) noexcept {
  for (size_t k = 0; k < in.n_models; ++k) {
    const msg::ControlModel& m = in.models[k];
    s.models.last_received_id = m.model_id;
    s.status.forced = true;
    if (model_from_msg(cfg.limits, m, s.pending.model)) {
      s.pending.model_waiting = true;
      s.pending.model_id = m.model_id;
    } else {
      s.models.last_result = StatusMsg::MODEL_OUT_OF_RANGE;
      s.counters.messages_dropped = add_count(s.counters.messages_dropped, 1);
    }
  }
}

// Move requests: abort, a repeat of the one being served, a refusal by a bound, or a new target
// that pre-empts the cycle in flight (stopped first, so that the new gains can be taken).
void take_moves(ServiceState& s, const ServiceConfig& cfg, const TickMessages& in, Inputs& step_in) noexcept {
  for (size_t k = 0; k < in.n_moves; ++k) {
    const msg::MoveRequest& m = in.moves[k];
    if (m.command == MoveMsg::COMMAND_ABORT) {
      step_in.command.kind = CommandKind::stop;
      continue;
    }
    // A repeat of the request being served (the sender retries over UDP) changes nothing.
    if (m.request_id != 0 && m.request_id == s.move.request_id && busy(s)) continue;
    const Refusal r = check_request(cfg.limits, s.core.model, m, &s.move.request_ik);
    if (r.refused()) {
      note_refusal(s, m, r);
      continue;
    }
    ControllerParams& params = s.pending.params;
    params = m.controller == MoveMsg::CONTROLLER_PI ? cfg.pi_params : cfg.fuzzy_params;
    if (m.tolerance_xy_nm > 0) {
      params.threshold_x_nm = m.tolerance_xy_nm;
      params.threshold_y_nm = m.tolerance_xy_nm;
      // Without a phi tolerance of its own, the xy one seen at the platform radius.
      params.threshold_phi_bam = phi_bam_for_length(m.tolerance_xy_nm, s.core.model);
    }
    if (m.tolerance_phi_nrad > 0) {
      params.threshold_phi_bam = units::bam_from_nrad_wrapping(m.tolerance_phi_nrad).signed_raw();
    }
    if (m.max_adjustments > 0) params.max_adjustments = static_cast<uint16_t>(m.max_adjustments);
    if (busy(s)) {
      Inputs stop = step_in;
      stop.command.kind = CommandKind::stop;
      stop.new_model = nullptr;
      s.out = step(s.core, stop);
    }
    step_in.new_params = &s.pending.params;
    step_in.command.kind = CommandKind::move_to;
    step_in.command.target = request_target(m);
    // The check's IK is the cycle's unless a new model enters this step before the command.
    step_in.command.target_ik = step_in.new_model == nullptr ? &s.move.request_ik : nullptr;
    s.move.request_id = m.request_id;
    s.move.have_first_error = false;
  }
}

// Measurements: every one that passes the gate enters the step (the newest is evaluated).
void take_poses(ServiceState& s, const ServiceConfig& cfg, const TickMessages& in, int64_t t_us,
                Inputs& step_in) noexcept {
  for (size_t k = 0; k < in.n_poses; ++k) {
    const msg::PoseMeasurement& m = in.poses[k];
    const PoseVerdict v = gate_pose(cfg.limits, s.poses.last_capture_us, m, t_us, s.core.params.meas_max_age_us,
                                    s.poses.cadence.period_us);
    if (v == PoseVerdict::take || v == PoseVerdict::stale) note_capture(s.poses.cadence, m.utime);
    switch (v) {
      case PoseVerdict::take:
        s.poses.last_capture_us = m.utime;
        step_in.has_measurement = true;
        step_in.measurement = measurement_from(m);
        break;
      case PoseVerdict::absurd: s.counters.messages_dropped = add_count(s.counters.messages_dropped, 1); break;
      case PoseVerdict::no_pose:
      case PoseVerdict::not_newer:
      case PoseVerdict::future:
      case PoseVerdict::stale:
        s.counters.measurements_rejected = add_count(s.counters.measurements_rejected, 1);
        break;
    }
  }
  step_in.frame_period_us = s.poses.cadence.period_us;
}

msg::ServoSetpoint servo_message(ServiceState& s, int64_t t_us, bool enabled) noexcept {
  msg::ServoSetpoint sp;
  sp.utime = t_us;
  sp.seq = ++s.servo_seq;
  for (size_t i = 0; i < 3; ++i) sp.theta_counts[i] = units::counts_from_bam(s.out.setpoint[i]);
  sp.enabled = enabled ? 1 : 0;
  sp.measurement_utime = s.poses.last_used_capture_us;
  return sp;
}

int8_t current_reason(const ServiceState& s) noexcept {
  return reason_code(s.out.halted ? s.out.halt_reason : s.out.reason);
}

// The status is due on a change the caller saw (`changed`), when forced (a refusal, a model) or
// when its period has passed since the last one; sent, it counts and the next is a period away.
void report_status_if_due(ServiceState& s, const ServiceConfig& cfg, int64_t t_us, const LinkCounters& link,
                          bool changed, ServiceOutputs& o) noexcept {
  if (changed || s.status.forced || t_us >= s.status.next_due_us) {
    ++s.status.seq;
    o.status = service_status(s, cfg, t_us, link);
    o.has_status = true;
    s.status.next_due_us = units::add_us_sat(t_us, cfg.status_period_us);
  }
  s.status.forced = false;
}

}  // namespace

ServiceConfig default_service_config(const ModelFx& model) noexcept {
  ServiceConfig c;
  c.initial_model = model;
  PreparedModel pm;
  prepare_model(model, pm);
  c.fuzzy_params = default_params(pm);
  c.fuzzy_params.mode = PiMode::fuzzy;
  // Fuzzy-adaptive PI on the correction loop (incremental form, see CorrectionForm): Kp0 = 1
  // is one Newton step on the pose error, Ki0 = 0 leaves the integral to the rules
  // (Ki = max(0, dKi)), and output factors of 1/16 keep the adaptation to +-0.0625. Chosen by a
  // sweep of the experiment over (Kp0, Ki0, factor): (1, 1, 1/4) needs up to 4 adjustments,
  // (1, 0, 1/4) 3, (1, 0, 1/8) 2.25 on average, (1, 0, 1/16) 2.05 (docs/experiment.md, "Tuning").
  for (AxisGains& a : c.fuzzy_params.axis) {
    a.kp0 = Q16::from_int(1);
    a.ki0 = Q16::from_int(0);
    a.dkp_range = Q16::ratio(1, 16);
    a.dki_range = Q16::ratio(1, 16);
  }
  c.pi_params = default_params(pm);
  c.pi_params.mode = PiMode::conventional;
  for (AxisGains& a : c.pi_params.axis) {
    a.kp0 = Q16::from_int(1);
    a.ki0 = Q16::from_int(1);
  }
  return c;
}

ParamStatus validate_config(const ServiceConfig& cfg) noexcept {
  const ParamStatus fuzzy = validate_params(cfg.fuzzy_params, cfg.servo_period_us);
  return fuzzy != ParamStatus::ok ? fuzzy : validate_params(cfg.pi_params, cfg.servo_period_us);
}

void service_init(ServiceState& s, const ServiceConfig& cfg) noexcept {
  s = ServiceState{};
  PreparedModel pm;
  prepare_model(cfg.initial_model, pm);
  init(s.core, pm, cfg.fuzzy_params);
}

ServiceOutputs service_tick(ServiceState& s, const ServiceConfig& cfg, int64_t t_given_us, const TickMessages& in,
                            const LinkCounters& link) noexcept {
  const int64_t t_us = t_given_us > s.t_last_us ? t_given_us : s.t_last_us;
  const uint64_t gap_us = s.t_last_us == INT64_MIN ? 0 : units::age_us(t_us, s.t_last_us);
  s.t_last_us = t_us;
  ServiceOutputs o;
  s.counters.messages_dropped = add_count(s.counters.messages_dropped, in.undecodable);
  s.counters.inbox_overflows = add_count(s.counters.inbox_overflows, in.overflowed);

  // Encoder feedback: the newest reading, in sequence within one boot of the drives; the wait
  // for it counts the time this controller ran, not a stall of its own.
  feedback_wait(s.feedback, gap_us, cfg.servo_period_us);
  if (gap_us > s.core.params.drive_hold_us) feedback_after_stall(cfg.limits, s.feedback, gap_us);
  for (size_t k = 0; k < in.n_encoders; ++k) {
    if (!take_feedback(s.feedback, in.encoders[k], t_us)) {
      s.counters.encoder_readings_rejected = add_count(s.counters.encoder_readings_rejected, 1);
    }
  }
  if (!s.feedback.have) {
    // Nothing to act on: without encoders the controller neither moves nor claims a position.
    // A model waits for the first step; requests and measurements are refused.
    ServiceCounters& counts = s.counters;
    const uint32_t moves = static_cast<uint32_t>(in.n_moves), poses = static_cast<uint32_t>(in.n_poses);
    counts.requests_without_feedback = add_count(counts.requests_without_feedback, moves);
    counts.measurements_rejected = add_count(counts.measurements_rejected, poses);
    take_models(s, cfg, in);
    report_status_if_due(s, cfg, t_us, link, false, o);
    return o;
  }

  Inputs step_in;
  step_in.t_us = static_cast<uint64_t>(t_us < 0 ? 0 : t_us);
  step_in.servo_period_us = cfg.servo_period_us;
  step_in.encoder = s.feedback.encoder;
  const bool fresh = feedback_fresh(cfg.limits, s.feedback);
  take_models(s, cfg, in);
  if (s.pending.model_waiting) {   // this tick's, or one that came before the first feedback
    step_in.new_model = &s.pending.model;
    s.pending.model_waiting = false;
  }
  take_moves(s, cfg, in, step_in);
  take_poses(s, cfg, in, t_us, step_in);
  // Lost feedback: the cycle holds (the drives disabled, holding on their own) and goes on
  // from the encoders when readings come again, or fails after the hold limit.
  step_in.feedback_fresh = fresh;
  s.feedback_lost = !fresh;

  const uint16_t adj_before = s.out.adjustments;
  s.out = step(s.core, step_in);
  switch (s.out.model_update) {
    case ReplaceStatus::none: break;
    case ReplaceStatus::accepted:
      s.models.in_use_id = s.pending.model_id;
      s.models.last_result = StatusMsg::MODEL_ACCEPTED;
      break;
    case ReplaceStatus::rejected_busy: s.models.last_result = StatusMsg::MODEL_BUSY; break;
    case ReplaceStatus::rejected_invalid: s.models.last_result = StatusMsg::MODEL_INVALID; break;
  }
  // Every accepted measurement enters the step: this setpoint is the first computed with it.
  if (step_in.has_measurement) {
    s.poses.last_used_capture_us = static_cast<int64_t>(step_in.measurement.t_capture_us);
  }
  if (s.out.evaluated && adj_before == 0 && s.out.adjustments <= 1 && !s.move.have_first_error) {
    s.move.first_error = s.out.last_error;
    s.move.have_first_error = true;
  }

  o.servo = servo_message(s, t_us, s.out.enabled);
  o.has_servo = true;
  o.busy = busy(s);

  const int8_t reason = current_reason(s);
  const bool changed = s.out.phase != s.status.last_phase || s.out.adjustments != s.status.last_adjustments ||
                       reason != s.status.last_reason;
  report_status_if_due(s, cfg, t_us, link, changed, o);
  s.status.last_phase = s.out.phase;
  s.status.last_adjustments = s.out.adjustments;
  s.status.last_reason = reason;
  return o;
}

msg::ControllerStatus service_status(const ServiceState& s, const ServiceConfig& cfg, int64_t t_us,
                                     const LinkCounters& link) noexcept {
  msg::ControllerStatus st;
  st.utime = t_us;
  st.seq = s.status.seq;
  st.boot_id = cfg.boot_id;
  st.request_id = s.move.request_id;
  st.state = s.feedback.have ? state_code(s.out.phase, s.out.halted) : StatusMsg::STATE_HOLD;
  // A failed cycle keeps the reason it failed for (a stall's end, say, also finds the feedback
  // not yet current); otherwise lost feedback is what the drives are waiting for.
  st.stop_reason =
      s.feedback_lost && s.out.phase != Phase::failed ? StatusMsg::REASON_FEEDBACK_LOST : current_reason(s);
  st.adjustments = static_cast<int16_t>(s.out.adjustments);
  st.error_x_nm = s.out.last_error.x_nm;
  st.error_y_nm = s.out.last_error.y_nm;
  st.error_phi_nrad = units::nrad_from_bam_sat(s.out.last_error.phi_bam);
  st.first_move_error_x_nm = s.move.first_error.x_nm;
  st.first_move_error_y_nm = s.move.first_error.y_nm;
  for (size_t i = 0; i < 3; ++i) {
    st.kp_q16[i] = s.core.axis[i].kp.raw();
    st.ki_q16[i] = s.core.axis[i].ki.raw();
    st.theta_cmd_counts[i] = units::counts_from_bam(s.out.setpoint[i]);
  }
  st.last_measurement_utime = s.poses.last_capture_us == INT64_MIN ? 0 : s.poses.last_capture_us;
  st.measurements_rejected = s.counters.measurements_rejected;
  st.messages_dropped = s.counters.messages_dropped;
  st.refused_request_id = s.move.refused_request_id;
  st.refused_reason = s.move.refusal.reason;
  st.refused_chain = s.move.refusal.chain;
  st.refused_limit = s.move.refusal.limit;
  st.refused_value = s.move.refusal.value;
  st.model_id = s.models.in_use_id;
  st.last_model_id = s.models.last_received_id;
  st.last_model_result = s.models.last_result;
  st.requests_refused = s.counters.requests_refused;
  st.requests_without_feedback = s.counters.requests_without_feedback;
  st.encoder_readings_rejected = s.counters.encoder_readings_rejected;
  st.inbox_overflows = s.counters.inbox_overflows;
  st.link_crc_errors = link_count(link.crc_errors);
  st.link_framing_errors = link_count(link.framing_errors);
  st.link_overruns = link_count(link.overruns);
  return st;
}

}  // namespace rrr::core

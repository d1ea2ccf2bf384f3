#include "rrr/controller/controller_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "rrr/core/host_convert.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr_msgs/servo_setpoint_t.hpp"
#include "rrr_msgs/sim_ack_t.hpp"

namespace rrr::controller {
namespace {

using core::Bam32;

constexpr int64_t kMaxPoseNm = 500000000;     // 0.5 m
constexpr int64_t kMaxPhiNrad = 1600000000;   // 1.6 rad

// nrad -> bam with integer arithmetic only (the MCU shell does the same): bam = nrad * 2^32 /
// (2 pi 1e9), with 2^32 / (2 pi) = kBamPerRad rounded; |nrad| <= 1e10 keeps the product in int64.
int32_t bam_from_nrad(int64_t nrad) {
  const int64_t bam = core::div_round(core::mul_sat_i64(nrad, core::kBamPerRad), 1000000000);
  return static_cast<int32_t>(static_cast<uint32_t>(static_cast<uint64_t>(bam)));
}

int32_t nrad_from_bam(int32_t bam) {
  return static_cast<int32_t>(core::div_round(static_cast<int64_t>(bam) * 1000000000, core::kBamPerRad));
}

// now - then for then <= now, exact for any int64 pair (a forged stamp cannot overflow it).
uint64_t age_us(int64_t now, int64_t then) {
  return static_cast<uint64_t>(now) - static_cast<uint64_t>(then);
}

Bam32 bam_from_counts(int32_t counts) {
  return Bam32(static_cast<uint32_t>(counts) << 8);  // 2^24 counts per turn, 2^32 bam
}

// Nearest encoder count; +2^23 and -2^23 are the same angle, which the drive knows.
int32_t counts_from_bam(Bam32 a) { return static_cast<int32_t>(core::rshift_round(a.signed_raw(), 8)); }

int8_t state_code(core::Phase p, bool halted) {
  using S = rrr_msgs::controller_status_t;
  if (halted) return S::STATE_HOLD;
  switch (p) {
    case core::Phase::idle: return S::STATE_IDLE;
    case core::Phase::moving: return S::STATE_MOVING;
    case core::Phase::settling: return S::STATE_SETTLING;
    case core::Phase::measuring: return S::STATE_MEASURING;
    case core::Phase::converged: return S::STATE_CONVERGED;
    case core::Phase::failed: return S::STATE_FAILED;
  }
  return S::STATE_FAILED;
}

int8_t reason_code(core::Reason r) {
  using S = rrr_msgs::controller_status_t;
  using R = core::Reason;
  switch (r) {
    case R::none: return S::REASON_NONE;
    case R::converged: return S::REASON_CONVERGED;
    case R::max_adjustments: return S::REASON_MAX_ADJUSTMENTS;
    case R::target_unreachable:
    case R::correction_unreachable: return S::REASON_UNREACHABLE;
    case R::stale_measurement: return S::REASON_MEASUREMENT_STALE;
    case R::no_measurement: return S::REASON_NO_POSE;
    case R::stopped: return S::REASON_ABORTED;
    case R::implausible_error:
    case R::move_too_long:
    case R::invalid_params:
    case R::no_model: return S::REASON_BAD_REQUEST;
    case R::settle_timeout: return S::REASON_SETTLE_TIMEOUT;
    case R::following_error: return S::REASON_FOLLOWING_ERROR;
  }
  return S::REASON_BAD_REQUEST;
}

bool model_from_msg(const rrr_msgs::control_model_t& m, core::ModelFx& out) {
  for (int i = 0; i < 3; ++i) {
    if (std::llabs(m.alpha_nrad[i]) > 10000000000LL || std::llabs(m.beta_nrad[i]) > 10000000000LL ||
        std::llabs(m.zero_offset_nrad[i]) > 10000000000LL) {
      return false;
    }
    core::ChainFx& c = out.chains[i];
    c.a_nm = m.a_nm[i];
    c.b_nm = m.b_nm[i];
    c.h_nm = m.h_nm[i];
    c.d_nm = m.d_nm[i];
    c.alpha = Bam32(static_cast<uint32_t>(bam_from_nrad(m.alpha_nrad[i])));
    c.beta = Bam32(static_cast<uint32_t>(bam_from_nrad(m.beta_nrad[i])));
    c.zero_offset = Bam32(static_cast<uint32_t>(bam_from_nrad(m.zero_offset_nrad[i])));
    c.elbow = m.elbow[i];
  }
  return true;  // lengths and elbows are the core's to check (prepare_model)
}

}  // namespace

ControllerNodeParams default_node_params(const core::ModelFx& model) {
  ControllerNodeParams p;
  p.initial_model = model;
  core::PreparedModel pm;
  core::prepare_model(model, pm);
  p.fuzzy_params = core::default_params(pm);
  p.fuzzy_params.mode = core::PiMode::fuzzy;
  // Fuzzy-adaptive PI on the correction loop (incremental form, see core::CorrectionForm):
  // Kp0 = 1 is one Newton step on the pose error, Ki0 = 0 leaves the integral to the rules
  // (Ki = max(0, dKi)), and output factors of 1/16 keep the adaptation to +-0.0625. Chosen by a
  // sweep of the experiment over (Kp0, Ki0, factor): (1, 1, 1/4) needs up to 4 adjustments,
  // (1, 0, 1/4) 3, (1, 0, 1/8) 2.25 on average, (1, 0, 1/16) 2.05 (README, "Tuning").
  for (auto& a : p.fuzzy_params.axis) {
    a.kp0 = core::Q16::from_int(1);
    a.ki0 = core::Q16::from_int(0);
    a.dkp_range = core::Q16::ratio(1, 16);
    a.dki_range = core::Q16::ratio(1, 16);
  }
  p.pi_params = core::default_params(pm);
  p.pi_params.mode = core::PiMode::conventional;
  // Motion stops within three camera periods (30 fps) of the last fresh measurement: 90 ms
  // after it arrived, i.e. two missed frames plus the capture-to-arrival latency.
  for (core::ControllerParams* c : {&p.fuzzy_params, &p.pi_params}) c->meas_timeout_us = 90000;
  for (auto& a : p.pi_params.axis) {
    a.kp0 = core::Q16::from_int(1);
    a.ki0 = core::Q16::from_int(1);
  }
  return p;
}

ControllerNode::ControllerNode(lcm::LCM& lcm, const ControllerNodeParams& p)
    : lcm_(lcm),
      p_(p),
      enc_(lcm, channels::kEncoder, 64),
      pose_(lcm, channels::kPose, 64),
      move_(lcm, channels::kMove, 16),
      model_(lcm, channels::kModel, 4) {
  core::PreparedModel pm;
  core::prepare_model(p.initial_model, pm);
  core::init(st_, pm, p.fuzzy_params);
  model_double_ = core::host::to_double(p.initial_model);
}

void ControllerNode::note_refusal(int32_t request_id, int8_t reason, int8_t limit, int8_t chain, int32_t value) {
  refused_request_id_ = request_id;
  refused_reason_ = reason;
  refused_limit_ = limit;
  refused_chain_ = chain;
  refused_value_ = value;
  ++rejected_;
  force_status_ = true;
}

bool ControllerNode::refuse(const rrr_msgs::move_request_t& m, const core::PoseFx& target) {
  using S = rrr_msgs::controller_status_t;
  using M = rrr_msgs::move_request_t;
  if (m.command != M::COMMAND_MOVE || (m.controller != M::CONTROLLER_FUZZY_PI && m.controller != M::CONTROLLER_PI)) {
    note_refusal(m.request_id, S::REASON_BAD_REQUEST, S::LIMIT_COMMAND, 0, m.command);
    return true;
  }
  // Zero asks for the default; anything else must be a sane tolerance or limit.
  if (m.tolerance_xy_nm < 0 || m.tolerance_xy_nm > p_.max_tolerance_xy_nm) {
    note_refusal(m.request_id, S::REASON_BAD_REQUEST, S::LIMIT_TOLERANCE, 0, m.tolerance_xy_nm);
    return true;
  }
  if (m.tolerance_phi_nrad < 0 || m.tolerance_phi_nrad > p_.max_tolerance_phi_nrad) {
    note_refusal(m.request_id, S::REASON_BAD_REQUEST, S::LIMIT_TOLERANCE, 0, m.tolerance_phi_nrad);
    return true;
  }
  if (m.max_adjustments < 0 || m.max_adjustments > p_.max_adjustments_limit) {
    note_refusal(m.request_id, S::REASON_BAD_REQUEST, S::LIMIT_ADJUSTMENTS, 0, m.max_adjustments);
    return true;
  }
  // Reach, in the core's own fixed-point IK: what the cycle would compute.
  const core::IkFx ik = core::inverse_kinematics(st_.model, target);
  if (ik.status != core::IkStatus::ok) {
    note_refusal(m.request_id, S::REASON_UNREACHABLE, S::LIMIT_REACH, ik.chain, 0);
    return true;
  }
  // Conditioning, with the same model in double: a chain nearly stretched or folded (serial
  // singularity: the elbow sine), then the homogeneous Jacobian's condition number (either kind).
  int worst = 0;
  double worst_sine = 2;
  for (int i = 0; i < 3; ++i) {
    const double sine = std::abs(static_cast<double>(ik.elbow_nm[i])) / static_cast<double>(st_.model.chains[i].a_nm);
    if (sine < worst_sine) {
      worst_sine = sine;
      worst = i + 1;
    }
  }
  if (worst_sine < p_.min_elbow_sine) {
    note_refusal(m.request_id, S::REASON_SINGULAR, S::LIMIT_ELBOW, static_cast<int8_t>(worst),
                 static_cast<int32_t>(std::lround(worst_sine * 1000)));
    return true;
  }
  const rrr::IkResult r = rrr::inverse_kinematics(model_double_, core::host::to_double(target));
  const double cond = r.status == rrr::IkStatus::unreachable ? INFINITY : r.condition;
  if (!(cond <= p_.max_condition)) {
    note_refusal(m.request_id, S::REASON_SINGULAR, S::LIMIT_CONDITION, 0,
                 std::isfinite(cond) ? static_cast<int32_t>(std::min(cond * 1000, 2.0e9)) : INT32_MAX);
    return true;
  }
  return false;
}

int8_t ControllerNode::id() const { return rrr_msgs::sim_ack_t::NODE_CONTROLLER; }

bool ControllerNode::busy() const {
  return out_.phase == core::Phase::moving || out_.phase == core::Phase::settling ||
         out_.phase == core::Phase::measuring;
}

void ControllerNode::tick(int64_t t_us) {
  core::Inputs in;
  in.t_us = static_cast<uint64_t>(t_us < 0 ? 0 : t_us);

  // Encoder feedback: the newest valid reading, in sequence.
  enc_.take_before(t_us, [&](const rrr_msgs::encoder_feedback_t& m) {
    if (have_feedback_ && m.boot_id == feedback_boot_id_ && m.seq <= last_feedback_seq_) {
      ++rejected_;
      return;
    }
    feedback_boot_id_ = m.boot_id;
    last_feedback_seq_ = m.seq;
    last_feedback_us_ = t_us;
    for (int i = 0; i < 3; ++i) encoder_[i] = bam_from_counts(m.theta_counts[i]);
    have_feedback_ = true;
  });
  if (!have_feedback_) {
    // Nothing to act on: without encoders the controller neither moves nor claims a position.
    move_.take_before(t_us, [&](const rrr_msgs::move_request_t&) { ++rejected_; });
    if (t_us >= next_status_us_) publish_status(t_us);
    return;
  }
  in.encoder = encoder_;
  const bool feedback_fresh = (t_us - last_feedback_us_) <= p_.feedback_timeout_us;

  // A new control model (after a calibration): converted here, checked by the core.
  model_.take_before(t_us, [&](const rrr_msgs::control_model_t& m) {
    last_model_id_ = m.model_id;
    force_status_ = true;
    if (model_from_msg(m, pending_model_)) {
      in.new_model = &pending_model_;
      pending_model_id_ = m.model_id;
    } else {
      last_model_result_ = rrr_msgs::controller_status_t::MODEL_OUT_OF_RANGE;
      ++dropped_;
    }
  });

  move_.take_before(t_us, [&](const rrr_msgs::move_request_t& m) {
    using M = rrr_msgs::move_request_t;
    if (m.command == M::COMMAND_ABORT) {
      in.command.kind = core::CommandKind::stop;
      return;
    }
    // A repeat of the request being served (the sender retries over UDP) changes nothing.
    if (m.request_id != 0 && m.request_id == request_id_ && busy()) return;
    // A request that breaks a bound is refused here, before it can end the cycle in flight.
    const core::PoseFx target{m.x_nm, m.y_nm, bam_from_nrad(m.phi_nrad)};
    if (refuse(m, target)) return;
    pending_params_ = m.controller == M::CONTROLLER_PI ? p_.pi_params : p_.fuzzy_params;
    if (m.tolerance_xy_nm > 0) {
      pending_params_.threshold_x_nm = m.tolerance_xy_nm;
      pending_params_.threshold_y_nm = m.tolerance_xy_nm;
    }
    if (m.tolerance_phi_nrad > 0) pending_params_.threshold_phi_bam = bam_from_nrad(m.tolerance_phi_nrad);
    if (m.max_adjustments > 0) pending_params_.max_adjustments = static_cast<uint16_t>(m.max_adjustments);
    // A new target ends the cycle in flight first, so the new gains can be taken.
    if (busy()) {
      core::Inputs stop = in;
      stop.command.kind = core::CommandKind::stop;
      stop.new_model = nullptr;
      out_ = core::step(st_, stop);
    }
    in.new_params = &pending_params_;
    in.command.kind = core::CommandKind::move_to;
    in.command.target = target;
    request_id_ = m.request_id;
    have_first_error_ = false;
  });

  // Measurements: newest first-class one; stale, repeated and out-of-order ones are refused.
  pose_.take_before(t_us, [&](const rrr_msgs::pose_measurement_t& m) {
    using P = rrr_msgs::pose_measurement_t;
    // Absurd values are not a stage error but a bad or forged message: a pose outside any
    // workspace (|x|, |y| > 0.5 m, |phi| > 1.6 rad), a negative uncertainty, a 3-marker pose
    // from fewer markers.
    const bool absurd = std::llabs(m.x_nm) > kMaxPoseNm || std::llabs(m.y_nm) > kMaxPoseNm ||
                        std::llabs(m.phi_nrad) > kMaxPhiNrad || m.sigma_x_nm < 0 || m.sigma_y_nm < 0 ||
                        m.sigma_phi_nrad < 0 || (m.status == P::STATUS_OK && m.markers < 3) ||
                        (m.status == P::STATUS_TWO_MARKERS && m.markers < 2);
    if (absurd) {
      ++dropped_;
      return;
    }
    if (m.status == P::STATUS_NO_POSE || (m.status != P::STATUS_OK && m.status != P::STATUS_TWO_MARKERS) ||
        m.utime <= last_pose_capture_us_ || m.utime > t_us || age_us(t_us, m.utime) > static_cast<uint64_t>(p_.meas_max_age_us)) {
      // Order by capture stamp, not by sequence number: a restarted vision service counts
      // from 1 again, but its frames are newer.
      ++rejected_;
      return;
    }
    last_pose_seq_ = m.seq;
    last_pose_capture_us_ = m.utime;
    in.has_measurement = true;
    in.measurement.pose = core::PoseFx{m.x_nm, m.y_nm, bam_from_nrad(m.phi_nrad)};
    in.measurement.t_capture_us = static_cast<uint64_t>(m.utime);
  });

  // Lost feedback: stop the cycle; the drives hold on their own.
  if (!feedback_fresh && busy()) in.command.kind = core::CommandKind::stop;
  feedback_lost_ = !feedback_fresh;

  const uint16_t adj_before = out_.adjustments;
  out_ = core::step(st_, in);
  using S = rrr_msgs::controller_status_t;
  switch (out_.model_update) {
    case core::ReplaceStatus::none: break;
    case core::ReplaceStatus::accepted:
      model_double_ = core::host::to_double(pending_model_);
      model_id_ = pending_model_id_;
      last_model_result_ = S::MODEL_ACCEPTED;
      break;
    case core::ReplaceStatus::rejected_busy: last_model_result_ = S::MODEL_BUSY; break;
    case core::ReplaceStatus::rejected_invalid: last_model_result_ = S::MODEL_INVALID; break;
  }
  // Every accepted measurement enters the step (the watchdog's freshness, the evaluation when
  // one is due): this setpoint is the first computed with it.
  if (in.has_measurement) last_used_capture_us_ = static_cast<int64_t>(in.measurement.t_capture_us);
  if (out_.evaluated && adj_before == 0 && out_.adjustments <= 1 && !have_first_error_) {
    first_error_ = out_.last_error;
    have_first_error_ = true;
  }

  rrr_msgs::servo_setpoint_t sp{};
  sp.utime = t_us;
  sp.seq = ++seq_;
  for (int i = 0; i < 3; ++i) sp.theta_counts[i] = counts_from_bam(out_.setpoint[i]);
  sp.enabled = (feedback_fresh && !out_.halted) ? 1 : 0;
  sp.measurement_utime = last_used_capture_us_;
  lcm_.publish(channels::kServo, &sp);

  const int8_t reason = reason_code(out_.halted ? out_.halt_reason : out_.reason);
  const bool changed = out_.phase != last_phase_ || out_.adjustments != last_adjustments_ ||
                       reason != last_reason_;
  if (changed || force_status_ || t_us >= next_status_us_) publish_status(t_us);
  force_status_ = false;
  last_phase_ = out_.phase;
  last_adjustments_ = out_.adjustments;
  last_reason_ = reason;
}

void ControllerNode::publish_status(int64_t t_us) {
  next_status_us_ = t_us + p_.status_period_us;
  rrr_msgs::controller_status_t& s = status_;
  s.utime = t_us;
  s.seq = ++status_seq_;
  s.boot_id = p_.boot_id;
  s.request_id = request_id_;
  s.state = have_feedback_ ? state_code(out_.phase, out_.halted) : rrr_msgs::controller_status_t::STATE_HOLD;
  s.stop_reason = feedback_lost_ ? rrr_msgs::controller_status_t::REASON_FEEDBACK_LOST
                                 : reason_code(out_.halted ? out_.halt_reason : out_.reason);
  s.adjustments = static_cast<int16_t>(out_.adjustments);
  s.error_x_nm = out_.last_error.x_nm;
  s.error_y_nm = out_.last_error.y_nm;
  s.error_phi_nrad = nrad_from_bam(out_.last_error.phi_bam);
  s.first_move_error_x_nm = first_error_.x_nm;
  s.first_move_error_y_nm = first_error_.y_nm;
  for (int i = 0; i < 3; ++i) {
    s.kp_q16[i] = st_.axis[i].kp.raw();
    s.ki_q16[i] = st_.axis[i].ki.raw();
    s.theta_cmd_counts[i] = counts_from_bam(out_.setpoint[i]);
  }
  s.last_measurement_utime = last_pose_capture_us_ == INT64_MIN ? 0 : last_pose_capture_us_;
  s.measurements_rejected = rejected_;
  s.refused_request_id = refused_request_id_;
  s.refused_reason = refused_reason_;
  s.refused_chain = refused_chain_;
  s.refused_limit = refused_limit_;
  s.model_id = model_id_;
  s.last_model_id = last_model_id_;
  s.last_model_result = last_model_result_;
  s.refused_value = refused_value_;
  s.messages_dropped = dropped_ + static_cast<int32_t>(enc_.undecodable() + pose_.undecodable() +
                                                       move_.undecodable() + model_.undecodable());
  lcm_.publish(channels::kStatus, &s);
}

}  // namespace rrr::controller

#include "rrr/core/intake.hpp"

#include <cstddef>

#include "rrr/core/units.hpp"

namespace rrr::core {
namespace {

using StatusMsg = msg::ControllerStatus;
using MoveMsg = msg::MoveRequest;
using PoseMsg = msg::PoseMeasurement;

constexpr int64_t abs_i64(int64_t v) noexcept { return abs_sat_i64(v); }

Refusal refusal(int8_t reason, int8_t limit, int8_t chain, int32_t value) noexcept {
  Refusal r;
  r.reason = reason;
  r.limit = limit;
  r.chain = chain;
  r.value = value;
  return r;
}

}  // namespace

PoseFx request_target(const msg::MoveRequest& m) noexcept {
  return PoseFx{m.x_nm, m.y_nm, units::bam_from_nrad_wrapping(m.phi_nrad).signed_raw()};
}

Refusal check_request(const IntakeLimits& lim, const PreparedModel& model, const msg::MoveRequest& m,
                      IkFx* ik_out) noexcept {
  if (m.command != MoveMsg::COMMAND_MOVE ||
      (m.controller != MoveMsg::CONTROLLER_FUZZY_PI && m.controller != MoveMsg::CONTROLLER_PI)) {
    return refusal(StatusMsg::REASON_BAD_REQUEST, StatusMsg::LIMIT_COMMAND, 0, m.command);
  }
  // Zero asks for the default; anything else must be a sane tolerance or limit.
  if (m.tolerance_xy_nm < 0 || m.tolerance_xy_nm > lim.max_tolerance_xy_nm) {
    return refusal(StatusMsg::REASON_BAD_REQUEST, StatusMsg::LIMIT_TOLERANCE, 0, m.tolerance_xy_nm);
  }
  if (m.tolerance_phi_nrad < 0 || m.tolerance_phi_nrad > lim.max_tolerance_phi_nrad) {
    return refusal(StatusMsg::REASON_BAD_REQUEST, StatusMsg::LIMIT_TOLERANCE, 0, m.tolerance_phi_nrad);
  }
  if (m.max_adjustments < 0 || m.max_adjustments > lim.max_adjustments_limit) {
    return refusal(StatusMsg::REASON_BAD_REQUEST, StatusMsg::LIMIT_ADJUSTMENTS, 0, m.max_adjustments);
  }
  // Reach, in the core's own IK: what the cycle would compute.
  const PoseFx target = request_target(m);
  const IkFx ik = inverse_kinematics(model, target);
  if (ik.status != IkStatus::ok) {
    return refusal(StatusMsg::REASON_UNREACHABLE, StatusMsg::LIMIT_REACH, ik.chain, 0);
  }
  if (ik_out != nullptr) *ik_out = ik;
  // A chain nearly stretched or folded (serial singularity): elbow sine = elbow height / a.
  // Compared as |e| * 1000 < min * a, exact in int64 (|e| <= a <= 2^29).
  int8_t worst = 0;
  int64_t worst_num = 0, worst_den = 1;   // the smallest |e| / a so far
  for (size_t i = 0; i < 3; ++i) {
    const int64_t e = abs_i64(ik.elbow_nm[i]);
    const int64_t a = model.chains[i].a_nm;
    if (worst == 0 || e * worst_den < worst_num * a) {
      worst = static_cast<int8_t>(i + 1);
      worst_num = e;
      worst_den = a;
    }
  }
  if (worst_num * 1000 < static_cast<int64_t>(lim.min_elbow_sine_milli) * worst_den) {
    return refusal(StatusMsg::REASON_SINGULAR, StatusMsg::LIMIT_ELBOW, worst,
                   static_cast<int32_t>(div_round(worst_num * 1000, worst_den)));
  }
  // The homogeneous Jacobian's condition number (a parallel singularity, or either kind).
  const int32_t cond = condition_milli(model, target, ik);
  if (cond > lim.max_condition_milli) {
    return refusal(StatusMsg::REASON_SINGULAR, StatusMsg::LIMIT_CONDITION, 0, cond);
  }
  return Refusal{};
}

PoseVerdict gate_pose(const IntakeLimits& lim, int64_t last_capture_us, const msg::PoseMeasurement& m,
                      int64_t now_us, uint32_t max_age_us, uint32_t frame_period_us) noexcept {
  // Absurd values are not a stage error but a bad or forged message: a pose outside any
  // workspace, a negative uncertainty, a 3-marker pose from fewer markers.
  const bool absurd = abs_i64(m.x_nm) > lim.max_pose_nm || abs_i64(m.y_nm) > lim.max_pose_nm ||
                      abs_i64(m.phi_nrad) > lim.max_pose_phi_nrad || m.sigma_x_nm < 0 || m.sigma_y_nm < 0 ||
                      m.sigma_phi_nrad < 0 || (m.status == PoseMsg::STATUS_OK && m.markers < 3) ||
                      (m.status == PoseMsg::STATUS_TWO_MARKERS && m.markers < 2);
  if (absurd) return PoseVerdict::absurd;
  if (m.status != PoseMsg::STATUS_OK && m.status != PoseMsg::STATUS_TWO_MARKERS) return PoseVerdict::no_pose;
  // Order by capture stamp, not by sequence number: a restarted vision service counts from 1
  // again, but its frames are newer.
  if (m.utime <= last_capture_us) return PoseVerdict::not_newer;
  if (m.utime > now_us) return PoseVerdict::future;
  if (measurement_too_old(max_age_us, units::age_us(now_us, m.utime), frame_period_us)) return PoseVerdict::stale;
  return PoseVerdict::take;
}

void note_capture(CameraCadence& c, int64_t capture_us) noexcept {
  if (c.last_capture_us != INT64_MIN && capture_us <= c.last_capture_us) return;
  const uint64_t interval = c.last_capture_us == INT64_MIN ? 0 : units::age_us(capture_us, c.last_capture_us);
  c.last_capture_us = capture_us;
  if (interval == 0 || interval > kMaxFramePeriodUs) return;
  c.interval_us[c.next] = static_cast<uint32_t>(interval);
  c.next = static_cast<uint8_t>((c.next + 1) % kCadenceIntervals);
  uint32_t smallest = 0;
  for (uint32_t v : c.interval_us) {
    if (v != 0 && (smallest == 0 || v < smallest)) smallest = v;
  }
  c.period_us = smallest;
}

Measurement measurement_from(const msg::PoseMeasurement& m) noexcept {
  Measurement r;
  r.pose = PoseFx{m.x_nm, m.y_nm, units::bam_from_nrad_wrapping(m.phi_nrad).signed_raw()};
  r.t_capture_us = static_cast<uint64_t>(m.utime);
  return r;
}

int64_t pose_published_us(const msg::PoseMeasurement& m) noexcept {
  return units::add_us_sat(m.utime, m.processing_us > 0 ? m.processing_us : 0);
}

bool take_feedback(FeedbackState& fb, const msg::EncoderFeedback& m, int64_t now_us) noexcept {
  const bool same_boot = fb.have && m.boot_id == fb.boot_id;
  if (same_boot && m.seq <= fb.seq) return false;
  if (!same_boot) fb.catch_up_us = INT64_MIN;
  if (!same_boot || m.utime > fb.drive_us) {
    fb.drive_us = m.utime;
    fb.waited_us = 0;
  }
  fb.have = true;
  fb.boot_id = m.boot_id;
  fb.seq = m.seq;
  fb.taken_at_us = now_us;
  for (size_t i = 0; i < 3; ++i) fb.encoder[i] = units::bam_from_counts_wrapping(m.theta_counts[i]);
  return true;
}

void feedback_wait(FeedbackState& fb, uint64_t gap_us, uint32_t servo_period_us) noexcept {
  const uint64_t cap = longest_running_gap_us(servo_period_us);  // < 2^33
  const int64_t step = static_cast<int64_t>(gap_us < cap ? gap_us : cap);
  fb.waited_us = units::add_us_sat(fb.waited_us, step);
}

void feedback_after_stall(const IntakeLimits& lim, FeedbackState& fb, uint64_t gap_us) noexcept {
  if (!fb.have) return;
  constexpr uint64_t kMaxGapUs = uint64_t{1} << 40;  // 12.7 days: no overflow below
  const uint64_t gap = gap_us < kMaxGapUs ? gap_us : kMaxGapUs;
  const uint64_t margin = (lim.stall_catch_up_margin_us > 0 ? static_cast<uint64_t>(lim.stall_catch_up_margin_us) : 0) + gap / 64;
  if (gap <= margin) return;
  const int64_t need = units::add_us_sat(fb.drive_us, static_cast<int64_t>(gap - margin));
  if (need > fb.catch_up_us) fb.catch_up_us = need;
}

bool feedback_fresh(const IntakeLimits& lim, const FeedbackState& fb) noexcept {
  return fb.have && fb.waited_us <= lim.feedback_timeout_us && fb.drive_us >= fb.catch_up_us;
}

bool model_from_msg(const IntakeLimits& lim, const msg::ControlModel& m, ModelFx& out) noexcept {
  for (size_t i = 0; i < 3; ++i) {
    if (abs_i64(m.alpha_nrad[i]) > lim.max_model_angle_nrad || abs_i64(m.beta_nrad[i]) > lim.max_model_angle_nrad ||
        abs_i64(m.zero_offset_nrad[i]) > lim.max_model_angle_nrad) {
      return false;
    }
    if (m.backlash_nrad[i] < 0 || m.backlash_nrad[i] > lim.max_model_backlash_nrad) return false;
  }
  for (size_t i = 0; i < 3; ++i) {
    ChainFx& c = out.chains[i];
    c.a_nm = m.a_nm[i];
    c.b_nm = m.b_nm[i];
    c.h_nm = m.h_nm[i];
    c.d_nm = m.d_nm[i];
    c.alpha = units::bam_from_nrad_wrapping(m.alpha_nrad[i]);
    c.beta = units::bam_from_nrad_wrapping(m.beta_nrad[i]);
    c.zero_offset = units::bam_from_nrad_wrapping(m.zero_offset_nrad[i]);
    c.elbow = m.elbow[i];
    c.backlash_bam = units::bam_from_nrad_wrapping(m.backlash_nrad[i]).signed_raw();
  }
  return true;  // lengths and elbows are prepare_model()'s to check
}

int8_t state_code(Phase p, bool halted) noexcept {
  if (halted) return StatusMsg::STATE_HOLD;
  switch (p) {
    case Phase::idle: return StatusMsg::STATE_IDLE;
    case Phase::moving: return StatusMsg::STATE_MOVING;
    case Phase::settling: return StatusMsg::STATE_SETTLING;
    case Phase::measuring: return StatusMsg::STATE_MEASURING;
    case Phase::converged: return StatusMsg::STATE_CONVERGED;
    case Phase::failed: return StatusMsg::STATE_FAILED;
  }
  return StatusMsg::STATE_FAILED;
}

int8_t reason_code(Reason r) noexcept {
  switch (r) {
    case Reason::none: return StatusMsg::REASON_NONE;
    case Reason::converged: return StatusMsg::REASON_CONVERGED;
    case Reason::max_adjustments: return StatusMsg::REASON_MAX_ADJUSTMENTS;
    case Reason::target_unreachable:
    case Reason::correction_unreachable: return StatusMsg::REASON_UNREACHABLE;
    case Reason::stale_measurement: return StatusMsg::REASON_MEASUREMENT_STALE;
    case Reason::no_measurement: return StatusMsg::REASON_NO_POSE;
    case Reason::stopped: return StatusMsg::REASON_ABORTED;
    case Reason::implausible_error: return StatusMsg::REASON_IMPLAUSIBLE_ERROR;
    case Reason::move_too_long: return StatusMsg::REASON_PROFILE_REFUSED;
    case Reason::invalid_params: return StatusMsg::REASON_INVALID_PARAMS;
    case Reason::no_model: return StatusMsg::REASON_NO_MODEL;
    case Reason::settle_timeout: return StatusMsg::REASON_SETTLE_TIMEOUT;
    case Reason::following_error: return StatusMsg::REASON_FOLLOWING_ERROR;
    case Reason::feedback_lost: return StatusMsg::REASON_FEEDBACK_LOST;
    case Reason::controller_stalled: return StatusMsg::REASON_CONTROLLER_STALLED;
    case Reason::no_progress: return StatusMsg::REASON_NO_PROGRESS;
  }
  return StatusMsg::REASON_BAD_REQUEST;
}

}  // namespace rrr::core

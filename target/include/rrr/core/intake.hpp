// The controller's gate: every check on what arrives before it can reach the cycle, as free
// functions over constant limits and caller-owned state. Request bounds (command, controller,
// tolerances, adjustments, reach by the core's IK, elbow margin, conditioning), measurement
// gating (range, capture-stamp order, age), encoder feedback sequencing and its time-out, and
// the mapping of the core's phases and reasons to the status codes of controller_status_t.
// Integer only, no allocation: the firmware and the x86 shell both run exactly this.
#pragma once

#include <cstdint>

#include "rrr/core/controller.hpp"
#include "rrr/core/fixed.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/core/messages.hpp"

namespace rrr::core {

struct IntakeLimits {
  // No new encoder reading while the controller ran for this long: the feedback is lost and
  // the cycle holds (ControllerParams::hold_give_up_us later fails it). 50 ms (50 periods of the
  // 1 kHz drives): the drives' process on a general-purpose kernel can be descheduled for tens
  // of ms. The controller's own time between two ticks counts towards that wait only up to two
  // servo periods (longest_running_gap_us): a longer gap is a stall of the controller itself,
  // not of the drives (whose readings queued meanwhile), and counts as two periods.
  int64_t feedback_timeout_us = 50000;
  // After a stall of the controller longer than the drives' own hold, the first readings it
  // takes are the ones that piled up in its link meanwhile, the oldest first (a full socket
  // buffer or UART ring keeps the oldest and drops the rest): positions from the start of the
  // stall, while the drives still moved. The feedback counts as fresh again only with a reading
  // stamped within this (plus 1/64 of the gap, for the two clocks' rates) of the stall's end,
  // so that no re-plan and no re-enable starts from where the drives were then.
  int64_t stall_catch_up_margin_us = 2000;
  // A pose outside these is not a stage error but a bad or forged message: dropped.
  int32_t max_pose_nm = 500000000;         // 0.5 m
  int32_t max_pose_phi_nrad = 1600000000;  // 1.6 rad
  // Request bounds: outside them a request is refused with the limit, never clipped.
  int32_t min_elbow_sine_milli = 50;       // sin of each chain's elbow angle at the target, x 1000
  int32_t max_condition_milli = kMaxConditionMilli;  // the Jacobian's condition number, x 1000
  int32_t max_tolerance_xy_nm = 1000000;   // 1 mm
  int32_t max_tolerance_phi_nrad = 10000000;  // 10 mrad
  int16_t max_adjustments_limit = 100;
  // A control model's angles beyond this are refused before conversion (MODEL_OUT_OF_RANGE).
  int64_t max_model_angle_nrad = 10000000000;  // 10 rad
  // A drive's play beyond this, or below zero, is refused the same way (1 degree; the core's
  // kMaxBacklashBam).
  int32_t max_model_backlash_nrad = 17453292;
};

// ---- conditioning -------------------------------------------------------------------------
// The condition number of the homogeneous Jacobian J_h = D^-1 E (phi column divided by the
// model's mean h) at a pose whose IK is `ik`, x 1000, in integer arithmetic; INT32_MAX for a
// serial singularity (D_ii = 0) or a parallel one (det E = 0), and for anything at or beyond
// 2^31 / 1000. Agreement with common/'s condition_number() (JacobiSVD in double) is measured
// over the workspace by tests/target/test_conditioning.cpp and documented in
// docs/core-and-firmware.md ("Conditioning").
int32_t condition_milli(const PreparedModel& model, const PoseFx& pose, const IkFx& ik) noexcept;

// ---- requests ------------------------------------------------------------------------------
struct Refusal {
  int8_t reason = msg::ControllerStatus::REASON_NONE;  // REASON_* of controller_status_t
  int8_t limit = msg::ControllerStatus::LIMIT_NONE;    // LIMIT_*
  int8_t chain = 0;                                     // 1-based, 0 if n/a
  int32_t value = 0;   // the offending value: the field, the elbow sine x 1000, condition x 1000
  constexpr bool refused() const noexcept { return limit != msg::ControllerStatus::LIMIT_NONE; }
};

// Whether a move request (COMMAND_MOVE) may run, with the model the controller actually uses.
// Checks in order: command and controller, tolerances, adjustments, reach (the core's IK),
// elbow sine, condition number, all at the request's pose in core units (request_target).
// With ik_out, the target's IK (when reach was checked and held) is left there: the cycle that
// starts on the same model need not compute it again.
Refusal check_request(const IntakeLimits& lim, const PreparedModel& model, const msg::MoveRequest& m,
                      IkFx* ik_out = nullptr) noexcept;
PoseFx request_target(const msg::MoveRequest& m) noexcept;

// ---- measurements --------------------------------------------------------------------------
enum class PoseVerdict : uint8_t {
  take,
  absurd,      // out of range, negative uncertainty, marker count against status: dropped
  no_pose,     // STATUS_NO_POSE or an unknown status: refused
  not_newer,   // capture stamp not newer than the last taken (repeated or reordered): refused
  future,      // captured after now: refused
  stale,       // too old when it arrives (measurement_too_old): refused
};
// `last_capture_us`: capture stamp of the last measurement taken (INT64_MIN: none yet);
// `max_age_us`: the controller's (ControllerParams::meas_max_age_us); `frame_period_us`: the
// camera's (CameraCadence; 0 unknown), which stretches the age limit.
PoseVerdict gate_pose(const IntakeLimits& lim, int64_t last_capture_us, const msg::PoseMeasurement& m,
                      int64_t now_us, uint32_t max_age_us, uint32_t frame_period_us = 0) noexcept;

// The camera's frame period, from the capture stamps of the poses themselves: every pose that
// is a pose and newer than the last one seen counts, stale ones too (a slow camera's poses may
// all arrive older than the nominal age limit until its period is known). The period is the
// smallest of the last kCadenceIntervals intervals: a dropped frame (a double interval) does not
// stretch it, and a new rate is taken within that many frames. Intervals beyond
// kMaxFramePeriodUs (a camera that stopped, a restart) are not a period and are skipped.
inline constexpr unsigned kCadenceIntervals = 4;
inline constexpr uint32_t kMaxFramePeriodUs = 2000000;  // 0.5 fps
struct CameraCadence {
  int64_t last_capture_us = INT64_MIN;
  uint32_t interval_us[kCadenceIntervals] = {};  // 0: not yet seen
  uint8_t next = 0;
  uint32_t period_us = 0;                        // 0: no interval yet
};
void note_capture(CameraCadence& c, int64_t capture_us) noexcept;
Measurement measurement_from(const msg::PoseMeasurement& m) noexcept;
// A measurement is published when its processing is done, not when its frame was captured:
// utime + processing_us, saturating (a forged stamp near INT64_MAX must not overflow). The
// order in which a lockstep inbox hands poses over.
int64_t pose_published_us(const msg::PoseMeasurement& m) noexcept;

// ---- encoder feedback ----------------------------------------------------------------------
// Freshness is the feedback's own: a reading is new by its sequence (within one boot of the
// drives) and the drives' stamp, and the wait for the next is the time the controller itself
// ran (feedback_wait), so a stall of the controller does not read as lost feedback.
struct FeedbackState {
  bool have = false;          // any reading taken since start
  int64_t boot_id = 0;        // of the drives that sent the last one
  int64_t seq = -1;
  int64_t drive_us = INT64_MIN;  // the drives' stamp of the newest reading
  int64_t taken_at_us = 0;    // controller time when the last one was taken
  int64_t waited_us = 0;      // the controller's running time since the drives' stamp last advanced
  int64_t catch_up_us = INT64_MIN;  // after a stall: readings stamped before this piled up during it
  Joints encoder{};
};
// Takes the reading if it is newer (by seq, within one drive boot) than the last: true. The wait
// starts again when its stamp is later than the last one's (or the drives restarted).
bool take_feedback(FeedbackState& fb, const msg::EncoderFeedback& m, int64_t now_us) noexcept;
// The controller ran `gap_us` since its last tick, at a servo period of `servo_period_us`: the
// wait grows by the gap, at most by longest_running_gap_us(servo_period_us).
void feedback_wait(FeedbackState& fb, uint64_t gap_us, uint32_t servo_period_us) noexcept;
// The controller did not run for `gap_us`, longer than the drives hold on their own: the
// feedback is not fresh until a reading stamped at the end of the gap (less the margin) comes.
// Called before this tick's readings are taken. A restart of the drives clears it.
void feedback_after_stall(const IntakeLimits& lim, FeedbackState& fb, uint64_t gap_us) noexcept;
bool feedback_fresh(const IntakeLimits& lim, const FeedbackState& fb) noexcept;

// ---- control models ------------------------------------------------------------------------
// The message in core units; false (MODEL_OUT_OF_RANGE) when an angle is beyond the limit.
// Lengths and elbows are prepare_model()'s to check (MODEL_INVALID).
bool model_from_msg(const IntakeLimits& lim, const msg::ControlModel& m, ModelFx& out) noexcept;

// ---- status codes --------------------------------------------------------------------------
int8_t state_code(Phase p, bool halted) noexcept;
int8_t reason_code(Reason r) noexcept;   // one code per cause

}  // namespace rrr::core

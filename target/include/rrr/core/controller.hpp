// The correction cycle of section 4.2 (steps 2-6) as one pure function called at the servo rate:
//   step(state, inputs) -> outputs
// Inputs carry the time, the encoder feedback, a camera measurement when one arrived, and an
// optional command / new model / new parameters; outputs carry the joint setpoints and status.
// No globals, no clock, no I/O, no allocation; all state lives in the caller's ControllerState.
//
// The cycle: move_to(target) -> first movement to IK(target) along a joint-space trapezoid ->
// settle (setpoint reached, settle_time elapsed, encoders within tolerance) -> wait for a
// measurement captured after settling -> e = target - measured; converged when |e_x|, |e_y|,
// |e_phi| are all below their thresholds -> otherwise the PI (per axis) gives a compensation u,
// the commanded pose becomes commanded + u (incremental form, see CorrectionForm), and its IK is
// the next joint goal (a correction movement; adjustments counts these) -> settle -> measure ...
// up to max_adjustments, then give up with a reason.
//
// Drive play (the model's backlash per chain): IK gives the drive rods' angles; the motors'
// goal is each rod's angle plus half the play on the side the drive comes from, so the rod,
// dragged at the far end of the play, stops where IK put it. Where the rod stands is known from
// the drive's last direction of motion (ControllerState::approach): a reversal first crosses the
// whole play. Unknown at start-up (the middle of the play is assumed), known after one move.
//
// Unidirectional final approach (ISO 230-2's unidirectional positioning): the first movement
// of a cycle fixes, per drive, the side it ends on (ControllerState::side); every correction of
// that cycle ends approaching each drive from that same side. A correction that would reverse a
// drive first goes approach_overtravel past its goal and comes back (a two-leg movement), so the
// drive takes up its play the same way at every evaluation. Whatever the play really is, and
// whatever the model says it is, its effect is then one constant offset per drive within the
// cycle, which the correction loop removes like any other model error. Compensating a play the
// model over- or under-states on each reversal instead moves the rod by the modelled play
// rather than the real one, at every correction, and the loop cycles without converging.
//
// Progress: a cycle whose corrections stop reducing the error (the same error coming back, or
// alternating signs) ends early, Reason::no_progress, rather than running out its adjustments.
//
// Camera rate: the measurement time-outs follow the camera's frame period as the caller measures
// it from the poses' own cadence (Inputs::frame_period_us), never below the configured ones, and
// the wait for a measurement after settling is bounded (the cycle fails with the reason).
#pragma once

#include <array>
#include <cstdint>

#include "rrr/core/fixed.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/core/pi.hpp"
#include "rrr/core/profile.hpp"

namespace rrr::core {

enum class Axis : uint8_t { x = 0, y = 1, phi = 2 };

// How the compensation enters the commanded pose.
enum class CorrectionForm : uint8_t {
  // commanded(k) = commanded(k-1) + u(k): each correction movement moves by the compensation
  // from where the last one aimed (step 5: "sends the compensation value"). With Kp = 1 and a
  // small Ki T this removes a constant model error in one adjustment; the closed loop on such a
  // plant has poles 0 and 1 - Ki T (z^2 + (Kp + Ki T - 2) z + 1 - Kp = 0), so Ki T must stay
  // small or the integral's memory of the first (large) error drags on for ~1/(Ki T) steps.
  incremental,
  // commanded(k) = target + u(k). With the paper's Kp = 1 the loop has a pole at |z| >= 1
  // (z^2 + (Kp + Ki T - 1) z - Kp = 0 for a plant with a constant error), so it only
  // converges for Kp < 1. Kept for comparison.
  positional,
};

// The largest approach_overtravel_bam accepted: four times the largest play a model may hold.
inline constexpr int32_t kMaxOvertravelBam = 4 * kMaxBacklashBam;

struct ControllerParams {
  PiMode mode = PiMode::fuzzy;
  CorrectionForm form = CorrectionForm::incremental;
  std::array<AxisGains, 3> axis{};        // x, y in nm; phi in bam
  // T of eq. (13), "the sampling period": the motion controller's servo period (1 ms). With
  // Kp = Ki = 1 (the paper's tuning) Ki T = 0.001: the rigid-body simulation with Table 5
  // models converges in 2 adjustments (conventional) / 3 (fuzzy); with T = 33 ms (a camera
  // frame) some points need more than 10, with T = 1 s 5 to 7 (test_controller.cpp prints them).
  int32_t pi_period_ms = 1;
  // Converged when |e| < threshold on every axis (section 4.2: 0.01 mm; phi: 10 um / h).
  int32_t threshold_x_nm = 10000;
  int32_t threshold_y_nm = 10000;
  int32_t threshold_phi_bam = 61032;      // 10 um / 112 mm
  uint16_t max_adjustments = 10;
  // |commanded - target| is clamped to this per axis (pose-level anti-windup).
  int32_t max_offset_nm = 10000000;
  int32_t max_offset_bam = 61035156;      // 10 mm / 112 mm
  // A measured error beyond this is not a stage error but a bad measurement: fault.
  int32_t max_error_nm = 20000000;
  int32_t max_error_bam = 122070313;      // 20 mm / 112 mm
  // Joint-space profile of the lead joint.
  int64_t joint_speed_bam_per_s = 238609294;     // 20 deg/s
  int64_t joint_accel_bam_per_s2 = 1193046471;   // 100 deg/s^2
  // Settling after a move.
  uint32_t settle_time_us = 50000;
  uint32_t settle_timeout_us = 2000000;
  int32_t settle_tolerance_bam = 1024;           // 4 encoder counts
  int32_t max_following_error_bam = 23860929;    // 2 deg: beyond, the drive is not following
  // Watchdog: a measurement captured longer ago than max_age when it arrives is stale (the rule
  // measurement_too_old(), which the intake's gate applies too); none fresh for timeout while a
  // cycle is active stops motion. Zero disables the respective check. Both stretch with a slow
  // camera: see frame_scaled_us(). Motion stops within three camera periods (30 fps) of the last
  // fresh measurement: 90 ms after it arrived, i.e. two missed frames plus the capture-to-arrival
  // latency.
  uint32_t meas_max_age_us = 70000;
  uint32_t meas_timeout_us = 90000;
  // Halted this long without a fresh measurement: give up the cycle (failed, with the halt's
  // reason) instead of holding for ever. Zero: hold until a measurement or a command. The same
  // bound (stretched to 8 frame periods for a slow camera) limits the whole wait for a
  // measurement after a movement, halts and re-plans included.
  uint32_t hold_give_up_us = 2000000;
  // Every correction ends approaching each drive from the side its first movement ended on;
  // one that would reverse a drive goes this far past its goal first (motor angle). It must
  // exceed the largest play a drive may have (the model's bound is 1 degree; precision gear
  // heads 0.3-0.9 mrad): 2 mrad. Zero: corrections go straight to their goal, crossing the
  // modelled play on a reversal (the behaviour before the unidirectional approach).
  int32_t approach_overtravel_bam = 1367131;     // 2 mrad
  // Evaluations in a row whose error is not below 7/8 of the smallest yet seen in the cycle
  // (each axis relative to its threshold) end it with Reason::no_progress. Zero: never.
  uint16_t no_progress_limit = 3;
  // Stalls of the controller itself: a gap between two steps longer than two servo periods
  // (Inputs::servo_period_us, longest_running_gap_us()). Up to drive_hold_us (the drives' own
  // setpoint time-out: they went on following the last setpoint) the profile resumes where it
  // stopped; beyond it the drives held where they were, and the movement is planned again from
  // the encoders; beyond stall_limit_us the cycle fails (controller_stalled). Either way the
  // setpoint never steps ahead by the time it missed. drive_hold_us must span two servo periods.
  uint32_t drive_hold_us = 20000;
  uint32_t stall_limit_us = 1000000;
};

// The servo period: how often the caller runs step(). Configured in one place, the service's
// configuration (ServiceConfig::servo_period_us), and given to every step (Inputs); this is
// only the default of both, the normal 1 kHz.
inline constexpr uint32_t kDefaultServoPeriodUs = 1000;

// The longest gap between two steps that is still the controller running (one tick late):
// two servo periods. A longer one is a stall of the controller itself (see ControllerParams).
constexpr uint64_t longest_running_gap_us(uint32_t servo_period_us) noexcept { return 2 * uint64_t{servo_period_us}; }

enum class ParamStatus : uint8_t { ok, bad_profile_limits, bad_threshold, bad_limit, bad_period };
// `servo_period_us`: the period the parameters are to run at; bad_period when it is 0, when
// drive_hold_us is shorter than two of it, or when stall_limit_us is shorter than drive_hold_us.
ParamStatus validate_params(const ControllerParams& p, uint32_t servo_period_us) noexcept;
const char* to_string(ParamStatus s) noexcept;

// The defaults above, with the phi quantities (thresholds, ranges, limits) derived from the
// model's characteristic length h (mean h_i): 10 um / h for the threshold, and so on.
ControllerParams default_params(const PreparedModel& model) noexcept;
// A length seen at the model's platform radius h as a rotation: len / h (112 mm without a
// valid model). The rule for every phi quantity derived from a length (thresholds, ranges).
int32_t phi_bam_for_length(int64_t len_nm, const PreparedModel& model) noexcept;

enum class Phase : uint8_t {
  idle,       // no target (start-up, after stop)
  moving,     // first or correction movement along the profile
  settling,   // at the goal, waiting settle_time and for the encoders
  measuring,  // settled, waiting for a measurement captured after settling
  converged,  // |e| below threshold on every axis: done
  failed,     // gave up or faulted; `reason` says why
};

enum class Reason : uint8_t {
  none,
  converged,
  max_adjustments,         // still above threshold after max_adjustments corrections
  target_unreachable,      // IK of the target failed
  correction_unreachable,  // IK of the corrected pose failed
  implausible_error,       // measured error beyond max_error
  settle_timeout,          // encoders did not settle within settle_timeout
  following_error,         // |encoder - setpoint| beyond max_following_error
  move_too_long,           // profile refused (limits or duration)
  stopped,                 // stop command
  no_model,                // no valid model loaded
  invalid_params,          // parameters failed validate_params
  stale_measurement,       // watchdog (halt): measurement older than meas_max_age
  no_measurement,          // watchdog (halt): none fresh for meas_timeout
  feedback_lost,           // hold: no new encoder reading (Inputs::feedback_fresh false)
  controller_stalled,      // the controller itself did not run for longer than stall_limit
  no_progress,             // the corrections stopped reducing the error (no_progress_limit)
};
const char* to_string(Phase p) noexcept;
const char* to_string(Reason r) noexcept;
// A cycle is in flight: moving, settling or measuring (new models and parameters wait).
bool cycle_active(Phase p) noexcept;

struct Measurement {
  PoseFx pose{};            // measured pose, stage frame
  uint64_t t_capture_us = 0;  // when the frame was exposed (same clock as Inputs::t_us)
};

enum class CommandKind : uint8_t { none, move_to, stop };
struct Command {
  CommandKind kind = CommandKind::none;
  PoseFx target{};
  // move_to: the target's IK in the model the step will use, if the caller has it (the
  // service's request check computed it); null: the step computes it.
  const IkFx* target_ik = nullptr;
};

struct Inputs {
  uint64_t t_us = 0;                 // controller time, non-decreasing (earlier = same instant)
  // The period the caller runs step() at (ServiceConfig::servo_period_us): a longer gap than
  // two of it is a stall; the parameters are validated against it.
  uint32_t servo_period_us = kDefaultServoPeriodUs;
  Joints encoder{};                  // joint feedback
  // False while the drives' feedback is lost: an active cycle holds (setpoints frozen), then
  // goes on from the encoders when it is fresh again, or fails after hold_give_up.
  bool feedback_fresh = true;
  bool has_measurement = false;      // a measurement arrived since the last step
  Measurement measurement{};
  // The camera's frame period as the caller measured it from the measurements' capture stamps
  // (0: not known yet; the configured time-outs alone then apply).
  uint32_t frame_period_us = 0;
  Command command{};
  // Replacements, applied only while no cycle is active (else rejected, see Outputs):
  const ModelFx* new_model = nullptr;
  const ControllerParams* new_params = nullptr;
};

enum class ReplaceStatus : uint8_t { none, accepted, rejected_busy, rejected_invalid };

struct Outputs {
  Joints setpoint{};                 // joint setpoints for the servo drives
  bool enabled = false;              // the drives enabled: feedback fresh and nothing holds
  Phase phase = Phase::idle;
  Reason reason = Reason::none;      // why the phase is converged / failed / idle
  bool halted = false;               // holding: motion stopped until a fresh measurement / feedback
  Reason halt_reason = Reason::none; // feedback_lost while the feedback hold lasts, else the watchdog's
  uint16_t adjustments = 0;          // correction movements so far in this cycle
  PoseFx target{};                   // the pose asked for
  PoseFx commanded{};                // the (corrected) pose whose IK is the current goal
  PoseFx last_error{};               // target - measured at the last evaluation
  bool evaluated = false;            // this step evaluated a measurement (step 3)
  ReplaceStatus model_update = ReplaceStatus::none;
  ModelStatus model_status = ModelStatus::ok;   // when rejected_invalid
  ReplaceStatus params_update = ReplaceStatus::none;
};

struct ControllerState {
  PreparedModel model{};
  ControllerParams params{};
  bool initialized = false;          // setpoints taken from the encoders at the first step
  Phase phase = Phase::idle;
  Reason reason = Reason::none;
  bool halted = false;               // the measurement watchdog's hold
  Reason halt_reason = Reason::none;
  bool feedback_held = false;        // the hold for lost feedback
  bool enabled = false;              // the drives were enabled at the last step
  uint64_t t_feedback_held_us = 0;
  uint32_t stalls = 0;               // stalls of its own ridden out (gaps beyond two periods)
  PoseFx target{}, commanded{}, last_error{};
  Joints setpoint{};
  Joints goal{};                     // the motors' goal (rods' goal and the play)
  // Each drive's last commanded direction of motion: +1, -1, 0 before its first move. A drive
  // that came up in the + direction has its rod half the play below the motor.
  std::array<int8_t, 3> approach{};
  // The side every movement of this cycle ends on, per drive (set by the first movement; 0
  // where it did not move a drive that had never moved: + is then taken at the first correction).
  std::array<int8_t, 3> side{};
  // A two-leg correction: the current profile goes to `goal` (past the final goal on the
  // drives that reverse), then on to final_goal.
  bool via_pending = false;
  Joints final_goal{};
  Profile profile{};
  uint64_t t_move_start_us = 0;
  uint64_t t_settle_start_us = 0;
  uint64_t t_settled_us = 0;
  uint64_t t_last_fresh_us = 0;
  uint64_t t_halted_us = 0;          // when the current halt began
  uint64_t t_prev_us = 0;
  std::array<AxisState, 3> axis{};
  uint16_t adjustments = 0;
  // Progress: the smallest normalised error of the cycle so far (max over the axes of
  // |e| * 1024 / threshold; -1 before the first evaluation) and the evaluations since it.
  int64_t best_error_q10 = -1;
  uint16_t stalled_evaluations = 0;
  // The wait for a measurement after the cycle's last movement began (halts and their re-plans
  // do not restart it): since when, and whether it has begun.
  bool waiting_for_measurement = false;
  uint64_t t_wait_start_us = 0;
};

// The measurement waits for a camera whose frame period is `frame_period_us` (0: unknown). A
// pose comes once a period, so a wait for one scales with it: the configured value (meant for
// the nominal 30 fps) or `frames` periods, whichever is longer; zero (the check off) stays
// zero. Saturates at UINT32_MAX. The one rule for every such wait, the intake's included.
// In tenths of a frame period, so that at 30 fps every configured value still governs: 2.5
// periods are 83 ms (the time-out 90 ms), 2 are 67 ms (the age 70 ms).
inline constexpr uint32_t kTimeoutTenthFrames = 25;      // no fresh measurement: halt
inline constexpr uint32_t kMaxAgeTenthFrames = 20;       // captured longer ago: stale
inline constexpr uint32_t kMeasureWaitTenthFrames = 80;  // no evaluation after a movement: fail
uint32_t frame_scaled_us(uint32_t configured_us, uint32_t tenth_frames, uint32_t frame_period_us) noexcept;

// A measurement `age_us` old when it arrives is too old beyond `max_age_us`
// (ControllerParams::meas_max_age_us; 0: no limit), stretched to two frame periods of a slower
// camera. The one age rule: the intake's gate refuses by it (gate_pose), and the watchdog halts by
// it for a caller that steps the core directly. Through the service the gate has refused those
// already, with the camera's period as it stood before the pose; the step is given the period
// after it, so only a pose that shortened the measured period of a camera slower than 28 fps
// (two periods above 70 ms) can still be found stale there.
bool measurement_too_old(uint32_t max_age_us, uint64_t age_us, uint32_t frame_period_us) noexcept;

// A state ready for step(): the model (already prepared) and the parameters copied in.
void init(ControllerState& s, const PreparedModel& model, const ControllerParams& params) noexcept;

Outputs step(ControllerState& s, const Inputs& in) noexcept;

}  // namespace rrr::core

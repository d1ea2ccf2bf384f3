// The controller as a service of its messages: one call per servo tick takes what arrived since
// the last tick (decoded messages, in the fixed order encoders, models, moves, poses), passes
// each through the gate (intake.hpp), runs step() and returns the setpoint and, when due, the
// status. This is everything the controller decides; a shell only moves bytes: the x86 process
// (host/controller) from LCM, the firmware (target/mcu) from its serial line. Both run this same
// code, so the same messages give the same setpoints, bit for bit.
// No allocation, no float, no clock: time is the t_us given.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rrr/core/controller.hpp"
#include "rrr/core/intake.hpp"
#include "rrr/core/messages.hpp"

namespace rrr::core {

struct ServiceConfig {
  int64_t boot_id = 1;                 // this start of the controller (status)
  int64_t status_period_us = 20000;    // 50 Hz, and on every change
  // How often the shell calls service_tick (its tick timer's period): the one place the servo
  // period is set. Every step is given it (Inputs::servo_period_us): a gap of more than two
  // periods is a stall of the controller, and both parameter sets must fit it (validate_config).
  uint32_t servo_period_us = kDefaultServoPeriodUs;
  IntakeLimits limits{};
  ModelFx initial_model{};             // the model in the controller's flash
  ControllerParams fuzzy_params{};     // per controller; the move request picks one
  ControllerParams pi_params{};
};

// The core's defaults for a model: fuzzy-PI and conventional PI (Kp = Ki = 1), as tuned for the
// paper's protocol (docs/experiment.md, "Tuning").
ServiceConfig default_service_config(const ModelFx& model) noexcept;
// The configuration's parameter sets checked against its servo period (validate_params), the
// fuzzy-PI set first: the first status that is not ok, else ok. A shell refuses to start on
// anything else (bad_period: a period of 0, or one of which two exceed drive_hold_us); the
// service itself would fail every move with Reason::invalid_params.
ParamStatus validate_config(const ServiceConfig& cfg) noexcept;

// What arrived since the last tick, oldest first within each kind. Counts of what the shell
// could not decode or had to drop are added to the status counters.
struct TickMessages {
  const msg::EncoderFeedback* encoders = nullptr;
  size_t n_encoders = 0;
  const msg::ControlModel* models = nullptr;
  size_t n_models = 0;
  const msg::MoveRequest* moves = nullptr;
  size_t n_moves = 0;
  const msg::PoseMeasurement* poses = nullptr;
  size_t n_poses = 0;
  uint32_t undecodable = 0;            // messages that did not decode (shell's count, this tick)
  uint32_t overflowed = 0;             // messages the shell's inbox had to drop (this tick)
};

// Counters of the serial line (firmware shell), reported in the status as they are.
struct LinkCounters {
  uint32_t crc_errors = 0;
  uint32_t framing_errors = 0;
  uint32_t overruns = 0;
};

// The service's state, grouped by what it is for. Every member starts at its reset value, so a
// ServiceState{} is a service that has seen nothing (service_init). No allocation, trivially
// copyable.
//
// Measurements: what the gate orders them by, and the camera's cadence.
struct PoseTracking {
  int64_t last_capture_us = INT64_MIN;   // capture stamp of the last measurement taken
  CameraCadence cadence{};               // the camera's frame period, from the poses' stamps
  int64_t last_used_capture_us = 0;      // ... of the last that entered a step (servo_setpoint_t)
};
// The move request being served, and the last one refused.
struct MoveState {
  int32_t request_id = 0;
  IkFx request_ik{};                     // the accepted request's IK, as its check computed it
  PoseFx first_error{};                  // the cycle's first evaluated error (status)
  bool have_first_error = false;
  int32_t refused_request_id = 0;
  Refusal refusal{};
};
// What waits for the next step: a control model received, the accepted request's parameters.
struct PendingChanges {
  ModelFx model{};
  int32_t model_id = 0;
  bool model_waiting = false;            // `model` is to be offered at the next step
  ControllerParams params{};
};
// Control models, for the status: the one in use, the last received and what became of it.
struct ModelTracking {
  int32_t in_use_id = 0;
  int32_t last_received_id = 0;
  int8_t last_result = 0;                // MODEL_* of controller_status_t
};
// When the status is next due, and what the last one said (a change is reported at once).
struct StatusTracking {
  int64_t seq = 0;
  int64_t next_due_us = 0;
  bool forced = false;                   // due at this tick whatever the time (a refusal, a model)
  Phase last_phase = Phase::idle;
  uint16_t last_adjustments = 0;
  int8_t last_reason = 0;
};
// Counters, each named for what it counts (controller_status_t).
struct ServiceCounters {
  int32_t measurements_rejected = 0;
  int32_t messages_dropped = 0;
  int32_t requests_refused = 0;
  int32_t requests_without_feedback = 0;
  int32_t encoder_readings_rejected = 0;
  int32_t inbox_overflows = 0;
};

struct ServiceState {
  int64_t t_last_us = INT64_MIN;         // the time of the last tick: time never moves backwards
  ControllerState core{};
  Outputs out{};                         // the last step's
  int64_t servo_seq = 0;                 // of the last servo_setpoint_t
  FeedbackState feedback{};
  bool feedback_lost = false;
  PoseTracking poses{};
  MoveState move{};
  PendingChanges pending{};
  ModelTracking models{};
  StatusTracking status{};
  ServiceCounters counters{};
};

struct ServiceOutputs {
  msg::ServoSetpoint servo{};      // sent every tick once feedback has arrived
  bool has_servo = false;
  msg::ControllerStatus status{};  // sent when has_status
  bool has_status = false;
  bool busy = false;               // a cycle is active (lockstep: the clock must keep running)
};

// s = ServiceState{}, then the core initialised with the configuration's model and fuzzy-PI set.
void service_init(ServiceState& s, const ServiceConfig& cfg) noexcept;
// t_us earlier than the last tick's is taken as the last tick's (a shell's clock that steps back,
// e.g. an extra tick on a measurement's arrival followed by a scheduled one, must not make a
// reading taken "later" look ages old).
ServiceOutputs service_tick(ServiceState& s, const ServiceConfig& cfg, int64_t t_us, const TickMessages& in,
                            const LinkCounters& link = {}) noexcept;
// The status as it stands (for a shell that reports between ticks); does not count as sent.
msg::ControllerStatus service_status(const ServiceState& s, const ServiceConfig& cfg, int64_t t_us,
                                     const LinkCounters& link = {}) noexcept;

}  // namespace rrr::core

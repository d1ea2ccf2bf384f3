// The messages the controller speaks, as plain fixed-size structs: one struct per LCM type of
// lcmtypes/ that the controller decodes or sends, with the same field names, order and integer
// units, the same constants, and the channel it travels on. The x86 shell and the firmware both
// decode into these (rrr/wire/lcm_codec.hpp: LCM's own encoding, fingerprint first), the
// core's service (rrr/core/service.hpp) takes them, and its intake (rrr/core/intake.hpp) checks
// them. No allocation, no float: the firmware links
// this. A test checks every field, constant and size against lcm-gen's C++ of the same types.
#pragma once

#include <array>
#include <cstdint>

namespace rrr::core::msg {

// Channel names: the one home for them (host/runtime/channels.hpp asks these).
inline constexpr const char* kChannelEncoder = "RRR_ENCODER";
inline constexpr const char* kChannelPose = "RRR_POSE";
inline constexpr const char* kChannelMove = "RRR_MOVE";
inline constexpr const char* kChannelModel = "RRR_MODEL";
inline constexpr const char* kChannelServo = "RRR_SERVO";
inline constexpr const char* kChannelStatus = "RRR_STATUS";
inline constexpr const char* kChannelSimTick = "RRR_SIM_TICK";
inline constexpr const char* kChannelSimAck = "RRR_SIM_ACK";
// Serial line only (firmware <-> rrr-serial-bridge): the host's clock, so the firmware's real-clock
// time is the host's time base (sim_tick_t with tick = -1; never on LCM).
inline constexpr const char* kChannelClockSync = "RRR_CLOCK_SYNC";

// encoder_feedback_t (RRR_ENCODER, drives -> controller).
struct EncoderFeedback {
  int64_t utime = 0;                          // stage time of the reading, us
  int64_t seq = 0;                            // +1 per reading
  int64_t boot_id = 0;                        // changes when the drives restart
  std::array<int32_t, 3> theta_counts{};      // 24-bit encoder counts
  std::array<int32_t, 3> following_error_counts{};
  int8_t fault = 0;
};

// pose_measurement_t (RRR_POSE, vision -> controller).
struct PoseMeasurement {
  int64_t utime = 0;          // capture stamp, us
  int64_t seq = 0;
  int32_t x_nm = 0;
  int32_t y_nm = 0;
  int32_t phi_nrad = 0;
  int32_t sigma_x_nm = 0;
  int32_t sigma_y_nm = 0;
  int32_t sigma_phi_nrad = 0;
  int32_t residual_nm = 0;
  int8_t markers = 0;
  int8_t status = 0;
  int64_t processing_us = 0;  // capture to publication, us

  static constexpr int8_t STATUS_OK = 0;
  static constexpr int8_t STATUS_TWO_MARKERS = 1;
  static constexpr int8_t STATUS_NO_POSE = 2;
};

// move_request_t (RRR_MOVE, host -> controller).
struct MoveRequest {
  int64_t utime = 0;
  int64_t seq = 0;
  int32_t request_id = 0;
  int8_t command = 0;
  int8_t controller = 0;
  int32_t x_nm = 0;
  int32_t y_nm = 0;
  int32_t phi_nrad = 0;
  int32_t tolerance_xy_nm = 0;
  int32_t tolerance_phi_nrad = 0;
  int16_t max_adjustments = 0;

  static constexpr int8_t COMMAND_MOVE = 1;
  static constexpr int8_t COMMAND_ABORT = 2;
  static constexpr int8_t CONTROLLER_FUZZY_PI = 0;
  static constexpr int8_t CONTROLLER_PI = 1;
};

// control_model_t (RRR_MODEL, host -> controller).
struct ControlModel {
  int64_t utime = 0;
  int64_t seq = 0;
  int32_t model_id = 0;
  std::array<int32_t, 3> a_nm{};
  std::array<int32_t, 3> b_nm{};
  std::array<int32_t, 3> h_nm{};
  std::array<int32_t, 3> d_nm{};
  std::array<int64_t, 3> alpha_nrad{};
  std::array<int64_t, 3> beta_nrad{};
  std::array<int64_t, 3> zero_offset_nrad{};
  std::array<int8_t, 3> elbow{};
  std::array<int32_t, 3> backlash_nrad{};
};

// servo_setpoint_t (RRR_SERVO, controller -> drives).
struct ServoSetpoint {
  int64_t utime = 0;
  int64_t seq = 0;
  std::array<int32_t, 3> theta_counts{};
  int8_t enabled = 0;
  int64_t measurement_utime = 0;
};

// controller_status_t (RRR_STATUS, controller -> host).
struct ControllerStatus {
  int64_t utime = 0;
  int64_t seq = 0;
  int64_t boot_id = 0;
  int32_t request_id = 0;
  int8_t state = 0;
  int8_t stop_reason = 0;
  int16_t adjustments = 0;
  int32_t error_x_nm = 0;
  int32_t error_y_nm = 0;
  int32_t error_phi_nrad = 0;
  int32_t first_move_error_x_nm = 0;
  int32_t first_move_error_y_nm = 0;
  std::array<int32_t, 3> kp_q16{};
  std::array<int32_t, 3> ki_q16{};
  std::array<int32_t, 3> theta_cmd_counts{};
  int64_t last_measurement_utime = 0;
  int32_t measurements_rejected = 0;
  int32_t messages_dropped = 0;
  int32_t refused_request_id = 0;
  int8_t refused_reason = 0;
  int8_t refused_chain = 0;
  int8_t refused_limit = 0;
  int32_t refused_value = 0;
  int32_t model_id = 0;
  int32_t last_model_id = 0;
  int8_t last_model_result = 0;
  int32_t requests_refused = 0;
  int32_t requests_without_feedback = 0;
  int32_t encoder_readings_rejected = 0;
  int32_t inbox_overflows = 0;
  int32_t link_crc_errors = 0;
  int32_t link_framing_errors = 0;
  int32_t link_overruns = 0;

  static constexpr int8_t STATE_IDLE = 0;
  static constexpr int8_t STATE_MOVING = 1;
  static constexpr int8_t STATE_SETTLING = 2;
  static constexpr int8_t STATE_MEASURING = 3;
  static constexpr int8_t STATE_CONVERGED = 4;
  static constexpr int8_t STATE_FAILED = 5;
  static constexpr int8_t STATE_HOLD = 6;

  static constexpr int8_t REASON_NONE = 0;
  static constexpr int8_t REASON_CONVERGED = 1;
  static constexpr int8_t REASON_MAX_ADJUSTMENTS = 2;
  static constexpr int8_t REASON_UNREACHABLE = 3;
  static constexpr int8_t REASON_SINGULAR = 4;
  static constexpr int8_t REASON_MEASUREMENT_STALE = 5;
  static constexpr int8_t REASON_NO_POSE = 6;
  static constexpr int8_t REASON_ABORTED = 7;
  static constexpr int8_t REASON_FEEDBACK_LOST = 8;
  static constexpr int8_t REASON_BAD_REQUEST = 9;
  static constexpr int8_t REASON_FOLLOWING_ERROR = 10;
  static constexpr int8_t REASON_SETTLE_TIMEOUT = 11;
  static constexpr int8_t REASON_IMPLAUSIBLE_ERROR = 12;
  static constexpr int8_t REASON_PROFILE_REFUSED = 13;
  static constexpr int8_t REASON_INVALID_PARAMS = 14;
  static constexpr int8_t REASON_NO_MODEL = 15;
  static constexpr int8_t REASON_CONTROLLER_STALLED = 16;
  static constexpr int8_t REASON_NO_PROGRESS = 17;

  static constexpr int8_t MODEL_NONE = 0;
  static constexpr int8_t MODEL_ACCEPTED = 1;
  static constexpr int8_t MODEL_BUSY = 2;
  static constexpr int8_t MODEL_INVALID = 3;
  static constexpr int8_t MODEL_OUT_OF_RANGE = 4;

  static constexpr int8_t LIMIT_NONE = 0;
  static constexpr int8_t LIMIT_REACH = 1;
  static constexpr int8_t LIMIT_CONDITION = 2;
  static constexpr int8_t LIMIT_ELBOW = 3;
  static constexpr int8_t LIMIT_TOLERANCE = 4;
  static constexpr int8_t LIMIT_ADJUSTMENTS = 5;
  static constexpr int8_t LIMIT_COMMAND = 6;
};

// sim_tick_t (RRR_SIM_TICK, clock master -> every node; RRR_CLOCK_SYNC on the serial line).
struct SimTick {
  int64_t utime = 0;
  int64_t tick = 0;
};

// sim_ack_t (RRR_SIM_ACK, node -> clock master).
struct SimAck {
  int64_t utime = 0;
  int64_t tick = 0;
  int8_t node = 0;
  int8_t busy = 0;

  static constexpr int8_t NODE_CONTROLLER = 1;
  static constexpr int8_t NODE_VISION = 2;
  static constexpr int8_t NODE_STAGE = 3;
};

}  // namespace rrr::core::msg

// The messages the controller speaks, as plain fixed-size structs: one struct per LCM type of
// lcmtypes/ that the controller decodes or sends (EncoderFeedback for encoder_feedback_t, ...),
// with the same field names, order and integer units and the same constants, and the channel
// each travels on. The structs are generated from the .lcm files into the build tree
// (lcmtypes/gen_core_messages.py: rrr/core/messages_generated.hpp); the channel names are here.
// The x86 shell and the firmware both decode into these (rrr/wire/lcm_codec.hpp: LCM's own
// encoding, fingerprint first), the core's service (rrr/core/service.hpp) takes them, and its
// intake (rrr/core/intake.hpp) checks them. No allocation, no float: the firmware links this. A
// test checks every field, constant and size against lcm-gen's C++ of the same types.
#pragma once

#include "rrr/core/messages_generated.hpp"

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

}  // namespace rrr::core::msg

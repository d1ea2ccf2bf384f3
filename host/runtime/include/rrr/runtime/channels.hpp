// LCM channel names of the running system, one place for all of them (the table in docs/running.md
// lists their types, rates and publishers).
// The controller's channels are named by the core (rrr/core/messages.hpp), which the firmware
// shares; these are the same names.
#pragma once

#include "rrr/core/messages.hpp"

namespace rrr::channels {

inline constexpr const char* kPose = core::msg::kChannelPose;        // pose_measurement_t, vision -> controller
inline constexpr const char* kMove = core::msg::kChannelMove;        // move_request_t, host -> controller
inline constexpr const char* kStatus = core::msg::kChannelStatus;    // controller_status_t, controller -> host
inline constexpr const char* kServo = core::msg::kChannelServo;      // servo_setpoint_t, controller -> stage
inline constexpr const char* kEncoder = core::msg::kChannelEncoder;  // encoder_feedback_t, stage -> controller
inline constexpr const char* kModel = core::msg::kChannelModel;      // control_model_t, host -> controller
inline constexpr const char* kVisionStatus = "RRR_VISION_STATUS";  // vision_status_t, vision -> host
inline constexpr const char* kProcess = "RRR_PROCESS";         // process_info_t, every process -> host, 1 Hz
inline constexpr const char* kVisionPreview = "RRR_VISION_PREVIEW";  // vision_preview_t, vision -> host (rrr-view), a few Hz
inline constexpr const char* kSimTruth = "RRR_SIM_TRUTH";     // stage_truth_t, stage -> experiment
inline constexpr const char* kSimScene = "RRR_SIM_SCENE";     // camera_scene_t, stage -> vision
inline constexpr const char* kSimTick = core::msg::kChannelSimTick;  // sim_tick_t, clock master -> all
inline constexpr const char* kSimAck = core::msg::kChannelSimAck;    // sim_ack_t, all -> clock master

// Multicast on the host only: ttl=0 keeps every packet on this machine.
inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

}  // namespace rrr::channels

// LCM channel names of the running system, one place for all of them (the README's table lists
// their types, rates and publishers).
#pragma once

namespace rrr::channels {

inline constexpr const char* kPose = "RRR_POSE";              // pose_measurement_t, vision -> controller
inline constexpr const char* kMove = "RRR_MOVE";              // move_request_t, host -> controller
inline constexpr const char* kStatus = "RRR_STATUS";          // controller_status_t, controller -> host
inline constexpr const char* kServo = "RRR_SERVO";            // servo_setpoint_t, controller -> stage
inline constexpr const char* kEncoder = "RRR_ENCODER";        // encoder_feedback_t, stage -> controller
inline constexpr const char* kModel = "RRR_MODEL";            // control_model_t, host -> controller
inline constexpr const char* kSimTruth = "RRR_SIM_TRUTH";     // stage_truth_t, stage -> experiment
inline constexpr const char* kSimScene = "RRR_SIM_SCENE";     // camera_scene_t, stage -> vision
inline constexpr const char* kSimTick = "RRR_SIM_TICK";       // sim_tick_t, clock master -> all
inline constexpr const char* kSimAck = "RRR_SIM_ACK";         // sim_ack_t, all -> clock master

// Multicast on the host only: ttl=0 keeps every packet on this machine.
inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

}  // namespace rrr::channels

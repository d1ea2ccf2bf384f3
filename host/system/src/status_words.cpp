#include "rrr/system/status_words.hpp"

#include "rrr_msgs/controller_status_t.hpp"

namespace rrr::system {

const char* state_name(int8_t s) {
  using S = rrr_msgs::controller_status_t;
  switch (s) {
    case S::STATE_IDLE: return "idle";
    case S::STATE_MOVING: return "moving";
    case S::STATE_SETTLING: return "settling";
    case S::STATE_MEASURING: return "measuring";
    case S::STATE_CONVERGED: return "converged";
    case S::STATE_FAILED: return "failed";
    case S::STATE_HOLD: return "hold";
  }
  return "?";
}

const char* reason_name(int8_t r) {
  using S = rrr_msgs::controller_status_t;
  switch (r) {
    case S::REASON_NONE: return "none";
    case S::REASON_CONVERGED: return "converged";
    case S::REASON_MAX_ADJUSTMENTS: return "maximum adjustments reached";
    case S::REASON_UNREACHABLE: return "target or correction unreachable";
    case S::REASON_SINGULAR: return "near a singularity";
    case S::REASON_MEASUREMENT_STALE: return "measurement stale";
    case S::REASON_NO_POSE: return "no measurement";
    case S::REASON_ABORTED: return "aborted";
    case S::REASON_FEEDBACK_LOST: return "drive feedback lost";
    case S::REASON_FOLLOWING_ERROR: return "a drive did not follow its setpoint";
    case S::REASON_SETTLE_TIMEOUT: return "the drives did not settle in time";
    case S::REASON_BAD_REQUEST: return "request refused";
    case S::REASON_IMPLAUSIBLE_ERROR: return "implausible measured error (a bad measurement)";
    case S::REASON_PROFILE_REFUSED: return "joint profile refused";
    case S::REASON_INVALID_PARAMS: return "controller parameters invalid";
    case S::REASON_NO_MODEL: return "no usable control model";
    case S::REASON_CONTROLLER_STALLED: return "the controller stalled beyond its limit";
    case S::REASON_NO_PROGRESS: return "the corrections stopped reducing the error";
  }
  return "?";
}

const char* limit_name(int8_t l) {
  using S = rrr_msgs::controller_status_t;
  switch (l) {
    case S::LIMIT_REACH: return "reach";
    case S::LIMIT_CONDITION: return "condition number";
    case S::LIMIT_ELBOW: return "elbow (chain nearly stretched or folded)";
    case S::LIMIT_TOLERANCE: return "tolerance";
    case S::LIMIT_ADJUSTMENTS: return "adjustments";
    case S::LIMIT_COMMAND: return "command";
  }
  return "none";
}

}  // namespace rrr::system

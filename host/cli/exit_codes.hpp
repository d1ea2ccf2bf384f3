// The exit status of `rrr move` (and of `rrr experiment`): one code per reason a move did not
// end converged, so that a script positioning the stage can act on the cause. This table is the
// only home of the numbers: `rrr move --help` prints it and the table in docs/command-line.md is
// checked against it (tests/host/test_exit_codes.cpp). Which controller reason maps to which code
// is exit_for_reason(), beside it. No dependency but the message constants.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "rrr_msgs/controller_status_t.hpp"

namespace rrr::cli {

enum class ExitCode : int {
  converged = 0,             // the controller reported the move converged within tolerance
  error = 1,                 // rrr itself could not do its work (LCM not opened, a file not written)
  usage = 2,                 // a bad argument: nothing was sent
  refused = 3,               // the controller refused the request before any motion: a bound
  max_adjustments = 4,       // not converged within the maximum number of adjustments
  unreachable = 5,           // during the move: a correction unreachable, singular or not plannable
  measurements_lost = 6,     // no pose, stale poses or an implausible measured error
  feedback_lost = 7,         // the drives' encoder feedback stopped (or never came)
  drive_fault = 8,           // a drive did not follow its setpoint, or did not settle in time
  stopped = 9,               // the move was stopped (an abort command)
  controller_restarted = 10, // the controller restarted during the move: the move is lost
  timed_out = 11,            // no controller status within 2 s, or no end of the move before --timeout
  controller_fault = 12,     // the controller could not run it: parameters, model, or it stalled
  unknown_reason = 13,       // ended not converged for a reason this rrr does not know
  no_progress = 14,          // the corrections stopped reducing the error: ended early
  superseded = 15,           // another move request took the controller over before this one ended
  check_failed = 16,         // rrr doctor: a check failed (its FAIL line says what to do)
  drives_not_met = 20,       // rrr drives check: a requirement of the drive contract not met
  servo_busy = 21,           // rrr drives check: another publisher on RRR_SERVO (nothing sent, or stopped at once)
  interrupted = 130,         // rrr was interrupted (SIGINT, SIGTERM); the move may go on
};

struct ExitCodeRow {
  ExitCode code;
  const char* name;     // a short name, as docs/command-line.md and `--help` give it
  const char* meaning;  // what happened, and the controller's REASON_* codes behind it
};

inline constexpr ExitCodeRow kExitCodes[] = {
    {ExitCode::converged, "converged", "the move converged within tolerance"},
    {ExitCode::error, "error", "rrr could not do its work: LCM not opened, a file not written"},
    {ExitCode::usage, "usage", "a bad argument (one line on stderr); nothing was sent"},
    {ExitCode::refused, "refused",
     "refused before any motion by a bound: reach, elbow, condition number, tolerance, adjustments, command"},
    {ExitCode::max_adjustments, "max-adjustments", "not converged after the maximum adjustments (REASON_MAX_ADJUSTMENTS)"},
    {ExitCode::unreachable, "unreachable",
     "a correction unreachable, near a singularity or its profile refused (REASON_UNREACHABLE, _SINGULAR, _PROFILE_REFUSED)"},
    {ExitCode::measurements_lost, "measurements-lost",
     "no pose, stale poses, or an implausible measured error (REASON_NO_POSE, _MEASUREMENT_STALE, _IMPLAUSIBLE_ERROR)"},
    {ExitCode::feedback_lost, "feedback-lost",
     "drive feedback lost during the move, or none at all: the request refused for it within 2 s "
     "(REASON_FEEDBACK_LOST; requests_without_feedback)"},
    {ExitCode::drive_fault, "drive-fault", "a following error or a settle time-out (REASON_FOLLOWING_ERROR, _SETTLE_TIMEOUT)"},
    {ExitCode::stopped, "stopped", "the move was stopped by an abort command, `rrr stop` (REASON_ABORTED)"},
    {ExitCode::controller_restarted, "controller-restarted", "the controller restarted during the move (its boot_id changed)"},
    {ExitCode::timed_out, "timed-out",
     "no controller status within 2 s (no controller answering), or no end of the move reported before --timeout"},
    {ExitCode::controller_fault, "controller-fault",
     "parameters invalid, no usable model, or the controller stalled (REASON_INVALID_PARAMS, _NO_MODEL, _CONTROLLER_STALLED)"},
    {ExitCode::unknown_reason, "unknown-reason", "not converged for a reason code this rrr does not know"},
    {ExitCode::no_progress, "no-progress",
     "the corrections stopped reducing the error (the same error back, or alternating): ended early (REASON_NO_PROGRESS)"},
    {ExitCode::superseded, "superseded",
     "another move request took the controller over before this one ended (its id in the line)"},
    {ExitCode::check_failed, "check-failed", "rrr doctor: a check failed (its FAIL line says what to do)"},
    {ExitCode::drives_not_met, "drives-not-met",
     "rrr drives check: a requirement of the drive contract not met (its NOT MET line on stdout)"},
    {ExitCode::servo_busy, "servo-busy",
     "rrr drives check: another publisher on RRR_SERVO, a controller: nothing sent, or stopped at once"},
    {ExitCode::interrupted, "interrupted", "rrr was interrupted (SIGINT, SIGTERM); the controller may still be moving"},
};

constexpr int code_of(ExitCode c) { return static_cast<int>(c); }

// The exit status for a move that the controller ended with `stop_reason` (controller_status_t
// REASON_*). A refusal before any motion is ExitCode::refused whatever its reason.
constexpr ExitCode exit_for_reason(int8_t stop_reason) {
  using S = rrr_msgs::controller_status_t;
  switch (stop_reason) {
    case S::REASON_CONVERGED: return ExitCode::converged;
    case S::REASON_MAX_ADJUSTMENTS: return ExitCode::max_adjustments;
    case S::REASON_UNREACHABLE:
    case S::REASON_SINGULAR:
    case S::REASON_PROFILE_REFUSED: return ExitCode::unreachable;
    case S::REASON_NO_POSE:
    case S::REASON_MEASUREMENT_STALE:
    case S::REASON_IMPLAUSIBLE_ERROR: return ExitCode::measurements_lost;
    case S::REASON_FEEDBACK_LOST: return ExitCode::feedback_lost;
    case S::REASON_FOLLOWING_ERROR:
    case S::REASON_SETTLE_TIMEOUT: return ExitCode::drive_fault;
    case S::REASON_ABORTED: return ExitCode::stopped;
    case S::REASON_BAD_REQUEST: return ExitCode::refused;
    case S::REASON_INVALID_PARAMS:
    case S::REASON_NO_MODEL:
    case S::REASON_CONTROLLER_STALLED: return ExitCode::controller_fault;
    case S::REASON_NO_PROGRESS: return ExitCode::no_progress;
    default: return ExitCode::unknown_reason;
  }
}

// The table as text for `--help`: "  N  name  meaning" per line.
inline std::string exit_code_table() {
  std::string t = "Exit status:\n";
  for (const auto& row : kExitCodes) {
    std::string n = std::to_string(code_of(row.code));
    t += "  " + std::string(n.size() < 3 ? 3 - n.size() : 0, ' ') + n + "  " + row.name + ": " + row.meaning + "\n";
  }
  return t;
}

// An error that ends the command with its own exit status (one line on stderr, as every error).
class ExitError : public std::runtime_error {
 public:
  ExitError(ExitCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  ExitCode code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

}  // namespace rrr::cli

// The host's side of a move, as the controller's protocol asks it (the paper's step 1 and what
// follows): sends the control model and the move request, repeats the request until the
// controller serves it, follows its status and decides how the move ended: converged or not,
// refused before any motion, superseded by another request, no controller answering, no drives.
// A node like the others, so one client runs in lockstep (the simulated world) and on the wall
// clock (live_move.hpp). It never reads a clock and never records the simulator's truth (that is
// truth_recorder.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/kinematics.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/stage_model.hpp"
#include "rrr_msgs/control_model_t.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/move_request_t.hpp"

namespace rrr::system {

struct MoveJob {
  Pose target{};
  int8_t controller = 0;                 // move_request_t::CONTROLLER_*
  int32_t request_id = 1;
  std::optional<StageModel> model;       // sent on RRR_MODEL before the move, if set
  int32_t model_id = 1;                  // its control_model_t::model_id
  int16_t max_adjustments = 50;          // at least 1 (0 on the wire would be the controller's default)
  double tolerance_xy_mm = 0.01;
  double tolerance_phi_rad = 0;          // 0: the controller's default (10 um / h)
  int64_t start_us = 20000;              // when to send the request (after the processes are up)
  int64_t timeout_us = 120000000;        // give up waiting after this long; > 0
  // Without an answer to the request this long after it first went out (or at the time-out, if
  // sooner), the client says why: no controller status at all, or a controller that refuses for
  // want of drive feedback (0: only at the time-out).
  int64_t answer_window_us = 2000000;
  int64_t trajectory_period_us = 10000;  // truth samples kept every 10 ms (0: none)
};

// How a move ended, from the host's side.
enum class MoveEnd {
  running,
  ended,                 // the controller reported an end of the move: converged or its stop_reason
  refused,               // refused before any motion (last_status.refused_*)
  superseded,            // the controller went on to serve another request (superseded_by)
  controller_restarted,  // its boot id changed during the move: the move is lost
  no_status,             // no controller status within the answer window
  no_drives,             // the controller refused the request for want of drive feedback
  timed_out,             // no end within the time-out
};

struct TruthSample {
  int64_t t_us;
  double x_mm, y_mm, phi_rad;
};

// The simulator's truth over a move, filled by a TruthRecorder where there is one (MoveDriver,
// World); zero elsewhere.
struct TruthOfMove {
  double first_move_error_um = 0;        // |truth - target| at the first evaluation
  double final_error_x_um = 0, final_error_y_um = 0, final_error_phi_urad = 0;
  std::vector<TruthSample> trajectory;
  std::vector<TruthSample> evaluations;  // truth at every evaluation (first move, corrections)
};

struct MoveResult : TruthOfMove {
  MoveEnd end = MoveEnd::running;
  bool finished = false;                 // the controller answered with an end: ended, refused, restarted
  bool timed_out = false;                // no answer that ends the move: no_status, no_drives, timed_out
  bool converged = false;
  bool controller_restarted = false;     // its boot id changed during the move: the move is lost
  int8_t state = 0, reason = 0;          // controller_status_t codes at the end
  int adjustments = 0;
  int32_t superseded_by = 0;             // MoveEnd::superseded: the request the controller serves now
  int32_t requests_without_feedback = 0; // MoveEnd::no_drives: how often it refused this one for that
  int statuses_seen = 0;                 // controller statuses (any request's) since the request went out
  bool measured = false;                 // an evaluation of this move happened (the errors are its)
  double measured_error_x_um = 0, measured_error_y_um = 0;  // the controller's last evaluation
  double sim_time_s = 0;                 // from the request to the end
  rrr_msgs::controller_status_t last_status{};
};

// A stage model as the controller's RRR_MODEL message (lengths in nm, angles in nrad), and a
// job as its move request (utime and seq left 0: set when sent). Values beyond a field's range
// saturate (rrr/convert/convert.hpp); a NaN, or fewer than one adjustment, throws
// std::invalid_argument naming the field.
rrr_msgs::control_model_t model_message(const StageModel& m, int64_t t_us, int64_t seq, int32_t model_id = 1);
rrr_msgs::move_request_t move_message(const MoveJob& job);
// The abort command: the controller stops the cycle it serves (its stop_reason REASON_ABORTED).
rrr_msgs::move_request_t abort_message(int64_t t_us, int64_t seq);

// The controller's rules as the host reads them off a status, each written once:
// the status ends the move it serves (converged, failed, or stopped with a reason);
bool move_ended(const rrr_msgs::controller_status_t& s);
// request `request_id` was refused before any motion (a bound: reach, elbow, tolerance, ...).
bool refused(const rrr_msgs::controller_status_t& s, int32_t request_id);

// An evaluation happened where the controller leaves MEASURING; fed the states of one move's
// statuses in order, step() is true at each.
struct EvaluationTracker {
  int8_t prev_state = -1;
  bool step(int8_t state) {
    const bool evaluated = prev_state == rrr_msgs::controller_status_t::STATE_MEASURING &&
                           state != rrr_msgs::controller_status_t::STATE_MEASURING;
    prev_state = state;
    return evaluated;
  }
};

class MoveClient : public runtime::Node {
 public:
  // Called with every status of this move the controller serves, and whether an evaluation of
  // this move has happened yet (before it, the status's errors are not this move's).
  using Progress = std::function<void(const rrr_msgs::controller_status_t&, bool measured)>;
  // Throws std::invalid_argument if the job's target or tolerances are not numbers, it asks for
  // fewer than one adjustment or its time-out is not positive.
  MoveClient(lcm::LCM& lcm, MoveJob job, Progress progress = {});
  const char* name() const override { return "move client"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override;
  bool busy() const override { return !done(); }
  bool done() const { return result_.end != MoveEnd::running; }
  const MoveJob& job() const { return job_; }
  const MoveResult& result() const { return result_; }
  // When the request first went out (0: not yet).
  int64_t first_sent_us() const { return first_sent_us_; }

 private:
  void take_status(const rrr_msgs::controller_status_t& s);
  void end(MoveEnd e, int64_t t_us);
  void send_move(int64_t t_us);
  void check_answer(int64_t t_us, bool timed_out);
  lcm::LCM& lcm_;
  MoveJob job_;
  Progress progress_;
  rrr_msgs::move_request_t request_;
  runtime::Inbox<rrr_msgs::controller_status_t> status_;
  MoveResult result_;
  EvaluationTracker evaluations_;
  bool model_sent_ = false, move_sent_ = false, acknowledged_ = false;
  int64_t sent_us_ = 0, first_sent_us_ = 0;
  int64_t seq_ = 0;
  int64_t boot_id_ = 0;
  // The controller's count of requests it refused for want of drive feedback, in the first
  // status after the request went out.
  int32_t without_feedback_at_send_ = 0;
  rrr_msgs::controller_status_t latest_{};
};

}  // namespace rrr::system

#include "rrr/system/move_client.hpp"

#include <stdexcept>

#include "rrr/convert/convert.hpp"
#include "rrr/runtime/channels.hpp"

namespace rrr::system {
namespace {

using convert::nm_from_mm;
using convert::nrad64_from_rad;
using convert::nrad_from_rad;
using convert::or_throw;
using S = rrr_msgs::controller_status_t;

// The request travels over UDP: it is repeated this often until the controller serves it.
constexpr int64_t kRepeatUs = 200000;

}  // namespace

rrr_msgs::control_model_t model_message(const StageModel& m, int64_t t_us, int64_t seq, int32_t model_id) {
  rrr_msgs::control_model_t msg{};
  msg.utime = t_us;
  msg.seq = seq;
  msg.model_id = model_id;
  for (int i = 0; i < 3; ++i) {
    const Chain& c = m.chains[i];
    msg.a_nm[i] = or_throw(nm_from_mm(c.a_mm), "model length a");
    msg.b_nm[i] = or_throw(nm_from_mm(c.b_mm), "model length b");
    msg.h_nm[i] = or_throw(nm_from_mm(c.h_mm), "model length h");
    msg.d_nm[i] = or_throw(nm_from_mm(c.d_mm), "model length d");
    msg.alpha_nrad[i] = or_throw(nrad64_from_rad(c.alpha_rad), "model angle alpha");
    msg.beta_nrad[i] = or_throw(nrad64_from_rad(c.beta_rad), "model angle beta");
    msg.zero_offset_nrad[i] = or_throw(nrad64_from_rad(c.zero_offset_rad), "model zero offset");
    msg.elbow[i] = static_cast<int8_t>(c.elbow);
    msg.backlash_nrad[i] = or_throw(nrad_from_rad(c.backlash_rad), "model backlash");
  }
  return msg;
}

rrr_msgs::move_request_t move_message(const MoveJob& job) {
  // On the wire 0 asks for the controller's default (50): a host that means "no correction"
  // must not get fifty.
  if (job.max_adjustments < 1) {
    throw std::invalid_argument("max adjustments " + std::to_string(job.max_adjustments) +
                                ": at least 1 (0 would be the controller's default)");
  }
  rrr_msgs::move_request_t m{};
  m.request_id = job.request_id;
  m.command = rrr_msgs::move_request_t::COMMAND_MOVE;
  m.controller = job.controller;
  m.x_nm = or_throw(nm_from_mm(job.target.x_mm), "target x");
  m.y_nm = or_throw(nm_from_mm(job.target.y_mm), "target y");
  m.phi_nrad = or_throw(nrad_from_rad(job.target.phi_rad), "target phi");
  m.tolerance_xy_nm = or_throw(nm_from_mm(job.tolerance_xy_mm), "tolerance xy");
  m.tolerance_phi_nrad = or_throw(nrad_from_rad(job.tolerance_phi_rad), "tolerance phi");
  m.max_adjustments = job.max_adjustments;
  return m;
}

rrr_msgs::move_request_t abort_message(int64_t t_us, int64_t seq) {
  rrr_msgs::move_request_t m{};
  m.utime = t_us;
  m.seq = seq;
  m.command = rrr_msgs::move_request_t::COMMAND_ABORT;
  return m;
}

bool move_ended(const rrr_msgs::controller_status_t& s) {
  return s.state == S::STATE_CONVERGED || s.state == S::STATE_FAILED ||
         (s.state == S::STATE_IDLE && s.stop_reason != S::REASON_NONE);
}

bool refused(const rrr_msgs::controller_status_t& s, int32_t request_id) {
  return s.refused_request_id == request_id && s.request_id != request_id;
}

MoveClient::MoveClient(lcm::LCM& lcm, MoveJob job, Progress progress)
    : lcm_(lcm),
      job_(std::move(job)),
      progress_(std::move(progress)),
      request_(move_message(job_)),
      status_(lcm, channels::kStatus, 64) {
  if (!(job_.timeout_us > 0)) throw std::invalid_argument("time-out: a positive time (there is no 'no limit')");
}

void MoveClient::send_move(int64_t t_us) {
  rrr_msgs::move_request_t m = request_;
  m.utime = t_us;
  m.seq = ++seq_;
  lcm_.publish(channels::kMove, &m);
  if (!move_sent_) first_sent_us_ = t_us;
  move_sent_ = true;
  sent_us_ = t_us;
}

void MoveClient::end(MoveEnd e, int64_t t_us) {
  result_.end = e;
  result_.finished = e == MoveEnd::ended || e == MoveEnd::refused || e == MoveEnd::controller_restarted ||
                     e == MoveEnd::superseded;
  result_.timed_out = !result_.finished;
  result_.sim_time_s = (t_us - first_sent_us_) * 1e-6;
}

void MoveClient::take_status(const rrr_msgs::controller_status_t& s) {
  if (done() || !move_sent_) return;
  // A controller that restarts forgets the move: say so rather than wait for it.
  if (boot_id_ != 0 && s.boot_id != boot_id_) {
    result_.controller_restarted = true;
    result_.state = s.state;
    result_.reason = S::REASON_ABORTED;
    result_.last_status = s;
    end(MoveEnd::controller_restarted, s.utime);
    return;
  }
  boot_id_ = s.boot_id;
  if (s.utime <= first_sent_us_) return;
  latest_ = s;
  if (result_.statuses_seen++ == 0) without_feedback_at_send_ = s.requests_without_feedback;
  if (refused(s, job_.request_id)) {
    result_.state = S::STATE_FAILED;
    result_.reason = s.refused_reason;
    result_.last_status = s;
    end(MoveEnd::refused, s.utime);
    return;
  }
  // Only statuses published after the request: an earlier move with the same id is not this one.
  if (s.request_id != job_.request_id) {
    // Once it served this request, another id means another request pre-empted it.
    if (acknowledged_ && s.request_id != 0) {
      result_.superseded_by = s.request_id;
      result_.state = s.state;
      end(MoveEnd::superseded, s.utime);
    }
    return;
  }
  acknowledged_ = true;
  result_.last_status = s;
  result_.measured = evaluations_.step(s.state) || result_.measured;
  if (progress_) progress_(s, result_.measured);
  if (move_ended(s)) {
    result_.converged = s.state == S::STATE_CONVERGED;
    result_.state = s.state;
    result_.reason = s.stop_reason;
    result_.adjustments = s.adjustments;
    result_.measured_error_x_um = s.error_x_nm * 1e-3;
    result_.measured_error_y_um = s.error_y_nm * 1e-3;
    end(MoveEnd::ended, s.utime);
  }
}

// No answer within the window (or at the time-out, if that comes first): a silent bus, or a
// controller that refuses without feedback.
void MoveClient::check_answer(int64_t t_us, bool timed_out) {
  const bool window_over = job_.answer_window_us > 0 && t_us - first_sent_us_ >= job_.answer_window_us;
  if (acknowledged_ || !(window_over || timed_out)) return;
  if (result_.statuses_seen == 0) {
    end(MoveEnd::no_status, t_us);
  } else if (latest_.requests_without_feedback > without_feedback_at_send_) {
    result_.requests_without_feedback = latest_.requests_without_feedback - without_feedback_at_send_;
    result_.last_status = latest_;
    end(MoveEnd::no_drives, t_us);
  }
}

void MoveClient::tick(int64_t t_us) {
  status_.take_before(t_us, [&](const rrr_msgs::controller_status_t& s) { take_status(s); });
  if (done()) return;
  if (job_.model && !model_sent_ && t_us >= job_.start_us / 2) {
    const auto m = model_message(*job_.model, t_us, ++seq_, job_.model_id);
    lcm_.publish(channels::kModel, &m);
    model_sent_ = true;
  }
  if (!move_sent_ && t_us >= job_.start_us) send_move(t_us);
  if (move_sent_ && !acknowledged_ && t_us - sent_us_ >= kRepeatUs) send_move(t_us);
  if (!move_sent_) return;
  const bool timed_out = t_us - first_sent_us_ > job_.timeout_us;
  check_answer(t_us, timed_out);
  if (!done() && timed_out) end(MoveEnd::timed_out, t_us);
}

}  // namespace rrr::system

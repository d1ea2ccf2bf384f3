#include "rrr/system/move_driver.hpp"

#include <cmath>

#include "rrr/host/convert.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr_msgs/control_model_t.hpp"
#include "rrr_msgs/move_request_t.hpp"

namespace rrr::system {
namespace {

using core::host::nm_from_mm;
using core::host::nrad64_from_rad;
using core::host::nrad_from_rad;
using core::host::or_throw;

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

MoveDriver::MoveDriver(lcm::LCM& lcm, MoveJob job)
    : lcm_(lcm),
      job_(std::move(job)),
      request_(move_message(job_)),
      status_(lcm, channels::kStatus, 64),
      truth_(lcm, channels::kSimTruth, 64) {}

void MoveDriver::send_move(int64_t t_us) {
  rrr_msgs::move_request_t m = request_;
  m.utime = t_us;
  m.seq = ++seq_;
  lcm_.publish(channels::kMove, &m);
  if (!move_sent_) first_sent_us_ = t_us;
  move_sent_ = true;
  sent_us_ = t_us;
}

void MoveDriver::tick(int64_t t_us) {
  truth_.take_before(t_us, [&](const rrr_msgs::stage_truth_t& s) {
    last_truth_ = s;
    have_truth_ = true;
    if (move_sent_ && !done() && job_.trajectory_period_us > 0 &&
        s.utime - last_sample_us_ >= job_.trajectory_period_us) {
      result_.trajectory.push_back({s.utime, s.x_mm, s.y_mm, s.phi_rad});
      last_sample_us_ = s.utime;
    }
  });
  status_.take_before(t_us, [&](const rrr_msgs::controller_status_t& s) {
    using S = rrr_msgs::controller_status_t;
    if (done() || !move_sent_) return;
    // A controller that restarts forgets the move: say so rather than wait for it.
    if (boot_id_ != 0 && s.boot_id != boot_id_) {
      result_.finished = true;
      result_.controller_restarted = true;
      result_.state = s.state;
      result_.reason = S::REASON_ABORTED;
      result_.last_status = s;
      result_.sim_time_s = (s.utime - first_sent_us_) * 1e-6;
      return;
    }
    boot_id_ = s.boot_id;
    if (s.utime <= first_sent_us_) return;
    // Refused before any motion (a target no chain configuration reaches).
    if (s.refused_request_id == job_.request_id && s.request_id != job_.request_id) {
      result_.finished = true;
      result_.state = S::STATE_FAILED;
      result_.reason = s.refused_reason;
      result_.last_status = s;
      result_.sim_time_s = (s.utime - first_sent_us_) * 1e-6;
      return;
    }
    // Only statuses published after the request: an earlier move with the same id is not this one.
    if (s.request_id != job_.request_id) return;
    acknowledged_ = true;
    result_.last_status = s;
    // An evaluation happened where the controller leaves MEASURING: the truth then is the
    // settled pose the measurement saw.
    const bool evaluated = prev_state_ == S::STATE_MEASURING && s.state != S::STATE_MEASURING;
    prev_state_ = s.state;
    if (evaluated && have_truth_) {
      result_.evaluations.push_back({last_truth_.utime, last_truth_.x_mm, last_truth_.y_mm, last_truth_.phi_rad});
      if (result_.evaluations.size() == 1) {
        result_.first_move_error_um = 1e3 * std::hypot(last_truth_.x_mm - job_.target.x_mm,
                                                       last_truth_.y_mm - job_.target.y_mm);
      }
    }
    if (s.state == S::STATE_CONVERGED || s.state == S::STATE_FAILED ||
        (s.state == S::STATE_IDLE && s.stop_reason != S::REASON_NONE)) {
      result_.finished = true;
      result_.converged = s.state == S::STATE_CONVERGED;
      result_.state = s.state;
      result_.reason = s.stop_reason;
      result_.adjustments = s.adjustments;
      result_.measured_error_x_um = s.error_x_nm * 1e-3;
      result_.measured_error_y_um = s.error_y_nm * 1e-3;
      result_.sim_time_s = (s.utime - first_sent_us_) * 1e-6;
      if (have_truth_) {
        result_.final_error_x_um = 1e3 * (last_truth_.x_mm - job_.target.x_mm);
        result_.final_error_y_um = 1e3 * (last_truth_.y_mm - job_.target.y_mm);
        result_.final_error_phi_urad = 1e6 * (last_truth_.phi_rad - job_.target.phi_rad);
      }
    }
  });
  if (done()) return;
  if (job_.model && !model_sent_ && t_us >= job_.start_us / 2) {
    const auto m = model_message(*job_.model, t_us, ++seq_);
    lcm_.publish(channels::kModel, &m);
    model_sent_ = true;
  }
  if (!move_sent_ && t_us >= job_.start_us) send_move(t_us);
  // The request travels over UDP: repeat it until the controller shows it is serving it.
  if (move_sent_ && !acknowledged_ && t_us - sent_us_ >= 200000) send_move(t_us);
  if (move_sent_ && t_us - first_sent_us_ > job_.timeout_us) {
    result_.timed_out = true;
    result_.sim_time_s = (t_us - first_sent_us_) * 1e-6;
  }
}

}  // namespace rrr::system

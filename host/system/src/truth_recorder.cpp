#include "rrr/system/truth_recorder.hpp"

#include <cmath>

#include "rrr/runtime/channels.hpp"

namespace rrr::system {

TruthRecorder::TruthRecorder(lcm::LCM& lcm, const MoveJob& job)
    : target_(job.target),
      request_id_(job.request_id),
      start_us_(job.start_us),
      period_us_(job.trajectory_period_us),
      status_(lcm, channels::kStatus, 64),
      truth_(lcm, channels::kSimTruth, 64) {}

void TruthRecorder::take_status(const rrr_msgs::controller_status_t& s) {
  if (ended_ || stopped_ || !started_ || s.utime <= started_us_ || s.request_id != request_id_) return;
  // The truth at an evaluation is the settled pose the measurement saw.
  if (evaluations_.step(s.state) && have_truth_) {
    record_.evaluations.push_back({last_truth_.utime, last_truth_.x_mm, last_truth_.y_mm, last_truth_.phi_rad});
    if (record_.evaluations.size() == 1) {
      record_.first_move_error_um = 1e3 * std::hypot(last_truth_.x_mm - target_.x_mm, last_truth_.y_mm - target_.y_mm);
    }
  }
  if (!move_ended(s)) return;
  ended_ = true;
  if (have_truth_) {
    record_.final_error_x_um = 1e3 * (last_truth_.x_mm - target_.x_mm);
    record_.final_error_y_um = 1e3 * (last_truth_.y_mm - target_.y_mm);
    record_.final_error_phi_urad = 1e6 * (last_truth_.phi_rad - target_.phi_rad);
  }
}

void TruthRecorder::tick(int64_t t_us) {
  truth_.take_before(t_us, [&](const rrr_msgs::stage_truth_t& s) {
    last_truth_ = s;
    have_truth_ = true;
    if (started_ && !ended_ && !stopped_ && period_us_ > 0 && s.utime - last_sample_us_ >= period_us_) {
      record_.trajectory.push_back({s.utime, s.x_mm, s.y_mm, s.phi_rad});
      last_sample_us_ = s.utime;
    }
  });
  status_.take_before(t_us, [&](const rrr_msgs::controller_status_t& s) { take_status(s); });
  if (!started_ && t_us >= start_us_) {
    started_ = true;
    started_us_ = t_us;
  }
}

}  // namespace rrr::system

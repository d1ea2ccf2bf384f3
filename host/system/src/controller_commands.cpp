#include "rrr/system/controller_commands.hpp"

#include "rrr/runtime/channels.hpp"
#include "rrr/system/move_client.hpp"

namespace rrr::system {
namespace {

using S = rrr_msgs::controller_status_t;

constexpr int64_t kModelRepeatUs = 500000;
constexpr int64_t kAbortRepeatUs = 200000;

bool in_cycle(int8_t state) {
  return state == S::STATE_MOVING || state == S::STATE_SETTLING || state == S::STATE_MEASURING;
}

}  // namespace

ModelUpload::ModelUpload(lcm::LCM& lcm, const StageModel& model, int32_t model_id, int64_t start_us,
                         int64_t timeout_us)
    : lcm_(lcm),
      model_(model),
      model_id_(model_id),
      start_us_(start_us),
      timeout_us_(timeout_us),
      next_send_us_(start_us),
      status_(lcm, channels::kStatus, 64) {
  model_message(model_, 0, 0, model_id_);  // a NaN throws here, not at the first send
}

void ModelUpload::tick(int64_t t_us) {
  status_.take_before(t_us, [&](const S& s) {
    if (done() || s.last_model_id != model_id_ || s.last_model_result == S::MODEL_NONE) return;
    verdict_ = s.last_model_result;
    answered_ = true;
  });
  if (done() || t_us < start_us_) return;
  if (t_us - start_us_ > timeout_us_) {
    timed_out_ = true;
    return;
  }
  if (t_us >= next_send_us_) {
    const auto m = model_message(model_, t_us, ++seq_, model_id_);
    lcm_.publish(channels::kModel, &m);
    next_send_us_ = t_us + kModelRepeatUs;
  }
}

std::string ModelUpload::refusal() const {
  switch (verdict_) {
    case S::MODEL_ACCEPTED: return "";
    case S::MODEL_NONE: return "no answer from the controller";
    case S::MODEL_BUSY: return "refused: the controller is in a cycle";
    case S::MODEL_INVALID: return "refused: invalid (a length, an elbow, or it does not assemble)";
    case S::MODEL_OUT_OF_RANGE: return "refused: an angle out of range";
    default: return "refused (result " + std::to_string(int(verdict_)) + ")";
  }
}

StopRequest::StopRequest(lcm::LCM& lcm, int64_t start_us, int64_t timeout_us)
    : lcm_(lcm),
      start_us_(start_us),
      timeout_us_(timeout_us),
      next_send_us_(start_us),
      status_(lcm, channels::kStatus, 64) {}

void StopRequest::tick(int64_t t_us) {
  status_.take_before(t_us, [&](const S& s) {
    if (done() || first_sent_us_ == 0 || s.utime <= first_sent_us_) return;
    if (!seen_) before_ = s;
    seen_ = true;
    // The abort takes effect at the controller's next step: the first status after it may
    // still show the cycle.
    if (!in_cycle(s.state)) {
      after_ = s;
      stopped_ = true;
    }
  });
  if (done() || t_us < start_us_) return;
  if (first_sent_us_ != 0 && t_us - first_sent_us_ > timeout_us_) {
    timed_out_ = true;
    return;
  }
  if (t_us >= next_send_us_) {
    const auto m = abort_message(t_us, ++seq_);
    lcm_.publish(channels::kMove, &m);
    if (first_sent_us_ == 0) first_sent_us_ = t_us;
    next_send_us_ = t_us + kAbortRepeatUs;
  }
}

}  // namespace rrr::system

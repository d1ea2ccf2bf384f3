// The two other things the host asks of the controller besides a move: take a control model
// (RRR_MODEL, with its verdict in the status) and stop the cycle it serves (the move request's
// abort command). Nodes like the move client, repeating what they send until the status shows
// it taken, so they run in lockstep and on the wall clock (live_move.hpp) alike.
#pragma once

#include <cstdint>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/stage_model.hpp"
#include "rrr_msgs/controller_status_t.hpp"

namespace rrr::system {

// Sends a model from start_us on (again every 0.5 s: a lost datagram is not the end) until the
// controller's status gives its verdict on it, or timeout_us has passed.
class ModelUpload : public runtime::Node {
 public:
  ModelUpload(lcm::LCM& lcm, const StageModel& model, int32_t model_id, int64_t start_us, int64_t timeout_us);
  const char* name() const override { return "model upload"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override;
  bool busy() const override { return !done(); }
  bool done() const { return answered_ || timed_out_; }
  bool answered() const { return answered_; }
  // controller_status_t::MODEL_* of the answer (MODEL_NONE: none within the time-out).
  int8_t verdict() const { return verdict_; }
  // "" if accepted; otherwise why not, in words.
  std::string refusal() const;

 private:
  lcm::LCM& lcm_;
  StageModel model_;
  int32_t model_id_;
  int64_t start_us_, timeout_us_, next_send_us_;
  int64_t seq_ = 0;
  runtime::Inbox<rrr_msgs::controller_status_t> status_;
  bool answered_ = false, timed_out_ = false;
  int8_t verdict_ = rrr_msgs::controller_status_t::MODEL_NONE;
};

// Sends the abort command from start_us on (again every 0.2 s) until a status published after
// it shows the controller out of a cycle, or no status came within timeout_us.
class StopRequest : public runtime::Node {
 public:
  StopRequest(lcm::LCM& lcm, int64_t start_us, int64_t timeout_us);
  const char* name() const override { return "stop request"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override;
  bool busy() const override { return !done(); }
  bool done() const { return stopped_ || timed_out_; }
  bool stopped() const { return stopped_; }
  // The first status after the abort, and the one that showed the controller stopped.
  const rrr_msgs::controller_status_t& before() const { return before_; }
  const rrr_msgs::controller_status_t& after() const { return after_; }
  bool seen_status() const { return seen_; }

 private:
  lcm::LCM& lcm_;
  int64_t start_us_, timeout_us_, next_send_us_, first_sent_us_ = 0;
  int64_t seq_ = 0;
  runtime::Inbox<rrr_msgs::controller_status_t> status_;
  bool seen_ = false, stopped_ = false, timed_out_ = false;
  rrr_msgs::controller_status_t before_{}, after_{};
};

}  // namespace rrr::system

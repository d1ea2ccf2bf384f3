// What the simulated stage really did during one move, for the experiment's records: its truth
// (RRR_SIM_TRUTH, which only the simulator publishes) sampled along the way, at every evaluation
// the controller made and when it reported the end. A node of its own beside the move client:
// it follows the same status to know when, and never sends anything.
#pragma once

#include <cstdint>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/system/move_client.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/stage_truth_t.hpp"

namespace rrr::system {

class TruthRecorder : public runtime::Node {
 public:
  // Records the move `job` asks for, from its start_us on (when the client sends it).
  TruthRecorder(lcm::LCM& lcm, const MoveJob& job);
  const char* name() const override { return "truth recorder"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override;
  // No more samples: the move ended for the host (a refusal, a time-out) or its clock stops.
  void stop() { stopped_ = true; }
  const TruthOfMove& record() const { return record_; }

 private:
  void take_status(const rrr_msgs::controller_status_t& s);
  Pose target_;
  int32_t request_id_;
  int64_t start_us_, period_us_;
  runtime::Inbox<rrr_msgs::controller_status_t> status_;
  runtime::Inbox<rrr_msgs::stage_truth_t> truth_;
  EvaluationTracker evaluations_;
  bool started_ = false, stopped_ = false, ended_ = false, have_truth_ = false;
  int64_t started_us_ = 0, last_sample_us_ = INT64_MIN / 2;
  rrr_msgs::stage_truth_t last_truth_{};
  TruthOfMove record_;
};

}  // namespace rrr::system

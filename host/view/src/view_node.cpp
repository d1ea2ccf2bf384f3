#include "rrr/view/view_node.hpp"

#include <algorithm>

#include "rrr/bridge/bridge_node.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/system/status_words.hpp"

namespace rrr::view {

ViewNode::ViewNode(lcm::LCM& lcm, const ViewParams& p, ViewShared& shared)
    : lcm_(lcm),
      p_(p),
      shared_(shared),
      preview_(lcm, channels::kVisionPreview, 4),
      pose_(lcm, channels::kPose),
      status_(lcm, channels::kStatus),
      move_(lcm, channels::kMove),
      vision_(lcm, channels::kVisionStatus),
      bridge_(lcm, bridge::kChannelBridgeStatus),
      process_(lcm, channels::kProcess),
      encoder_(lcm, channels::kEncoder) {}

// Only the latest of each channel matters to a person; the status is taken in full, for the trace.
void ViewNode::take_messages(int64_t t_us) {
  std::shared_ptr<const rrr_msgs::vision_preview_t> preview;
  preview_.take_all([&](rrr_msgs::vision_preview_t& m) {
    preview = std::make_shared<const rrr_msgs::vision_preview_t>(std::move(m));
  });
  if (preview) {
    state_.preview = Heard<rrr_msgs::vision_preview_t>{*preview, t_us};
    state_.preview->msg.jpeg.clear();  // the images stay in the shared copy only
    for (auto& mk : state_.preview->msg.markers) mk.png.clear();
    std::lock_guard<std::mutex> lock(shared_.m);
    shared_.preview = preview;
  }
  pose_.take_all([&](const auto& m) { state_.pose = Heard<rrr_msgs::pose_measurement_t>{m, t_us}; });
  status_.take_all([&](const auto& m) { take_status(state_, m, t_us); });
  move_.take_all([&](const auto& m) { take_move_request(state_, m, t_us); });
  vision_.take_all([&](const auto& m) { state_.vision = Heard<rrr_msgs::vision_status_t>{m, t_us}; });
  bridge_.take_all([&](const auto& m) { state_.bridge = Heard<rrr_msgs::serial_bridge_status_t>{m, t_us}; });
  encoder_.take_all([&](const auto& m) { state_.encoder = Heard<rrr_msgs::encoder_feedback_t>{m, t_us}; });
  process_.take_all([&](const auto& m) { state_.processes[m.name] = Heard<rrr_msgs::process_info_t>{m, t_us}; });
  state_.undecodable = static_cast<int64_t>(preview_.undecodable() + pose_.undecodable() + status_.undecodable() +
                                            move_.undecodable() + vision_.undecodable() + bridge_.undecodable() +
                                            process_.undecodable() + encoder_.undecodable());
}

// A stop ends the move client (the controller aborts the cycle); a move replaces the one before
// (the controller serves the newest request).
void ViewNode::start_commands(int64_t t_us) {
  std::deque<Command> commands;
  {
    std::lock_guard<std::mutex> lock(shared_.m);
    commands.swap(shared_.commands);
  }
  for (Command& c : commands) {
    std::string said;
    if (c.stop) {
      move_client_.reset();
      stop_request_ = std::make_unique<system::StopRequest>(lcm_, t_us, p_.stop_timeout_us);
      said = "stop sent";
    } else {
      system::MoveJob job = c.move.job;
      // A fresh id per request, above the last, so no status of an earlier move is taken for it.
      job.request_id = std::max<int32_t>(last_request_id_ + 1, static_cast<int32_t>((t_us / 1000) % 2000000000) + 1);
      last_request_id_ = job.request_id;
      job.model_id = job.request_id;
      job.start_us = t_us;
      job.timeout_us = p_.move_timeout_us;
      job.trajectory_period_us = 0;
      stop_request_.reset();
      move_client_ = std::make_unique<system::MoveClient>(lcm_, job);
      said = "move " + std::to_string(job.request_id) + " sent" +
             (c.move.model_name.empty() ? "" : " with model " + c.move.model_name);
    }
    std::lock_guard<std::mutex> lock(shared_.m);
    ++(c.stop ? shared_.counters.stops_sent : shared_.counters.moves_sent);
    shared_.last_command = said;
  }
}

void ViewNode::follow_commands(int64_t t_us) {
  std::string said;
  if (move_client_) {
    move_client_->tick(t_us);
    if (move_client_->done()) {
      const system::MoveResult& r = move_client_->result();
      said = "move " + std::to_string(move_client_->job().request_id) + ": " +
             (r.converged ? "converged after " + std::to_string(r.adjustments) + " adjustments"
              : r.end == system::MoveEnd::refused ? "refused by the controller"
              : r.end == system::MoveEnd::no_status ? "no controller status (is rrr-controller running?)"
              : r.end == system::MoveEnd::no_drives ? "no drive feedback (is rrr-stage running?)"
              : r.end == system::MoveEnd::superseded ? "superseded by another request"
              : "ended: " + std::string(system::reason_name(r.reason)));
      move_client_.reset();
    }
  }
  if (stop_request_) {
    stop_request_->tick(t_us);
    if (stop_request_->done()) {
      said = stop_request_->stopped() ? "stopped: the controller is out of its cycle"
             : stop_request_->seen_status() ? "stop sent, but the controller still shows a cycle"
                                            : "stop sent, no controller status (is rrr-controller running?)";
      stop_request_.reset();
    }
  }
  if (!said.empty()) {
    std::lock_guard<std::mutex> lock(shared_.m);
    shared_.last_command = said;
  }
}

void ViewNode::tick(int64_t t_us) {
  take_messages(t_us);
  start_commands(t_us);
  follow_commands(t_us);
  if (t_us < next_snapshot_us_) return;
  next_snapshot_us_ = t_us + p_.snapshot_period_us;
  ServerFacts f;
  f.read_only = p_.read_only;
  f.listen = p_.listen;
  {
    std::lock_guard<std::mutex> lock(shared_.m);
    f.counters = shared_.counters;
    f.last_command = shared_.last_command;
  }
  std::string json = snapshot_json(state_, f, t_us);
  std::lock_guard<std::mutex> lock(shared_.m);
  shared_.snapshot = std::move(json);
  ++shared_.snapshot_seq;
}

}  // namespace rrr::view

// What the operator's view knows of the running system: the latest message of each channel it
// listens to, the processes heard on RRR_PROCESS, and the correction trace of the move the
// controller serves; and the JSON snapshot the page draws from it. Pure: the node feeds it the
// messages and the time it heard them; nothing here reads a clock, the bus or a socket.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rrr/system/move_client.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/process_info_t.hpp"
#include "rrr_msgs/serial_bridge_status_t.hpp"
#include "rrr_msgs/vision_preview_t.hpp"
#include "rrr_msgs/vision_status_t.hpp"

namespace rrr::view {

// A message and when the view heard it (its own wall clock, us: ages never mix two clocks).
template <class Msg>
struct Heard {
  Msg msg{};
  int64_t heard_us = 0;
};

// One evaluation of a move (the first movement's, then one per correction): Fig. 19's points.
struct TracePoint {
  int adjustments = 0;  // the evaluation's index: 0 after the first move, k after the k-th correction
  double error_x_um = 0, error_y_um = 0, error_phi_urad = 0;
};

// How the view's own command endpoints have been used: what was sent, what was refused and why.
struct CommandCounters {
  int64_t moves_sent = 0, stops_sent = 0;
  int64_t refused_no_token = 0, refused_bad_token = 0, refused_host = 0, refused_origin = 0;
  int64_t refused_malformed = 0;  // bad numbers, out of range, unknown fields, oversized bodies
};

struct ViewState {
  std::optional<Heard<rrr_msgs::vision_preview_t>> preview;
  std::optional<Heard<rrr_msgs::pose_measurement_t>> pose;
  std::optional<Heard<rrr_msgs::controller_status_t>> status;
  std::optional<Heard<rrr_msgs::move_request_t>> move;   // the last COMMAND_MOVE heard (any sender)
  std::optional<Heard<rrr_msgs::move_request_t>> abort;  // the last COMMAND_ABORT heard
  std::optional<Heard<rrr_msgs::vision_status_t>> vision;
  std::optional<Heard<rrr_msgs::serial_bridge_status_t>> bridge;
  std::optional<Heard<rrr_msgs::encoder_feedback_t>> encoder;
  std::map<std::string, Heard<rrr_msgs::process_info_t>> processes;  // by name
  // The trace of the request the controller serves (reset when it serves another).
  int32_t trace_request_id = 0;
  system::EvaluationTracker evaluations;
  std::vector<TracePoint> trace;
  int64_t undecodable = 0;  // messages on the view's channels that did not decode
};

// A controller status: kept, and where it ends an evaluation its errors join the trace.
void take_status(ViewState& s, const rrr_msgs::controller_status_t& m, int64_t heard_us);
void take_move_request(ViewState& s, const rrr_msgs::move_request_t& m, int64_t heard_us);

// What the page is told about the server itself.
struct ServerFacts {
  bool read_only = false;
  std::string listen;              // "127.0.0.1:8080"
  std::string last_command;        // the last command's outcome in words ("" none)
  CommandCounters counters;
};

// The snapshot the live feed sends (~5 Hz): one JSON object, ages in ms from now_us.
std::string snapshot_json(const ViewState& s, const ServerFacts& f, int64_t now_us);

}  // namespace rrr::view

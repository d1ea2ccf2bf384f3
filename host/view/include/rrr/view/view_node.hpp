// rrr-view's two halves: the node, on the bus thread, which keeps the latest of every channel the
// page shows, builds the snapshot and sends the commands the server has checked (a move through
// the host's move client, a stop through its stop request); and the HTTP server, on its own
// threads, which serves the page, the live feed and the images, and refuses what it must. They
// share only `ViewShared`, under its mutex. The server never touches the bus.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/system/controller_commands.hpp"
#include "rrr/view/requests.hpp"
#include "rrr/view/snapshot.hpp"

namespace httplib {
class Server;
}

namespace rrr::view {

// A command the server has accepted: a move (its form read) or a stop.
struct Command {
  bool stop = false;
  MoveForm move;
};

struct ViewShared {
  std::mutex m;
  std::string snapshot = "{}";
  int64_t snapshot_seq = 0;
  std::shared_ptr<const rrr_msgs::vision_preview_t> preview;
  std::deque<Command> commands;  // at most kMaxQueuedCommands; the node takes them at its tick
  CommandCounters counters;
  std::string last_command;
};
inline constexpr size_t kMaxQueuedCommands = 8;

struct ViewParams {
  bool read_only = false;
  std::string listen;                       // as the page shows it
  int64_t snapshot_period_us = 200000;      // the live feed's rate: 5 Hz
  int64_t move_timeout_us = 120000000;      // a move given up after this long without an end
  int64_t stop_timeout_us = 3000000;
};

class ViewNode : public runtime::Node {
 public:
  ViewNode(lcm::LCM& lcm, const ViewParams& p, ViewShared& shared);
  const char* name() const override { return "view"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override;

 private:
  void take_messages(int64_t t_us);
  void start_commands(int64_t t_us);
  void follow_commands(int64_t t_us);
  lcm::LCM& lcm_;
  ViewParams p_;
  ViewShared& shared_;
  ViewState state_;
  runtime::Inbox<rrr_msgs::vision_preview_t> preview_;
  runtime::Inbox<rrr_msgs::pose_measurement_t> pose_;
  runtime::Inbox<rrr_msgs::controller_status_t> status_;
  runtime::Inbox<rrr_msgs::move_request_t> move_;
  runtime::Inbox<rrr_msgs::vision_status_t> vision_;
  runtime::Inbox<rrr_msgs::serial_bridge_status_t> bridge_;
  runtime::Inbox<rrr_msgs::process_info_t> process_;
  runtime::Inbox<rrr_msgs::encoder_feedback_t> encoder_;
  std::unique_ptr<system::MoveClient> move_client_;
  std::unique_ptr<system::StopRequest> stop_request_;
  int64_t next_snapshot_us_ = 0;
  int32_t last_request_id_ = 0;
};

struct ServerParams {
  ListenAddress listen;
  std::string token;      // moving and stopping need it ("" only with read_only)
  bool read_only = false; // no command endpoint at all
};

// Binds at construction (throws std::runtime_error if it cannot) and serves on its own thread
// until destroyed.
class ViewServer {
 public:
  ViewServer(const ServerParams& p, ViewShared& shared);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;
  int port() const { return port_; }

 private:
  void routes();
  void command_routes();
  ServerParams p_;
  ViewShared& shared_;
  std::unique_ptr<httplib::Server> http_;
  int port_ = 0;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

// The page: one HTML file with its script and style, compiled in (host/view/page/view.html).
extern const char* const kPageHtml;

}  // namespace rrr::view

// The firmware on its serial line as the system's controller: a node that stands where
// rrr-controller stands (NODE_CONTROLLER), takes the controller's four input channels off LCM,
// sends each message on to the firmware in a frame (rrr/wire/frame.hpp) and publishes on LCM,
// byte for byte, the RRR_SERVO and RRR_STATUS frames that come back. It decides nothing about
// control: every check and every step is the firmware's (the core's service_tick). It takes
// the x86 controller's inboxes (same type, codec, sizes and stamps: WireInbox), so each tick
// forwards exactly what rrr-controller would take; it must never drop, reorder or edit one.
// Lockstep: per tick, those messages (take_before, in the order encoders, models, moves, poses),
// then an RRR_SIM_TICK frame, then a bounded wait for the firmware's RRR_SIM_ACK. Real clock:
// messages as they arrive and RRR_CLOCK_SYNC every 100 ms.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "rrr/controller/wire_inbox.hpp"
#include "rrr/core/messages.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr_msgs/serial_bridge_status_t.hpp"

namespace rrr::firmware_link {
class SerialLink;
class QemuProcess;
}

namespace rrr::bridge {

inline constexpr const char* kChannelBridgeStatus = "RRR_BRIDGE_STATUS";  // serial_bridge_status_t

struct BridgeParams {
  bool lockstep = true;                    // steps on RRR_SIM_TICK frames; else the firmware's own timer
  int ack_timeout_ms = 5000;               // lockstep: wait this long (wall clock) for a tick's ack
  int64_t clock_sync_period_us = 100000;   // real clock: RRR_CLOCK_SYNC at least this often
  int64_t status_period_us = 100000;       // RRR_BRIDGE_STATUS at 10 Hz
  int64_t link_timeout_us = 500000;        // real clock: no good frame for this long: link down
  // Real clock: the encoder stream (1 kHz, ~76 bytes a frame) is more than a slow line carries
  // (QEMU's UART takes ~10 kB/s). The newest reading is sent when no more than this many bytes
  // wait unread on the line; older ones it supersedes are counted, never queued. Lockstep sends
  // every reading (the firmware must see what the x86 controller sees).
  int max_backlog_bytes = 256;
  // A lost link (end of file, write error, a missing ack) throws std::runtime_error from tick():
  // a process exits with the reason. A test that kills the firmware on purpose sets this false
  // and reads link_up() instead; tick() then does nothing until attach().
  bool throw_on_link_loss = true;
};

class BridgeNode : public runtime::Node {
 public:
  // `fd`: the serial line (a tty, a QEMU socket), already open; the node does not close it.
  // -1: no line yet (attach() later).
  BridgeNode(lcm::LCM& lcm, int fd, const BridgeParams& p);
  ~BridgeNode() override;
  BridgeNode(const BridgeNode&) = delete;
  BridgeNode& operator=(const BridgeNode&) = delete;

  const char* name() const override { return "serial-bridge"; }
  int8_t id() const override;
  void tick(int64_t t_us) override;
  // Lockstep: the busy flag of the last acknowledgement (a cycle in flight on the firmware).
  bool busy() const override { return busy_; }
  // Real clock: forward what arrived without waiting for the next period.
  bool wants_tick() const override;

  // A new serial line (the firmware restarted): the old one is dropped, counters carry on.
  void attach(int fd);
  // Forget the serial line (the firmware is gone); tick() forwards nothing until attach().
  void detach();
  bool link_up() const { return link_up_; }
  // Why the link went down last ("" if it never did).
  const std::string& link_error() const { return link_error_; }

  const rrr_msgs::serial_bridge_status_t& status() const { return status_; }
  // The firmware's last controller_status_t as published (valid once have_firmware_status()).
  const core::msg::ControllerStatus& firmware_status() const { return fw_status_; }
  bool have_firmware_status() const { return have_fw_status_; }

 private:
  template <class W>
  bool forward(const char* channel, const W& m);
  // Messages that did not decode on LCM go on as empty frames on their channel: the firmware
  // counts them (messages_dropped) at the same tick as the x86 controller counts its own.
  bool forward_undecodable();
  bool send_frame(const char* channel, const uint8_t* msg, size_t n);
  // Reads the line for up to timeout_ms; publishes what came. False if the line failed.
  bool pump(int timeout_ms);
  int backlog_bytes() const;  // bytes written to the line that its reader has not taken
  void on_frame(const char* ch, size_t ch_len, const uint8_t* msg, size_t len);
  void lose_link(const std::string& why);
  void tick_lockstep(int64_t t_us);
  void tick_realtime(int64_t t_us);
  void fill_status(int64_t t_us);

  lcm::LCM& lcm_;
  BridgeParams p_;
  // The same inboxes, sizes and stamps as the x86 controller's (ControllerNode), so that each
  // tick forwards exactly what it would take.
  controller::WireInbox<core::msg::EncoderFeedback> enc_;
  controller::WireInbox<core::msg::ControlModel> model_;
  controller::WireInbox<core::msg::MoveRequest> move_;
  controller::WireInbox<core::msg::PoseMeasurement, controller::pose_stamp> pose_;
  uint64_t undecodable_forwarded_[4] = {};  // per inbox: encoder, model, move, pose
  std::unique_ptr<firmware_link::SerialLink> link_;
  int fd_ = -1;
  bool link_up_ = false;
  std::string link_error_;
  bool busy_ = false;

  // Lockstep.
  int64_t tick_ = 0;            // number of the last RRR_SIM_TICK sent
  bool acked_ = false;
  // Real clock.
  int64_t next_sync_us_ = INT64_MIN;
  int64_t last_frame_us_ = 0;   // tick time of the last good frame (real clock's link watch)
  int64_t now_us_ = 0;
  core::msg::EncoderFeedback pending_encoder_{};  // the newest reading not yet sent
  bool have_pending_encoder_ = false;
  int64_t last_encoder_sent_us_ = INT64_MIN;

  // Counters of the lines already dropped (a link's own counters restart with it).
  uint64_t old_frames_in_ = 0, old_bytes_in_ = 0, old_bytes_out_ = 0;
  uint32_t old_crc_ = 0, old_framing_ = 0, old_overruns_ = 0;
  int64_t frames_out_ = 0;
  int64_t next_status_us_ = 0;
  rrr_msgs::serial_bridge_status_t status_{};
  core::msg::ControllerStatus fw_status_{};
  bool have_fw_status_ = false;
};

// One line for a process's exit report: "link: up=1 downs=0 frames_out=... frames_in=... ...".
std::string format_status(const rrr_msgs::serial_bridge_status_t& s);

// The firmware image under QEMU (netduinoplus2) and the bridge to it, as one node: what
// `rrr-controller --firmware`, `rrr-serial-bridge --firmware` and the in-process World run in
// place of the x86 controller. Lockstep runs QEMU with -icount shift=0 (instruction-counted,
// deterministic time); the real clock without.
struct FirmwareOptions {
  std::string elf;                      // rrr_mcu_firmware.elf
  std::string qemu = "qemu-system-arm";
  int64_t boot_id = 1;                  // the firmware's boot id (its status carries it)
  uint32_t period_us = 1000;            // the firmware's servo period on the real clock
  std::string log_path;                 // QEMU's semihosting output ("# ..." lines); "" : none
  BridgeParams bridge{};                // bridge.lockstep picks the firmware's mode too
};

class FirmwareController : public runtime::Node {
 public:
  FirmwareController(lcm::LCM& lcm, const FirmwareOptions& o);
  ~FirmwareController() override;
  const char* name() const override { return "firmware-controller"; }
  int8_t id() const override { return bridge_->id(); }
  void tick(int64_t t_us) override { bridge_->tick(t_us); }
  bool busy() const override { return bridge_->busy(); }
  bool wants_tick() const override { return bridge_->wants_tick(); }

  BridgeNode& bridge() { return *bridge_; }
  firmware_link::QemuProcess& qemu() { return *qemu_; }

 private:
  std::unique_ptr<firmware_link::QemuProcess> qemu_;
  std::unique_ptr<BridgeNode> bridge_;
};

}  // namespace rrr::bridge

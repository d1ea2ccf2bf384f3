// rrr-serial-bridge: the firmware on a serial line as the system's controller. It stands where
// rrr-controller stands (the controller's channels in and out, NODE_CONTROLLER in lockstep) and
// adds RRR_BRIDGE_STATUS (10 Hz). The line is a tty to the board (--device), a unix socket
// QEMU listens on (--socket), or a QEMU this process starts itself (--firmware).
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "app_common.hpp"
#include "rrr/bridge/bridge_node.hpp"
#include "rrr/bridge/serial_port.hpp"

namespace {

// The bridge as the process's node, with its counters in the exit report.
class Reporting : public rrr::runtime::Node {
 public:
  Reporting(std::unique_ptr<rrr::runtime::Node> node, rrr::bridge::BridgeNode& bridge)
      : node_(std::move(node)), bridge_(bridge) {}
  ~Reporting() override { std::cerr << "rrr-serial-bridge: " << rrr::bridge::format_status(bridge_.status()) << "\n"; }
  const char* name() const override { return node_->name(); }
  int8_t id() const override { return node_->id(); }
  void tick(int64_t t_us) override { node_->tick(t_us); }
  bool busy() const override { return node_->busy(); }
  bool wants_tick() const override { return node_->wants_tick(); }

 private:
  std::unique_ptr<rrr::runtime::Node> node_;
  rrr::bridge::BridgeNode& bridge_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rrr-serial-bridge: the Cortex-M4 controller firmware on a serial line, on LCM"};
  rrr::apps::CommonOptions common;
  // No real-time defaults: the bridge runs beside a board or QEMU, whose placement is the user's
  // (--cpu, --rt-priority, --lock-memory as asked).
  rrr::apps::add_common_options(app, common, rrr::apps::kNoRealtime);
  std::string device, socket, elf, qemu = "qemu-system-arm", qemu_log;
  int baud = 4000000;  // the STM32F405 firmware's (target/mcu/board_stm32f405.cpp)
  int64_t boot_id = 1;
  rrr::bridge::BridgeParams bp;
  auto* o_dev = app.add_option("--device", device, "Serial device to the board (raw 8N1), e.g. /dev/ttyACM0");
  app.add_option("--baud", baud, "Line rate of --device (1 kHz of frames needs about 1 Mbaud)")->capture_default_str();
  auto* o_sock = app.add_option("--socket", socket,
                                "Unix socket of a QEMU started with -chardev socket,id=ser0,path=PATH,server=on "
                                "-serial chardev:ser0");
  auto* o_fw = app.add_option("--firmware", elf, "Start QEMU (netduinoplus2, an STM32F405) on this image: rrr_mcu_firmware.elf");
  app.add_option("--qemu", qemu, "QEMU binary for --firmware")->capture_default_str();
  app.add_option("--qemu-log", qemu_log, "With --firmware: QEMU's and the firmware's own output to this file");
  app.add_option("--boot-id", boot_id, "With --firmware: the firmware's boot id (its status carries it)")
      ->capture_default_str();
  app.add_option("--ack-timeout-ms", bp.ack_timeout_ms, "Lockstep: wait this long for the firmware's acknowledgement")
      ->capture_default_str();
  o_dev->excludes(o_sock, o_fw);
  o_sock->excludes(o_fw);
  app.callback([&] {
    if (device.empty() && socket.empty() && elf.empty()) {
      throw CLI::ValidationError("one of --device, --socket, --firmware is required");
    }
  });
  std::unique_ptr<rrr::bridge::Fd> line;
  namespace ch = rrr::channels;
  rrr::apps::ReadyInfo ready{{ch::kEncoder, ch::kPose, ch::kMove, ch::kModel},
                             {ch::kServo, ch::kStatus, rrr::bridge::kChannelBridgeStatus},
                             {}};
  return rrr::apps::run_app(app, argc, argv, common, ready, [&](lcm::LCM& lcm) -> std::unique_ptr<rrr::runtime::Node> {
    bp.lockstep = common.lockstep;
    if (!elf.empty()) {
      rrr::bridge::FirmwareOptions fo;
      fo.elf = elf;
      fo.qemu = qemu;
      fo.boot_id = boot_id;
      fo.log_path = qemu_log;
      fo.bridge = bp;
      rrr::runtime::OrdinarySchedulingScope ordinary;  // QEMU must not inherit --rt-priority
      auto fw = std::make_unique<rrr::bridge::FirmwareController>(lcm, fo);
      ready.what = "firmware " + elf + " under " + qemu;
      rrr::bridge::BridgeNode& b = fw->bridge();
      return std::make_unique<Reporting>(std::move(fw), b);
    }
    line = std::make_unique<rrr::bridge::Fd>(device.empty() ? rrr::bridge::connect_unix_socket(socket)
                                                            : rrr::bridge::open_tty(device, baud));
    ready.what = device.empty() ? "socket " + socket : "device " + device + " at " + std::to_string(baud) + " baud";
    auto node = std::make_unique<rrr::bridge::BridgeNode>(lcm, line->get(), bp);
    rrr::bridge::BridgeNode& b = *node;
    return std::make_unique<Reporting>(std::move(node), b);
  });
}

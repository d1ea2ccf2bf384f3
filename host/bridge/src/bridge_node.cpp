#include "rrr/bridge/bridge_node.hpp"

#include <sched.h>
#include <sys/ioctl.h>
#include <unistd.h>
#include <termios.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "rrr/firmware_link/qemu.hpp"
#include "rrr/firmware_link/serial_link.hpp"
#include "rrr/wire/lcm_codec.hpp"

namespace rrr::bridge {
namespace {

namespace msg = core::msg;

int32_t clamp32(uint64_t v) { return static_cast<int32_t>(std::min<uint64_t>(v, INT32_MAX)); }

}  // namespace

BridgeNode::BridgeNode(lcm::LCM& lcm, int fd, const BridgeParams& p)
    : lcm_(lcm),
      p_(p),
      enc_(lcm, msg::kChannelEncoder, 64),
      model_(lcm, msg::kChannelModel, 4),
      move_(lcm, msg::kChannelMove, 16),
      pose_(lcm, msg::kChannelPose, 64) {
  status_.lockstep = p_.lockstep ? 1 : 0;
  status_.ack_timeout_ms = p_.ack_timeout_ms;
  status_.link_timeout_us = p_.link_timeout_us;
  status_.max_backlog_bytes = p_.max_backlog_bytes;
  if (fd >= 0) attach(fd);
}

BridgeNode::~BridgeNode() = default;

int8_t BridgeNode::id() const { return msg::SimAck::NODE_CONTROLLER; }

bool BridgeNode::wants_tick() const {
  return !p_.lockstep && (enc_.waiting() + pose_.waiting() + move_.waiting() + model_.waiting()) > 0;
}

void BridgeNode::attach(int fd) {
  detach();
  link_ = std::make_unique<firmware_link::SerialLink>(fd);
  fd_ = fd;
  have_pending_encoder_ = false;
  last_encoder_sent_us_ = INT64_MIN;
  link_up_ = true;
  busy_ = false;
  acked_ = false;
  next_sync_us_ = INT64_MIN;  // the first tick on the new line sends the clock at once
  last_frame_us_ = INT64_MIN;
  ++status_.links_attached;
}

void BridgeNode::detach() {
  if (link_) {
    const auto& d = link_->decoder();
    old_frames_in_ += d.frames_ok;
    old_crc_ += d.crc_errors;
    old_framing_ += d.framing_errors;
    old_overruns_ += d.overruns;
    old_bytes_in_ += link_->bytes_in();
    old_bytes_out_ += link_->bytes_out();
    link_.reset();
    fd_ = -1;
  }
  if (link_up_) ++status_.link_downs;
  link_up_ = false;
  busy_ = false;
}

void BridgeNode::lose_link(const std::string& why) {
  link_error_ = why;
  detach();
  if (p_.throw_on_link_loss) throw std::runtime_error("serial link to the firmware lost: " + why);
}

bool BridgeNode::send_frame(const char* channel, const uint8_t* msg, size_t n) {
  if (!link_) return false;
  if (!link_->send(channel, msg, n)) {
    ++status_.send_failures;
    lose_link(std::string("cannot write a ") + channel + " frame");
    return false;
  }
  ++frames_out_;
  return true;
}

template <class W>
bool BridgeNode::forward(const char* channel, const W& m) {
  // LCM's encoding (the wire codec writes what lcm-gen writes): the bytes the publisher sent,
  // which the inbox decoded whole.
  uint8_t buf[wire::kEncodedSize<W>];
  const size_t n = wire::encode(m, buf, sizeof buf);
  return n != 0 && send_frame(channel, buf, n);
}

bool BridgeNode::forward_undecodable() {
  const uint64_t now[4] = {enc_.undecodable(), model_.undecodable(), move_.undecodable(), pose_.undecodable()};
  const char* channels[4] = {msg::kChannelEncoder, msg::kChannelModel, msg::kChannelMove, msg::kChannelPose};
  static const uint8_t kNothing[1] = {0};
  for (int k = 0; k < 4; ++k) {
    for (; undecodable_forwarded_[k] < now[k]; ++undecodable_forwarded_[k]) {
      if (!send_frame(channels[k], kNothing, 0)) return false;
    }
  }
  return true;
}

void BridgeNode::on_frame(const char* ch, size_t ch_len, const uint8_t* data, size_t len) {
  const std::string_view c(ch, ch_len);
  last_frame_us_ = now_us_;
  if (!link_up_ && link_) link_up_ = true;
  // What the firmware sends is published as it came, once it has decoded whole as its type:
  // a frame that is not one never reaches the bus.
  if (c == msg::kChannelServo) {
    msg::ServoSetpoint m;
    if (!wire::decode(data, len, m)) {
      ++status_.undecodable_frames;
      return;
    }
    lcm_.publish(msg::kChannelServo, data, static_cast<unsigned>(len));
    ++status_.frames_published;
  } else if (c == msg::kChannelStatus) {
    msg::ControllerStatus m;
    if (!wire::decode(data, len, m)) {
      ++status_.undecodable_frames;
      return;
    }
    if (!have_fw_status_ || m.boot_id != fw_status_.boot_id) ++status_.boot_ids_seen;
    fw_status_ = m;
    have_fw_status_ = true;
    status_.firmware_boot_id = m.boot_id;
    lcm_.publish(msg::kChannelStatus, data, static_cast<unsigned>(len));
    ++status_.frames_published;
  } else if (c == msg::kChannelSimAck) {
    msg::SimAck a;
    if (!wire::decode(data, len, a)) {
      ++status_.undecodable_frames;
      return;
    }
    if (p_.lockstep && a.tick == tick_) {
      acked_ = true;
      busy_ = a.busy != 0;
      status_.last_ack_tick = a.tick;
    }
  } else {
    ++status_.unknown_channel_frames;
  }
}

bool BridgeNode::pump(int timeout_ms) {
  if (!link_) return false;
  link_->poll(timeout_ms, [this](const char* ch, size_t ch_len, const uint8_t* data, size_t len) {
    on_frame(ch, ch_len, data, len);
  });
  if (link_->closed()) {
    lose_link("the serial line closed or failed (end of file or read error)");
    return false;
  }
  return true;
}

int BridgeNode::backlog_bytes() const {
  // TIOCOUTQ (SIOCOUTQ on a socket: the same request): unsent bytes of a tty, or bytes the
  // peer of a unix socket has not read yet.
  int n = 0;
  return fd_ >= 0 && ::ioctl(fd_, TIOCOUTQ, &n) == 0 ? n : 0;
}

void BridgeNode::tick(int64_t t_us) {
  now_us_ = t_us;
  if (!link_) {
    // No firmware: what arrives now is not for the next one (a restarted controller starts
    // with empty inboxes too).
    auto drop = [](const auto&) {};
    enc_.take_all(drop);
    model_.take_all(drop);
    move_.take_all(drop);
    pose_.take_all(drop);
    undecodable_forwarded_[0] = enc_.undecodable();
    undecodable_forwarded_[1] = model_.undecodable();
    undecodable_forwarded_[2] = move_.undecodable();
    undecodable_forwarded_[3] = pose_.undecodable();
    busy_ = false;
  } else if (p_.lockstep) {
    tick_lockstep(t_us);
  } else {
    tick_realtime(t_us);
  }
  fill_status(t_us);
  if (t_us >= next_status_us_) {
    next_status_us_ = t_us + p_.status_period_us;
    ++status_.seq;
    lcm_.publish(kChannelBridgeStatus, &status_);
  }
}

void BridgeNode::tick_lockstep(int64_t t_us) {
  // Exactly what the x86 controller takes at this tick, in its order (core::TickMessages).
  bool ok = true;
  auto fwd = [&](const char* ch) {
    return [&, ch](const auto& w) {
      ok = ok && forward(ch, w.m);
      if (ok) ++status_.messages_forwarded;
    };
  };
  enc_.take_before(t_us, fwd(msg::kChannelEncoder));
  model_.take_before(t_us, fwd(msg::kChannelModel));
  move_.take_before(t_us, fwd(msg::kChannelMove));
  pose_.take_before(t_us, fwd(msg::kChannelPose));
  if (!ok || !link_ || !forward_undecodable()) return;
  msg::SimTick tk;
  tk.utime = t_us;
  tk.tick = ++tick_;
  if (!forward(msg::kChannelSimTick, tk)) return;
  acked_ = false;
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + std::chrono::milliseconds(p_.ack_timeout_ms);
  while (!acked_) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      ++status_.ack_timeouts;
      lose_link("no RRR_SIM_ACK of tick " + std::to_string(tick_) + " (t = " + std::to_string(t_us) + " us) within " +
                std::to_string(p_.ack_timeout_ms) + " ms");
      return;
    }
    if (!pump(static_cast<int>(left.count()))) return;
  }
  const int64_t waited_us =
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - start).count();
  status_.worst_ack_us = std::max(status_.worst_ack_us, waited_us);
}

void BridgeNode::tick_realtime(int64_t t_us) {
  if (t_us >= next_sync_us_ || next_sync_us_ == INT64_MIN) {
    msg::SimTick sync;
    sync.utime = t_us;
    sync.tick = -1;
    if (!forward(msg::kChannelClockSync, sync)) return;
    ++status_.clock_syncs;
    next_sync_us_ = t_us + p_.clock_sync_period_us;
  }
  if (last_frame_us_ == INT64_MIN) last_frame_us_ = t_us;  // the new line's grace period starts now
  bool ok = true;
  auto fwd = [&](const char* ch) {
    return [&, ch](const auto& w) {
      ok = ok && forward(ch, w.m);
      if (ok) ++status_.messages_forwarded;
    };
  };
  enc_.take_all([&](const auto& w) {
    if (have_pending_encoder_) ++status_.encoders_superseded;
    pending_encoder_ = w.m;
    have_pending_encoder_ = true;
  });
  const int backlog = backlog_bytes();
  status_.worst_backlog_bytes = std::max(status_.worst_backlog_bytes, backlog);
  if (have_pending_encoder_ && backlog <= p_.max_backlog_bytes) {
    have_pending_encoder_ = false;
    ok = forward(msg::kChannelEncoder, pending_encoder_);
    if (ok) ++status_.messages_forwarded;
    if (ok && last_encoder_sent_us_ != INT64_MIN) {
      status_.worst_encoder_gap_us = std::max(status_.worst_encoder_gap_us, t_us - last_encoder_sent_us_);
    }
    last_encoder_sent_us_ = t_us;
  }
  model_.take_all(fwd(msg::kChannelModel));
  move_.take_all(fwd(msg::kChannelMove));
  pose_.take_all(fwd(msg::kChannelPose));
  if (!ok || !link_ || !forward_undecodable()) return;
  if (!pump(0)) return;
  // A firmware that has gone silent (it sends its status at 50 Hz at least) is down; it comes
  // back up with its next good frame.
  if (link_up_ && t_us - last_frame_us_ > p_.link_timeout_us) {
    link_up_ = false;
    ++status_.link_downs;
    link_error_ = "no frame from the firmware for " + std::to_string((t_us - last_frame_us_) / 1000) + " ms";
  }
}

void BridgeNode::fill_status(int64_t t_us) {
  rrr_msgs::serial_bridge_status_t& s = status_;
  s.utime = t_us;
  s.link_up = link_up_ ? 1 : 0;
  uint64_t frames_in = old_frames_in_, bytes_in = old_bytes_in_, bytes_out = old_bytes_out_;
  uint64_t crc = old_crc_, framing = old_framing_, overruns = old_overruns_;
  if (link_) {
    const auto& d = link_->decoder();
    frames_in += d.frames_ok;
    crc += d.crc_errors;
    framing += d.framing_errors;
    overruns += d.overruns;
    bytes_in += link_->bytes_in();
    bytes_out += link_->bytes_out();
  }
  s.frames_to_firmware = frames_out_;
  s.bytes_to_firmware = static_cast<int64_t>(bytes_out);
  s.frames_from_firmware = static_cast<int64_t>(frames_in);
  s.bytes_from_firmware = static_cast<int64_t>(bytes_in);
  s.crc_errors = clamp32(crc);
  s.framing_errors = clamp32(framing);
  s.overruns = clamp32(overruns);
  s.lcm_undecodable = clamp32(enc_.undecodable() + pose_.undecodable() + move_.undecodable() + model_.undecodable());
  s.lcm_overflowed = clamp32(enc_.overflowed() + pose_.overflowed() + move_.overflowed() + model_.overflowed());
}

std::string format_status(const rrr_msgs::serial_bridge_status_t& s) {
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "link: up=%d downs=%d attached=%d frames_out=%lld bytes_out=%lld frames_in=%lld bytes_in=%lld "
                "crc_errors=%d framing_errors=%d overruns=%d unknown_channel=%d undecodable=%d lcm_undecodable=%d "
                "lcm_overflowed=%d forwarded=%lld published=%lld boot_id=%lld boot_ids_seen=%d ack_timeouts=%d "
                "worst_ack_ms=%.1f encoders_superseded=%lld worst_backlog_bytes=%d worst_encoder_gap_ms=%.1f",
                s.link_up, s.link_downs, s.links_attached, static_cast<long long>(s.frames_to_firmware),
                static_cast<long long>(s.bytes_to_firmware), static_cast<long long>(s.frames_from_firmware),
                static_cast<long long>(s.bytes_from_firmware), s.crc_errors, s.framing_errors, s.overruns,
                s.unknown_channel_frames, s.undecodable_frames, s.lcm_undecodable, s.lcm_overflowed,
                static_cast<long long>(s.messages_forwarded), static_cast<long long>(s.frames_published),
                static_cast<long long>(s.firmware_boot_id), s.boot_ids_seen, s.ack_timeouts, s.worst_ack_us * 1e-3,
                static_cast<long long>(s.encoders_superseded), s.worst_backlog_bytes,
                s.worst_encoder_gap_us * 1e-3);
  return buf;
}

FirmwareController::FirmwareController(lcm::LCM& lcm, const FirmwareOptions& o) {
  firmware_link::QemuOptions q;
  q.elf = o.elf;
  q.qemu = o.qemu;
  q.boot_id = o.boot_id;
  q.period_us = o.period_us;
  q.lockstep = o.bridge.lockstep;
  q.icount = o.bridge.lockstep;  // instruction-counted time only where it must be deterministic
  q.log_path = o.log_path;
  // QEMU is the MCU, not a part of this process: it must not inherit a pin to this process's
  // core (rrr-controller --cpu 0), where it would compete with the bridge and the stage.
  cpu_set_t mine, all;
  CPU_ZERO(&all);
  const long ncpu = ::sysconf(_SC_NPROCESSORS_ONLN);
  for (long c = 0; c < ncpu && c < CPU_SETSIZE; ++c) CPU_SET(static_cast<int>(c), &all);
  const bool pinned = ::sched_getaffinity(0, sizeof mine, &mine) == 0 && ::sched_setaffinity(0, sizeof all, &all) == 0;
  try {
    qemu_ = std::make_unique<firmware_link::QemuProcess>(q);
  } catch (...) {
    if (pinned) ::sched_setaffinity(0, sizeof mine, &mine);
    throw;
  }
  if (pinned) ::sched_setaffinity(0, sizeof mine, &mine);
  bridge_ = std::make_unique<BridgeNode>(lcm, qemu_->fd(), o.bridge);
}

FirmwareController::~FirmwareController() {
  bridge_.reset();  // before the line it reads goes away with QEMU
  qemu_.reset();
}

}  // namespace rrr::bridge

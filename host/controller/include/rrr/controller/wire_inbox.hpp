// runtime::Inbox for the controller's messages decoded by the firmware's codec instead of
// lcm-gen's: the x86 shell and the firmware refuse exactly the same bytes.
#pragma once

#include <cstdint>

#include "rrr/core/intake.hpp"
#include "rrr/core/messages.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/wire/lcm_codec.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"

namespace rrr::controller {

// A message of the core's (W, messages.hpp) as the firmware's codec (rrr::wire) decodes it: the
// element a WireInbox holds.
template <class W>
struct FirmwareCodecMessage {
  W m{};
  int64_t utime = 0;
  // Inbox's decode contract: the bytes used, or < 0 if the buffer is not one whole message.
  int decode(const void* data, int offset, int len) {
    if (offset < 0 || len < offset) return -1;
    if (!wire::decode(static_cast<const uint8_t*>(data) + offset, static_cast<size_t>(len - offset), m)) return -1;
    utime = m.utime;
    return len - offset;
  }
};

inline int64_t pose_stamp(const FirmwareCodecMessage<core::msg::PoseMeasurement>& entry) {
  return core::pose_published_us(entry.m);
}

// The same rule for lcm-gen's type (tools and tests that watch the pose stream).
inline int64_t pose_published_at(const rrr_msgs::pose_measurement_t& m) {
  core::msg::PoseMeasurement p;
  p.utime = m.utime;
  p.processing_us = m.processing_us;
  return core::pose_published_us(p);
}

template <class W,
          int64_t (*Stamp)(const FirmwareCodecMessage<W>&) = runtime::published_at<FirmwareCodecMessage<W>>>
using WireInbox = runtime::Inbox<FirmwareCodecMessage<W>, Stamp>;

// Moves every waiting message stamped before t_us into `out` (cleared first).

template <class W, int64_t (*Stamp)(const FirmwareCodecMessage<W>&), class Vec>
void take_before(WireInbox<W, Stamp>& in, int64_t t_us, Vec& out) {
  out.clear();
  in.take_before(t_us, [&](const FirmwareCodecMessage<W>& entry) { out.push_back(entry.m); });
}

}  // namespace rrr::controller

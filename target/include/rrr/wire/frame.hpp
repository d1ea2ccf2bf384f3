// Framing of LCM messages on a serial line (firmware <-> rrr-serial-bridge): one frame carries one
// encoded message and names its channel, COBS([channel_len][channel][message][CRC-32 LE]) then a
// 0x00 delimiter (docs/wire.md has the layout and an example). The decoder takes one byte at a
// time, never blocks, keeps its buffer inside itself and never allocates, throws or uses float.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rrr/wire/lcm_codec.hpp"

namespace rrr::wire {

inline constexpr std::size_t kMaxChannel = 32;  // channel name bytes, 1..32
inline constexpr std::size_t kCrcBytes = 4;

// Before COBS: channel length byte, channel, message, CRC.
inline constexpr std::size_t kMaxFramePayload = 1 + kMaxChannel + kMaxPayload + kCrcBytes;

// COBS adds one code byte per started run of 254 bytes (and one for an empty input).
constexpr std::size_t cobs_max_encoded(std::size_t n) noexcept { return n + n / 254 + 1; }

// The longest frame on the line, delimiter included: kMaxPayload with a 32-byte channel.
inline constexpr std::size_t kMaxFrame = cobs_max_encoded(kMaxFramePayload) + 1;

// CRC-32 as zlib's crc32(crc, data, n) (IEEE 802.3 polynomial, reflected, initial and final
// complement): crc32("123456789", 9) = 0xCBF43926. Pass a previous result as crc to continue.
uint32_t crc32(const uint8_t* data, std::size_t n, uint32_t crc = 0) noexcept;

// One frame of msg (n bytes) on channel (1..kMaxChannel bytes, no NUL) into out: the bytes
// written, delimiter included, or 0 if cap is too small or an argument is out of range (out's
// content is then unspecified). A FrameDecoder takes messages of up to kMaxPayload bytes.
std::size_t frame_encode(const char* channel, const uint8_t* msg, std::size_t n, uint8_t* out,
                         std::size_t cap) noexcept;

// COBS of n bytes, then the 0x00 delimiter, into out: the bytes written, or 0 if cap is too small
// (or in is null with n > 0). The framing's own encoder, for what frame_encode will not build:
// a tool or test that sends a frame with a wrong CRC or channel byte.
std::size_t cobs_encode(const uint8_t* in, std::size_t n, uint8_t* out, std::size_t cap) noexcept;

// m encoded (lcm_codec.hpp) and framed in one step; 0 as frame_encode.
template <class X>
std::size_t frame_message(const char* channel, const X& m, uint8_t* out, std::size_t cap) noexcept {
  uint8_t msg[kEncodedSize<X>];
  const std::size_t n = encode(m, msg, sizeof msg);
  return n == 0 ? 0 : frame_encode(channel, msg, n, out, cap);
}

// Reassembles frames from a byte stream. push() every received byte; when it returns true a good
// frame has just ended and channel()/message() describe it until the next push(). A bad frame is
// counted once, by its first fault, and dropped; the decoder resynchronises on the next 0x00.
// Delimiters with nothing between them are idle filler (a sender may lead with one after a line
// reset) and are not counted. The state and the logic (frame.cpp) are here; the buffer is in
// BasicFrameDecoder below.
class FrameDecoderState {
 public:
  // The last good frame's channel, NUL-terminated (a channel holding a NUL is refused).
  const char* channel() const noexcept { return channel_; }
  std::size_t channel_len() const noexcept { return channel_len_; }
  bool channel_is(const char* name) const noexcept;  // exactly this name
  std::size_t message_len() const noexcept { return message_len_; }

  // Drop a partly received frame (e.g. after a line reset); the counters are kept.
  void reset() noexcept;

  uint32_t frames_ok = 0;
  uint32_t crc_errors = 0;      // well-formed frame, CRC does not match
  uint32_t framing_errors = 0;  // bad COBS, too short, channel length 0 or > 32, NUL in channel
  uint32_t overruns = 0;        // more payload bytes than the buffer holds before a delimiter

 protected:
  bool push_into(uint8_t* buf, std::size_t cap, uint8_t byte) noexcept;
  std::size_t push_into(uint8_t* buf, std::size_t cap, const uint8_t* bytes, std::size_t n, bool& frame) noexcept;
  std::size_t message_offset() const noexcept { return 1 + channel_len_; }

 private:
  bool end_of_frame(const uint8_t* buf) noexcept;
  bool append(uint8_t* buf, std::size_t cap, uint8_t b) noexcept;

  std::size_t len_ = 0;    // decoded payload bytes so far
  uint8_t left_ = 0;       // data bytes still due in the current COBS block
  uint8_t code_ = 0;       // the current block's code byte (0: none since the delimiter)
  bool skipping_ = false;  // overrun: discard up to the next delimiter
  char channel_[kMaxChannel + 1] = {};
  std::size_t channel_len_ = 0;
  std::size_t message_len_ = 0;
};

// A decoder whose buffer holds kCapacity payload bytes (channel_len byte, channel, message, CRC).
template <std::size_t kCapacity>
class BasicFrameDecoder : public FrameDecoderState {
 public:
  bool push(uint8_t byte) noexcept { return push_into(buf_, kCapacity, byte); }
  // Up to n bytes, as push() of each in turn but faster: stops after a good frame's last byte
  // (frame = true; channel()/message() describe it) and returns how many bytes it took.
  std::size_t push(const uint8_t* bytes, std::size_t n, bool& frame) noexcept {
    return push_into(buf_, kCapacity, bytes, n, frame);
  }
  const uint8_t* message() const noexcept { return buf_ + message_offset(); }

 private:
  uint8_t buf_[kCapacity] = {};
};

// The line's decoder: any message of kMaxPayload bytes on a channel of up to 32 bytes.
struct FrameDecoder : BasicFrameDecoder<kMaxFramePayload> {};

}  // namespace rrr::wire

// The host's end of the firmware's serial line: frames out (rrr/wire/frame.hpp), frames in
// through a wire::FrameDecoder, with byte counts both ways. Works on any connected stream
// descriptor (QemuProcess::fd(), a tty, a socketpair in a test); does not own it.
// Writes never deadlock against a peer that is itself blocked writing: while waiting to write,
// what arrives is read and kept for the next poll().
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rrr/wire/frame.hpp"
#include "rrr/wire/lcm_codec.hpp"

namespace rrr::firmware_link {

class SerialLink {
 public:
  explicit SerialLink(int fd);  // sets fd nonblocking

  // Frames msg (n bytes) on channel and writes the whole frame. false if it cannot be framed
  // (channel or length out of range) or the line is closed; throws std::runtime_error if the
  // peer takes nothing for 30 s.
  bool send(const char* channel, const uint8_t* msg, size_t n);
  template <class X>
  bool send_message(const char* channel, const X& m) {
    uint8_t buf[wire::kEncodedSize<X>];
    const size_t n = wire::encode(m, buf, sizeof buf);
    return n != 0 && send(channel, buf, n);
  }
  // Bytes as they are, unframed (line noise, a truncated frame).
  bool send_bytes(const uint8_t* p, size_t n);

  // Waits up to timeout_ms for frames; calls on_frame(channel, channel_len, msg, len) for each
  // good one, in order. Returns as soon as at least one was delivered (all that had arrived
  // are), or at the time-out (0), or when the line closes. timeout_ms = 0: what is there now.
  template <class F>
  int poll(int timeout_ms, F&& on_frame);

  const wire::FrameDecoder& decoder() const { return dec_; }
  uint64_t bytes_in() const { return bytes_in_; }
  uint64_t bytes_out() const { return bytes_out_; }
  bool closed() const { return closed_; }  // the peer has gone (end of file or an error)

 private:
  // Reads what is there into rx_, waiting up to timeout_ms for the first byte; bytes read.
  size_t read_some(int timeout_ms);
  bool write_all(const uint8_t* p, size_t n);

  int fd_;
  wire::FrameDecoder dec_;
  std::vector<uint8_t> rx_;  // received, not yet through the decoder
  uint64_t bytes_in_ = 0, bytes_out_ = 0;
  bool closed_ = false;
};

// Milliseconds on a monotonic clock (for time-outs).
int64_t monotonic_ms();

template <class F>
int SerialLink::poll(int timeout_ms, F&& on_frame) {
  const int64_t deadline = monotonic_ms() + (timeout_ms > 0 ? timeout_ms : 0);
  int frames = 0;
  for (;;) {
    std::vector<uint8_t> bytes;
    bytes.swap(rx_);  // on_frame may send, and a send may read into rx_: those come after
    for (uint8_t b : bytes) {
      if (dec_.push(b)) {
        ++frames;
        on_frame(dec_.channel(), dec_.channel_len(), dec_.message(), dec_.message_len());
      }
    }
    if (!rx_.empty()) continue;
    if (frames > 0 || closed_) return frames;
    const int64_t left = deadline - monotonic_ms();
    if (read_some(left > 0 ? static_cast<int>(left) : 0) == 0 && left <= 0) return 0;
  }
}

}  // namespace rrr::firmware_link

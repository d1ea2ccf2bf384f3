// Serial framing: COBS around [channel_len][channel][message][CRC-32 LE], 0x00 between frames.
#include "rrr/wire/frame.hpp"

#include <array>

namespace rrr::wire {
namespace {

// Reflected CRC-32 a byte at a time: zlib's 1 KiB table, built at compile time. One look-up per
// byte (about six instructions on the Cortex-M4, against twelve for a nibble table): the line's
// CRC is a large part of the firmware's per-byte cost.
constexpr uint32_t kCrcPolyReflected = 0xEDB88320u;
constexpr auto kCrcTable = [] {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? (c >> 1) ^ kCrcPolyReflected : c >> 1;
    t[i] = c;
  }
  return t;
}();

inline uint32_t crc_byte(uint32_t c, uint8_t b) noexcept { return (c >> 8) ^ kCrcTable[(c ^ b) & 0xFFu]; }

constexpr uint8_t kCobsFullBlock = 0xFF;  // code of a block of 254 non-zero bytes, no zero after

// COBS encoder fed one payload byte at a time. A zero ends the current block (its code counts the
// bytes before the zero, plus one) and opens the next; a block that reaches 254 data bytes is
// closed with code 0xFF and the next one is opened only if another byte comes, so a payload
// ending on a full block carries no extra code byte (the form every decoder reads).
class CobsWriter {
 public:
  CobsWriter(uint8_t* out, std::size_t cap) noexcept : out_(out), cap_(cap) { open(); }

  void put(uint8_t b) noexcept {
    if (!open_) open();
    if (b == 0) {
      close();
      open();
      return;
    }
    write(b);
    if (++code_ == kCobsFullBlock) close();
  }

  // Close the last block and add the delimiter: the frame's length, or 0 if it did not fit.
  std::size_t finish() noexcept {
    if (open_) close();
    write(0);
    return ok_ ? pos_ : 0;
  }

 private:
  void write(uint8_t b) noexcept {
    if (pos_ >= cap_) {
      ok_ = false;
      return;
    }
    out_[pos_++] = b;
  }
  void open() noexcept {
    code_pos_ = pos_;
    code_ = 1;
    open_ = true;
    write(0);  // the code's place, filled by close()
  }
  void close() noexcept {
    if (ok_) out_[code_pos_] = code_;
    open_ = false;
  }

  uint8_t* out_;
  std::size_t cap_;
  std::size_t pos_ = 0;
  std::size_t code_pos_ = 0;
  uint8_t code_ = 1;
  bool open_ = false;
  bool ok_ = true;
};

std::size_t bounded_strlen(const char* s, std::size_t max) noexcept {
  std::size_t n = 0;
  while (n <= max && s[n] != '\0') ++n;
  return n;
}

}  // namespace

uint32_t crc32(const uint8_t* data, std::size_t n, uint32_t crc) noexcept {
  uint32_t c = ~crc;
  for (std::size_t i = 0; i < n; ++i) c = crc_byte(c, data[i]);
  return ~c;
}

namespace {

// COBS of the spans of a frame straight into out, which the caller has checked holds the largest
// encoding (no bounds checks per byte): the same bytes as CobsWriter, in about a third of its
// instructions (the firmware frames every answer it sends).
class FastCobs {
 public:
  explicit FastCobs(uint8_t* out) noexcept : start_(out), o_(out + 1), code_p_(out) {}

  void put(const uint8_t* p, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) {
      const uint8_t b = p[i];
      if (!open_) open();
      if (b == 0) {
        *code_p_ = code_;
        open();
      } else {
        *o_++ = b;
        if (++code_ == kCobsFullBlock) {
          *code_p_ = code_;
          open_ = false;
        }
      }
    }
  }
  std::size_t finish() noexcept {
    if (open_) *code_p_ = code_;
    *o_++ = 0;
    return static_cast<std::size_t>(o_ - start_);
  }

 private:
  void open() noexcept {
    code_p_ = o_++;
    code_ = 1;
    open_ = true;
  }
  uint8_t* start_;
  uint8_t* o_;
  uint8_t* code_p_;
  uint8_t code_ = 1;
  bool open_ = true;
};

}  // namespace

std::size_t frame_encode(const char* channel, const uint8_t* msg, std::size_t n, uint8_t* out,
                         std::size_t cap) noexcept {
  if (channel == nullptr || out == nullptr || (msg == nullptr && n != 0)) return 0;
  const std::size_t channel_len = bounded_strlen(channel, kMaxChannel);
  if (channel_len == 0 || channel_len > kMaxChannel) return 0;
  const uint8_t len_byte = static_cast<uint8_t>(channel_len);
  const auto* ch = reinterpret_cast<const uint8_t*>(channel);
  uint32_t crc = crc32(&len_byte, 1);
  crc = crc32(ch, channel_len, crc);
  crc = crc32(msg, n, crc);
  uint8_t crc_le[kCrcBytes];
  for (std::size_t i = 0; i < kCrcBytes; ++i) crc_le[i] = static_cast<uint8_t>(crc >> (8 * i));
  const std::size_t payload = 1 + channel_len + n + kCrcBytes;
  if (cap >= cobs_max_encoded(payload) + 1) {
    FastCobs w(out);
    w.put(&len_byte, 1);
    w.put(ch, channel_len);
    w.put(msg, n);
    w.put(crc_le, kCrcBytes);
    return w.finish();
  }
  // A buffer that may be too small: the checked writer, byte by byte.
  CobsWriter w(out, cap);
  w.put(len_byte);
  for (std::size_t i = 0; i < channel_len; ++i) w.put(ch[i]);
  for (std::size_t i = 0; i < n; ++i) w.put(msg[i]);
  for (std::size_t i = 0; i < kCrcBytes; ++i) w.put(crc_le[i]);
  return w.finish();
}

std::size_t cobs_encode(const uint8_t* in, std::size_t n, uint8_t* out, std::size_t cap) noexcept {
  if (out == nullptr || (in == nullptr && n != 0)) return 0;
  CobsWriter w(out, cap);
  for (std::size_t i = 0; i < n; ++i) w.put(in[i]);
  return w.finish();
}

bool FrameDecoderState::push_into(uint8_t* buf, std::size_t cap, uint8_t byte) noexcept {
  if (byte == 0) return end_of_frame(buf);
  if (skipping_) return false;
  if (left_ == 0) {
    // A code byte. The block before it, unless full, stood for its bytes and then a zero.
    if (code_ != 0 && code_ != kCobsFullBlock && !append(buf, cap, 0)) return false;
    code_ = byte;
    left_ = static_cast<uint8_t>(byte - 1);
    return false;
  }
  --left_;
  (void)append(buf, cap, byte);
  return false;
}

std::size_t FrameDecoderState::push_into(uint8_t* buf, std::size_t cap, const uint8_t* bytes, std::size_t n,
                                         bool& frame) noexcept {
  frame = false;
  std::size_t k = 0;
  while (k < n) {
    // Inside a block that fits: its data bytes copied in a tight loop, up to a zero (which ends
    // the frame early) or the end of the input. The same effect as push() of each.
    if (left_ != 0 && !skipping_ && len_ + left_ <= cap) {
      const std::size_t run = left_ < n - k ? left_ : n - k;
      std::size_t i = 0;
      for (; i < run && bytes[k + i] != 0; ++i) buf[len_ + i] = bytes[k + i];
      len_ += i;
      left_ = static_cast<uint8_t>(left_ - i);
      k += i;
      if (k == n) return k;
    }
    if (push_into(buf, cap, bytes[k++])) {
      frame = true;
      return k;
    }
  }
  return k;
}

bool FrameDecoderState::append(uint8_t* buf, std::size_t cap, uint8_t b) noexcept {
  if (len_ == cap) {
    ++overruns;
    skipping_ = true;
    return false;
  }
  buf[len_++] = b;
  return true;
}

bool FrameDecoderState::end_of_frame(const uint8_t* buf) noexcept {
  const bool empty = code_ == 0 && !skipping_;
  const bool overrun = skipping_;
  const bool truncated_block = left_ != 0;
  const std::size_t len = len_;
  reset();
  if (empty || overrun) return false;
  if (truncated_block || len < 1 + 1 + kCrcBytes) {
    ++framing_errors;
    return false;
  }
  const std::size_t ch = buf[0];
  if (ch == 0 || ch > kMaxChannel || len < 1 + ch + kCrcBytes) {
    ++framing_errors;
    return false;
  }
  for (std::size_t i = 0; i < ch; ++i) {
    if (buf[1 + i] == 0) {
      ++framing_errors;
      return false;
    }
  }
  const std::size_t body = len - kCrcBytes;
  uint32_t sent = 0;
  for (std::size_t i = 0; i < kCrcBytes; ++i) sent |= uint32_t{buf[body + i]} << (8 * i);
  if (crc32(buf, body) != sent) {
    ++crc_errors;
    return false;
  }
  for (std::size_t i = 0; i < ch; ++i) channel_[i] = static_cast<char>(buf[1 + i]);
  channel_[ch] = '\0';
  channel_len_ = ch;
  message_len_ = body - 1 - ch;
  ++frames_ok;
  return true;
}

void FrameDecoderState::reset() noexcept {
  len_ = 0;
  left_ = 0;
  code_ = 0;
  skipping_ = false;
}

bool FrameDecoderState::channel_is(const char* name) const noexcept {
  if (name == nullptr || channel_len_ == 0) return false;
  std::size_t i = 0;
  for (; i < channel_len_; ++i) {
    if (name[i] != channel_[i]) return false;  // also stops at name's terminator
  }
  return name[i] == '\0';
}

}  // namespace rrr::wire

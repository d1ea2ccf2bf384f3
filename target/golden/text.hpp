// A line builder for the golden scenarios: integers to decimal/hex text in a fixed buffer, and
// a 64-bit FNV-1a hash. No printf (newlib's can allocate), no heap: the same output on x86 and
// on the MCU, byte for byte.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rrr::golden {

// Where finished lines go: stdout on x86, semihosting on the MCU.
struct Sink {
  void (*write_line)(void* ctx, const char* line) = nullptr;  // line without '\n'
  void* ctx = nullptr;
};

class Line {
 public:
  Line& str(const char* s) noexcept {
    while (*s != '\0') put(*s++);
    return *this;
  }
  Line& i64(int64_t v) noexcept {
    sep();
    // Magnitude as unsigned: defined for INT64_MIN too.
    uint64_t m = v < 0 ? uint64_t{0} - static_cast<uint64_t>(v) : static_cast<uint64_t>(v);
    if (v < 0) put('-');
    return digits(m);
  }
  Line& u64(uint64_t v) noexcept {
    sep();
    return digits(v);
  }
  Line& hex(uint64_t v) noexcept {
    sep();
    char tmp[16];
    int n = 0;
    do {
      const auto d = static_cast<unsigned>(v & 15u);
      tmp[n++] = static_cast<char>(d < 10 ? '0' + d : 'a' + (d - 10));
      v >>= 4;
    } while (v != 0);
    while (n > 0) put(tmp[--n]);
    return *this;
  }
  Line& key(const char* s) noexcept {
    sep();
    return str(s);
  }
  void emit(const Sink& sink) noexcept {
    buf_[len_] = '\0';
    if (sink.write_line != nullptr) sink.write_line(sink.ctx, buf_);
    len_ = 0;
  }

 private:
  void sep() noexcept {
    if (len_ > 0) put(' ');
  }
  Line& digits(uint64_t m) noexcept {
    char tmp[20];
    int n = 0;
    do {
      tmp[n++] = static_cast<char>('0' + static_cast<int>(m % 10));
      m /= 10;
    } while (m != 0);
    while (n > 0) put(tmp[--n]);
    return *this;
  }
  void put(char c) noexcept {
    if (len_ + 1 < sizeof buf_) buf_[len_++] = c;
  }
  char buf_[192] = {};
  size_t len_ = 0;
};

struct Fnv64 {
  uint64_t h = 14695981039346656037ull;
  void add(uint64_t v) noexcept {
    for (int i = 0; i < 8; ++i) {
      h ^= (v >> (8 * i)) & 0xFFu;
      h *= 1099511628211ull;
    }
  }
  void add_signed(int64_t v) noexcept { add(static_cast<uint64_t>(v)); }
};

}  // namespace rrr::golden

// LCM's binary encoding of the controller's messages (rrr/core/messages.hpp), byte for byte what
// lcm-gen's code writes and reads: the 8-byte fingerprint, then every field big-endian in
// declaration order, fixed arrays element by element. The firmware and the x86 shell both use it;
// it never allocates, throws or touches floating point, and it refuses anything but a whole
// message of the right type.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "rrr/core/messages.hpp"
// detail::Fields<X>: the one list of X's fields, in the order of its .lcm file, generated from it
// (lcmtypes/gen_core_messages.py). Encoding, decoding, the size and the fingerprint all come from
// it; the fingerprint test against lcm-gen fails on any difference of name, type or length.
#include "rrr/wire/lcm_fields_generated.hpp"

namespace rrr::wire {

namespace detail {

// A field is an LCM primitive or a fixed one-dimensional array of one.
template <class T>
struct Shape {
  using Elem = T;
  static constexpr bool kArray = false;
  static constexpr std::size_t kCount = 1;
};
template <class T, std::size_t N>
struct Shape<std::array<T, N>> {
  using Elem = T;
  static constexpr bool kArray = true;
  static constexpr std::size_t kCount = N;
};

template <class T>
struct LcmType;  // the primitive's name as lcm-gen hashes it
template <>
struct LcmType<int8_t> {
  static constexpr const char* kName = "int8_t";
};
template <>
struct LcmType<int16_t> {
  static constexpr const char* kName = "int16_t";
};
template <>
struct LcmType<int32_t> {
  static constexpr const char* kName = "int32_t";
};
template <>
struct LcmType<int64_t> {
  static constexpr const char* kName = "int64_t";
};

// lcm-gen's hash step, `int64_t v = ((v << 8) ^ (v >> 55)) + c` with an arithmetic shift and a
// signed char c (lcm-gen runs on the host), computed in uint64_t where wrapping is defined.
constexpr uint64_t hash_update(uint64_t v, int8_t c) noexcept {
  const uint64_t sar55 = (v >> 55) | ((v >> 63) != 0 ? ~uint64_t{0} << 9 : uint64_t{0});
  return ((v << 8) ^ sar55) + static_cast<uint64_t>(static_cast<int64_t>(c));
}

// lcm-gen's hash_string_update: the length (as a char), then every character.
constexpr uint64_t hash_string(uint64_t v, const char* s) noexcept {
  std::size_t n = 0;
  while (s[n] != '\0') ++n;
  v = hash_update(v, static_cast<int8_t>(static_cast<uint8_t>(n)));
  for (std::size_t i = 0; i < n; ++i) v = hash_update(v, static_cast<int8_t>(s[i]));
  return v;
}

// An array's size is hashed as the text of the .lcm file: its decimal digits.
constexpr uint64_t hash_decimal(uint64_t v, std::size_t n) noexcept {
  char digits[24] = {};
  std::size_t len = 0;
  do {
    digits[len++] = static_cast<char>('0' + static_cast<int>(n % 10));
    n /= 10;
  } while (n != 0);
  char text[24] = {};
  for (std::size_t i = 0; i < len; ++i) text[i] = digits[len - 1 - i];
  return hash_string(v, text);
}

inline constexpr int8_t kLcmDimensionConst = 0;  // lcm-gen's LCM_CONST: a size fixed in the file

// lcm-gen's lcm_struct_hash (base 0x12345678; per member its name, its primitive type's name,
// the number of dimensions, and per dimension the mode and the size), then, as the generated
// _computeHash does, rotated left by one bit. The struct's own name is not hashed.
template <class X>
constexpr uint64_t fingerprint() noexcept {
  const X m{};
  uint64_t v = 0x12345678;
  auto f = [&v](const char* name, const auto& field) {
    using S = Shape<std::remove_cvref_t<decltype(field)>>;
    v = hash_string(v, name);
    v = hash_string(v, LcmType<typename S::Elem>::kName);
    if constexpr (S::kArray) {
      v = hash_update(v, 1);
      v = hash_update(v, kLcmDimensionConst);
      v = hash_decimal(v, S::kCount);
    } else {
      v = hash_update(v, 0);
    }
  };
  Fields<X>::apply(m, f);
  return (v << 1) | (v >> 63);
}

template <class X>
constexpr std::size_t encoded_size() noexcept {
  const X m{};
  std::size_t n = sizeof(uint64_t);  // the fingerprint
  auto f = [&n](const char*, const auto& field) {
    using S = Shape<std::remove_cvref_t<decltype(field)>>;
    n += sizeof(typename S::Elem) * S::kCount;
  };
  Fields<X>::apply(m, f);
  return n;
}

}  // namespace detail

// Bytes of one encoded message, fingerprint included (lcm-gen's getEncodedSize()).
template <class X>
inline constexpr std::size_t kEncodedSize = detail::encoded_size<X>();

// The type's fingerprint, the message's first 8 bytes (lcm-gen's getHash()).
template <class X>
inline constexpr uint64_t kFingerprint = detail::fingerprint<X>();

// The largest encoded message of all (control_model_t, 163 bytes): what a receive buffer must hold.
inline constexpr std::size_t kMaxPayload = [] {
  const std::size_t sizes[] = {
      kEncodedSize<core::msg::EncoderFeedback>, kEncodedSize<core::msg::PoseMeasurement>,
      kEncodedSize<core::msg::MoveRequest>,     kEncodedSize<core::msg::ControlModel>,
      kEncodedSize<core::msg::ServoSetpoint>,   kEncodedSize<core::msg::ControllerStatus>,
      kEncodedSize<core::msg::SimTick>,         kEncodedSize<core::msg::SimAck>};
  std::size_t n = 0;
  for (std::size_t s : sizes) n = s > n ? s : n;
  return n;
}();

// Encode m into buf: kEncodedSize<X> bytes written, or 0 (nothing written) if cap is smaller or
// buf is null.
std::size_t encode(const core::msg::EncoderFeedback& m, uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode(const core::msg::PoseMeasurement& m, uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode(const core::msg::MoveRequest& m, uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode(const core::msg::ControlModel& m, uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode(const core::msg::ServoSetpoint& m, uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode(const core::msg::ControllerStatus& m, uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode(const core::msg::SimTick& m, uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode(const core::msg::SimAck& m, uint8_t* buf, std::size_t cap) noexcept;

// Decode buf into out: true only if len is exactly kEncodedSize<X> and the first 8 bytes are
// kFingerprint<X>. On false, out is left as it was.
bool decode(const uint8_t* buf, std::size_t len, core::msg::EncoderFeedback& out) noexcept;
bool decode(const uint8_t* buf, std::size_t len, core::msg::PoseMeasurement& out) noexcept;
bool decode(const uint8_t* buf, std::size_t len, core::msg::MoveRequest& out) noexcept;
bool decode(const uint8_t* buf, std::size_t len, core::msg::ControlModel& out) noexcept;
bool decode(const uint8_t* buf, std::size_t len, core::msg::ServoSetpoint& out) noexcept;
bool decode(const uint8_t* buf, std::size_t len, core::msg::ControllerStatus& out) noexcept;
bool decode(const uint8_t* buf, std::size_t len, core::msg::SimTick& out) noexcept;
bool decode(const uint8_t* buf, std::size_t len, core::msg::SimAck& out) noexcept;

}  // namespace rrr::wire

// The wire layer (target/wire/): the codec against lcm-gen's C++ of the same .lcm files, field
// by field and byte by byte, and the serial framing against a reference COBS and CRC-32 written
// here, through good, corrupted, truncated and over-long frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <rrr_msgs/control_model_t.hpp>
#include <rrr_msgs/controller_status_t.hpp>
#include <rrr_msgs/encoder_feedback_t.hpp>
#include <rrr_msgs/move_request_t.hpp>
#include <rrr_msgs/pose_measurement_t.hpp>
#include <rrr_msgs/servo_setpoint_t.hpp>
#include <rrr_msgs/sim_ack_t.hpp>
#include <rrr_msgs/sim_tick_t.hpp>

#include "rrr/wire/frame.hpp"
#include "rrr/wire/lcm_codec.hpp"

namespace {

namespace msg = rrr::core::msg;
namespace wire = rrr::wire;
using Bytes = std::vector<uint8_t>;

// ---- values: uniform, or one of the extremes ---------------------------------------------------
enum class Pick { kMixed, kMin, kMax, kZero, kMinusOne };

class Values {
 public:
  explicit Values(uint64_t seed, Pick pick = Pick::kMixed) : rng_(seed), pick_(pick) {}

  template <class T>
  T next() {
    using L = std::numeric_limits<T>;
    Pick p = pick_;
    if (p == Pick::kMixed) {
      // One value in two uniform over the whole range, the rest the edges of the range.
      switch (rng_() % 8) {
        case 0: p = Pick::kMin; break;
        case 1: p = Pick::kMax; break;
        case 2: p = Pick::kZero; break;
        case 3: p = Pick::kMinusOne; break;
        default: return static_cast<T>(rng_());
      }
    }
    switch (p) {
      case Pick::kMin: return L::min();
      case Pick::kMax: return L::max();
      case Pick::kZero: return T{0};
      default: return T{-1};
    }
  }
  uint64_t raw() { return rng_(); }

 private:
  std::mt19937_64 rng_;
  Pick pick_;
};

// ---- the fields of each .lcm file, listed here independently of lcm_codec.hpp -----------------
// S(name): a scalar; A(name): a fixed array. Their order does not matter here (fields are matched
// by name); the byte comparison with lcm-gen checks the codec's order.
#define ENCODER_FEEDBACK_FIELDS(S, A) \
  S(utime) S(seq) S(boot_id) A(theta_counts) A(following_error_counts) S(fault)
#define POSE_MEASUREMENT_FIELDS(S, A)                                                       \
  S(utime) S(seq) S(x_nm) S(y_nm) S(phi_nrad) S(sigma_x_nm) S(sigma_y_nm) S(sigma_phi_nrad) \
  S(residual_nm) S(markers) S(status) S(processing_us)
#define MOVE_REQUEST_FIELDS(S, A)                                                       \
  S(utime) S(seq) S(request_id) S(command) S(controller) S(x_nm) S(y_nm) S(phi_nrad) \
  S(tolerance_xy_nm) S(tolerance_phi_nrad) S(max_adjustments)
#define CONTROL_MODEL_FIELDS(S, A)                                                       \
  S(utime) S(seq) S(model_id) A(a_nm) A(b_nm) A(h_nm) A(d_nm) A(alpha_nrad) A(beta_nrad) \
  A(zero_offset_nrad) A(elbow) A(backlash_nrad)
#define SERVO_SETPOINT_FIELDS(S, A) \
  S(utime) S(seq) A(theta_counts) S(enabled) S(measurement_utime)
#define CONTROLLER_STATUS_FIELDS(S, A)                                                          \
  S(utime) S(seq) S(boot_id) S(request_id) S(state) S(stop_reason) S(adjustments) S(error_x_nm) \
  S(error_y_nm) S(error_phi_nrad) S(first_move_error_x_nm) S(first_move_error_y_nm) A(kp_q16)  \
  A(ki_q16) A(theta_cmd_counts) S(last_measurement_utime) S(measurements_rejected)              \
  S(messages_dropped) S(refused_request_id) S(refused_reason) S(refused_chain)                  \
  S(refused_limit) S(refused_value) S(model_id) S(last_model_id) S(last_model_result)           \
  S(requests_refused) S(requests_without_feedback) S(encoder_readings_rejected)                 \
  S(inbox_overflows) S(link_crc_errors) S(link_framing_errors) S(link_overruns)
#define SIM_TICK_FIELDS(S, A) S(utime) S(tick)
#define SIM_ACK_FIELDS(S, A) S(utime) S(tick) S(node) S(busy)

#define FILL_S(n) l.n = v.next<std::remove_reference_t<decltype(l.n)>>();
#define FILL_A(n) \
  for (auto& e : l.n) e = v.next<std::remove_reference_t<decltype(e)>>();
#define COPY_S(n) c.n = l.n;
#define COPY_A(n)                                                         \
  static_assert(std::extent_v<decltype(l.n)> == std::tuple_size_v<decltype(c.n)>); \
  for (std::size_t i = 0; i < c.n.size(); ++i) c.n[i] = l.n[i];
#define SAME_S(n)                                                                          \
  if (c.n != l.n) return std::string(#n) + ": " + std::to_string(c.n) + " vs lcm-gen " + \
                         std::to_string(l.n);
#define SAME_A(n)                                                                       \
  for (std::size_t i = 0; i < c.n.size(); ++i)                                          \
    if (c.n[i] != l.n[i])                                                               \
      return std::string(#n) + "[" + std::to_string(i) + "]: " + std::to_string(c.n[i]) + \
             " vs lcm-gen " + std::to_string(l.n[i]);
#define BYTES_S(n) bytes += sizeof(l.n);
#define BYTES_A(n) bytes += sizeof(l.n);

// The generated struct's field n against lcm-gen's field n: element type and length ("" if the
// same), and the generated codec list's entry named n: there once, and the member n itself.
template <class T>
std::string type_name() {
  const char* kind = std::is_floating_point_v<T> ? "float" : std::is_signed_v<T> ? "int" : "uint";
  return kind + std::to_string(8 * sizeof(T));
}
template <class C, class L>
std::string field_mismatch(const char* name) {
  using SC = wire::detail::Shape<C>;
  using EL = std::remove_all_extents_t<L>;
  const std::size_t count = std::rank_v<L> == 0 ? 1 : std::extent_v<L>;
  if (!std::is_same_v<typename SC::Elem, EL>)
    return std::string(name) + ": " + type_name<typename SC::Elem>() + " vs lcm-gen " +
           type_name<EL>() + "; ";
  if (SC::kArray != (std::rank_v<L> == 1) || SC::kCount != count)
    return std::string(name) + ": " + std::to_string(SC::kCount) + " elements vs lcm-gen " +
           std::to_string(count) + "; ";
  return "";
}
using CodecList = std::vector<std::pair<std::string, const void*>>;
std::string listed_as(const CodecList& codec, const char* name, const void* member) {
  int found = 0;
  for (const auto& [n, p] : codec) {
    if (n != name) continue;
    ++found;
    if (p != member) return std::string(name) + ": the codec's entry is another member; ";
  }
  return found == 1 ? "" : std::string(name) + ": " + std::to_string(found) + " codec entries; ";
}
#define SHAPE_S(n)                                                   \
  why += field_mismatch<decltype(c.n), decltype(l.n)>(#n);           \
  why += listed_as(codec, #n, static_cast<const void*>(&c.n));       \
  ++fields;
#define SHAPE_A(n) SHAPE_S(n)

template <class Core>
struct Ops;

#define RRR_OPS(CORE, LCM, FIELDS, CHANNEL)                                        \
  template <>                                                                      \
  struct Ops<msg::CORE> {                                                          \
    using Lcm = rrr_msgs::LCM;                                                     \
    static constexpr const char* kName = #LCM;                                     \
    static const char* channel() { return CHANNEL; }                               \
    static Lcm random(Values& v) {                                                 \
      Lcm l{};                                                                     \
      FIELDS(FILL_S, FILL_A)                                                       \
      return l;                                                                    \
    }                                                                              \
    static msg::CORE to_core(const Lcm& l) {                                       \
      msg::CORE c;                                                                 \
      FIELDS(COPY_S, COPY_A)                                                       \
      return c;                                                                    \
    }                                                                              \
    /* "" if every field is equal, else the first that differs */                  \
    static std::string differ(const msg::CORE& c, const Lcm& l) {                  \
      FIELDS(SAME_S, SAME_A)                                                       \
      return "";                                                                   \
    }                                                                              \
    static std::size_t field_bytes() {                                             \
      const Lcm l{};                                                               \
      std::size_t bytes = 0;                                                       \
      FIELDS(BYTES_S, BYTES_A)                                                     \
      return bytes;                                                                \
    }                                                                              \
    /* "" if the generated struct and codec list agree with lcm-gen on every field */ \
    static std::string schema_mismatch() {                                         \
      const msg::CORE c{};                                                         \
      const Lcm l{};                                                               \
      CodecList codec;                                                             \
      auto collect = [&codec](const char* n, const auto& field) {                  \
        codec.emplace_back(n, static_cast<const void*>(&field));                   \
      };                                                                           \
      wire::detail::Fields<msg::CORE>::apply(c, collect);                          \
      std::string why;                                                             \
      std::size_t fields = 0;                                                      \
      FIELDS(SHAPE_S, SHAPE_A)                                                     \
      if (codec.size() != fields)                                                  \
        why += std::to_string(codec.size()) + " codec entries for " +              \
               std::to_string(fields) + " fields";                                 \
      return why;                                                                  \
    }                                                                              \
  };

RRR_OPS(EncoderFeedback, encoder_feedback_t, ENCODER_FEEDBACK_FIELDS, msg::kChannelEncoder)
RRR_OPS(PoseMeasurement, pose_measurement_t, POSE_MEASUREMENT_FIELDS, msg::kChannelPose)
RRR_OPS(MoveRequest, move_request_t, MOVE_REQUEST_FIELDS, msg::kChannelMove)
RRR_OPS(ControlModel, control_model_t, CONTROL_MODEL_FIELDS, msg::kChannelModel)
RRR_OPS(ServoSetpoint, servo_setpoint_t, SERVO_SETPOINT_FIELDS, msg::kChannelServo)
RRR_OPS(ControllerStatus, controller_status_t, CONTROLLER_STATUS_FIELDS, msg::kChannelStatus)
RRR_OPS(SimTick, sim_tick_t, SIM_TICK_FIELDS, msg::kChannelSimTick)
RRR_OPS(SimAck, sim_ack_t, SIM_ACK_FIELDS, msg::kChannelSimAck)

template <class L>
Bytes lcm_encode(const L& l) {
  Bytes b(static_cast<std::size_t>(l.getEncodedSize()));
  const int n = l.encode(b.data(), 0, static_cast<int>(b.size()));
  EXPECT_EQ(n, static_cast<int>(b.size()));
  return b;
}

template <class X>
Bytes ours(const X& m) {
  Bytes b(wire::kEncodedSize<X> + 16, 0xAA);
  const std::size_t n = wire::encode(m, b.data(), b.size());
  EXPECT_EQ(n, wire::kEncodedSize<X>);
  b.resize(n);
  return b;
}

std::string hex(const Bytes& b) {
  std::ostringstream s;
  for (uint8_t x : b) s << std::hex << std::setw(2) << std::setfill('0') << int{x};
  return s.str();
}

template <class... T>
struct TypeList {};
using AllTypes = TypeList<msg::EncoderFeedback, msg::PoseMeasurement, msg::MoveRequest,
                          msg::ControlModel, msg::ServoSetpoint, msg::ControllerStatus,
                          msg::SimTick, msg::SimAck>;
template <class... T, class F>
void for_each_type(TypeList<T...>, F&& f) {
  (f(static_cast<T*>(nullptr)), ...);
}

template <class X>
class LcmCodec : public ::testing::Test {};
using Messages = ::testing::Types<msg::EncoderFeedback, msg::PoseMeasurement, msg::MoveRequest,
                                  msg::ControlModel, msg::ServoSetpoint, msg::ControllerStatus,
                                  msg::SimTick, msg::SimAck>;
class MessageNames {
 public:
  template <class X>
  static std::string GetName(int) {
    return Ops<X>::kName;
  }
};
TYPED_TEST_SUITE(LcmCodec, Messages, MessageNames);

// ---- the codec ---------------------------------------------------------------------------------

TYPED_TEST(LcmCodec, SizeAndFingerprintAreLcmGens) {
  using X = TypeParam;
  using L = typename Ops<X>::Lcm;
  const L l{};
  EXPECT_EQ(wire::kEncodedSize<X>, static_cast<std::size_t>(l.getEncodedSize()));
  // The test's own field list covers every byte lcm-gen encodes (so no field goes unchecked).
  EXPECT_EQ(8 + Ops<X>::field_bytes(), static_cast<std::size_t>(l.getEncodedSize()));
  EXPECT_EQ(wire::kFingerprint<X>, static_cast<uint64_t>(L::getHash()))
      << std::hex << wire::kFingerprint<X> << " vs lcm-gen " << static_cast<uint64_t>(L::getHash());
  EXPECT_LE(wire::kEncodedSize<X>, wire::kMaxPayload);
}

// The structs and the codec's field lists are generated from the .lcm files
// (lcmtypes/gen_core_messages.py), lcm-gen's types from the same files: every field has
// lcm-gen's element type and length, and the codec lists each field once, as that member. (The
// fingerprint above fails on any such difference too; this names the field.)
TYPED_TEST(LcmCodec, GeneratedStructHasLcmGensFields) {
  EXPECT_EQ(Ops<TypeParam>::schema_mismatch(), "");
}

TYPED_TEST(LcmCodec, RandomMessagesEncodeAsLcmGenAndDecodeItsBytes) {
  using X = TypeParam;
  using L = typename Ops<X>::Lcm;
  Values v(0x5eed0000u + wire::kEncodedSize<X>);
  int failures = 0;
  for (int i = 0; i < 1000 && failures < 5; ++i) {
    const L l = Ops<X>::random(v);
    const X c = Ops<X>::to_core(l);
    const Bytes theirs = lcm_encode(l);
    const Bytes mine = ours(c);
    if (mine != theirs) {
      ADD_FAILURE() << "message " << i << ": ours " << hex(mine) << "\n  lcm-gen " << hex(theirs);
      ++failures;
    }
    X d;  // lcm-gen's bytes through our decoder
    ASSERT_TRUE(wire::decode(theirs.data(), theirs.size(), d)) << "message " << i;
    const std::string why = Ops<X>::differ(d, l);
    if (!why.empty()) {
      ADD_FAILURE() << "message " << i << ": " << why;
      ++failures;
    }
    L back{};  // and ours through lcm-gen's
    ASSERT_EQ(back.decode(mine.data(), 0, static_cast<int>(mine.size())),
              static_cast<int>(mine.size()));
    EXPECT_EQ(lcm_encode(back), theirs) << "message " << i;
  }
  EXPECT_EQ(failures, 0);
}

TYPED_TEST(LcmCodec, ExtremesInEveryField) {
  using X = TypeParam;
  for (const Pick p : {Pick::kMin, Pick::kMax, Pick::kZero, Pick::kMinusOne}) {
    Values v(1, p);
    const auto l = Ops<X>::random(v);
    const Bytes theirs = lcm_encode(l);
    EXPECT_EQ(ours(Ops<X>::to_core(l)), theirs) << "pick " << static_cast<int>(p);
    X d;
    ASSERT_TRUE(wire::decode(theirs.data(), theirs.size(), d));
    EXPECT_EQ(Ops<X>::differ(d, l), "") << "pick " << static_cast<int>(p);
  }
}

TYPED_TEST(LcmCodec, DecodeRefusesAWrongLengthAndLeavesOutAlone) {
  using X = TypeParam;
  Values v(7);
  const auto sent = Ops<X>::random(v);
  Bytes b = lcm_encode(sent);
  const auto before = Ops<X>::random(v);  // what `out` holds before the refused decodes
  X out = Ops<X>::to_core(before);

  EXPECT_FALSE(wire::decode(b.data(), b.size() - 1, out)) << "truncated by one byte";
  b.push_back(0);
  EXPECT_FALSE(wire::decode(b.data(), b.size(), out)) << "one trailing byte";
  EXPECT_FALSE(wire::decode(b.data(), 0, out));
  EXPECT_FALSE(wire::decode(nullptr, wire::kEncodedSize<X>, out));
  EXPECT_EQ(Ops<X>::differ(out, before), "");
  b.pop_back();
  ASSERT_TRUE(wire::decode(b.data(), b.size(), out)) << "the same bytes at the right length";
  EXPECT_EQ(Ops<X>::differ(out, sent), "");
}

TYPED_TEST(LcmCodec, DecodeRefusesAnotherTypesBytes) {
  using X = TypeParam;
  Values v(11);
  Bytes mine = lcm_encode(Ops<X>::random(v));
  int others = 0;
  for_each_type(AllTypes{}, [&](auto* tag) {
    using Y = std::remove_pointer_t<decltype(tag)>;
    if constexpr (!std::is_same_v<X, Y>) {
      ++others;
      X out;
      // Y's own message, whatever its length.
      const Bytes theirs = lcm_encode(Ops<Y>::random(v));
      EXPECT_FALSE(wire::decode(theirs.data(), theirs.size(), out)) << Ops<Y>::kName;
      // X's body at X's length behind Y's fingerprint.
      Bytes forged = mine;
      const uint64_t h = static_cast<uint64_t>(Ops<Y>::Lcm::getHash());
      for (std::size_t i = 0; i < 8; ++i) forged[i] = static_cast<uint8_t>(h >> (56 - 8 * i));
      EXPECT_FALSE(wire::decode(forged.data(), forged.size(), out)) << Ops<Y>::kName;
    }
  });
  EXPECT_EQ(others, 7);
  X out;
  EXPECT_TRUE(wire::decode(mine.data(), mine.size(), out));
  // One flipped bit in the fingerprint is refused too.
  mine[3] ^= 0x10;
  EXPECT_FALSE(wire::decode(mine.data(), mine.size(), out));
}

TYPED_TEST(LcmCodec, EncodeRefusesASmallBuffer) {
  using X = TypeParam;
  Values v(13);
  const X c = Ops<X>::to_core(Ops<X>::random(v));
  Bytes b(wire::kEncodedSize<X>, 0xAA);
  EXPECT_EQ(wire::encode(c, b.data(), b.size() - 1), 0u);
  EXPECT_EQ(b, Bytes(wire::kEncodedSize<X>, 0xAA)) << "nothing written";
  EXPECT_EQ(wire::encode(c, nullptr, b.size()), 0u);
  EXPECT_EQ(wire::encode(c, b.data(), b.size()), wire::kEncodedSize<X>);
}

TEST(LcmCodecConstants, EveryConstantIsLcmGens) {
  using P = rrr_msgs::pose_measurement_t;
  using M = rrr_msgs::move_request_t;
  using C = rrr_msgs::controller_status_t;
  using A = rrr_msgs::sim_ack_t;
  EXPECT_EQ(msg::PoseMeasurement::STATUS_OK, P::STATUS_OK);
  EXPECT_EQ(msg::PoseMeasurement::STATUS_TWO_MARKERS, P::STATUS_TWO_MARKERS);
  EXPECT_EQ(msg::PoseMeasurement::STATUS_NO_POSE, P::STATUS_NO_POSE);
  EXPECT_EQ(msg::MoveRequest::COMMAND_MOVE, M::COMMAND_MOVE);
  EXPECT_EQ(msg::MoveRequest::COMMAND_ABORT, M::COMMAND_ABORT);
  EXPECT_EQ(msg::MoveRequest::CONTROLLER_FUZZY_PI, M::CONTROLLER_FUZZY_PI);
  EXPECT_EQ(msg::MoveRequest::CONTROLLER_PI, M::CONTROLLER_PI);
#define SAME_CONSTANT(N) EXPECT_EQ(msg::ControllerStatus::N, C::N) << #N;
  SAME_CONSTANT(STATE_IDLE) SAME_CONSTANT(STATE_MOVING) SAME_CONSTANT(STATE_SETTLING)
  SAME_CONSTANT(STATE_MEASURING) SAME_CONSTANT(STATE_CONVERGED) SAME_CONSTANT(STATE_FAILED)
  SAME_CONSTANT(STATE_HOLD)
  SAME_CONSTANT(REASON_NONE) SAME_CONSTANT(REASON_CONVERGED) SAME_CONSTANT(REASON_MAX_ADJUSTMENTS)
  SAME_CONSTANT(REASON_UNREACHABLE) SAME_CONSTANT(REASON_SINGULAR)
  SAME_CONSTANT(REASON_MEASUREMENT_STALE) SAME_CONSTANT(REASON_NO_POSE)
  SAME_CONSTANT(REASON_ABORTED) SAME_CONSTANT(REASON_FEEDBACK_LOST)
  SAME_CONSTANT(REASON_BAD_REQUEST) SAME_CONSTANT(REASON_FOLLOWING_ERROR)
  SAME_CONSTANT(REASON_SETTLE_TIMEOUT) SAME_CONSTANT(REASON_IMPLAUSIBLE_ERROR)
  SAME_CONSTANT(REASON_PROFILE_REFUSED) SAME_CONSTANT(REASON_INVALID_PARAMS)
  SAME_CONSTANT(REASON_NO_MODEL) SAME_CONSTANT(REASON_CONTROLLER_STALLED) SAME_CONSTANT(REASON_NO_PROGRESS)
  SAME_CONSTANT(MODEL_NONE) SAME_CONSTANT(MODEL_ACCEPTED) SAME_CONSTANT(MODEL_BUSY)
  SAME_CONSTANT(MODEL_INVALID) SAME_CONSTANT(MODEL_OUT_OF_RANGE)
  SAME_CONSTANT(LIMIT_NONE) SAME_CONSTANT(LIMIT_REACH) SAME_CONSTANT(LIMIT_CONDITION)
  SAME_CONSTANT(LIMIT_ELBOW) SAME_CONSTANT(LIMIT_TOLERANCE) SAME_CONSTANT(LIMIT_ADJUSTMENTS)
  SAME_CONSTANT(LIMIT_COMMAND)
#undef SAME_CONSTANT
  EXPECT_EQ(msg::SimAck::NODE_CONTROLLER, A::NODE_CONTROLLER);
  EXPECT_EQ(msg::SimAck::NODE_VISION, A::NODE_VISION);
  EXPECT_EQ(msg::SimAck::NODE_STAGE, A::NODE_STAGE);
}

TEST(LcmCodecConstants, MaxPayloadIsTheLargestMessage) {
  std::size_t largest = 0;
  for_each_type(AllTypes{}, [&](auto* tag) {
    using X = std::remove_pointer_t<decltype(tag)>;
    largest = std::max(largest, static_cast<std::size_t>(typename Ops<X>::Lcm{}.getEncodedSize()));
  });
  EXPECT_EQ(wire::kMaxPayload, largest);
  const rrr_msgs::control_model_t model{};
  EXPECT_EQ(wire::kMaxPayload, static_cast<std::size_t>(model.getEncodedSize()));
}

// ---- references for the framing: bitwise CRC-32 and textbook COBS -----------------------------

uint32_t ref_crc32(const Bytes& b) {
  uint32_t c = 0xFFFFFFFFu;
  for (uint8_t x : b) {
    c ^= x;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return ~c;
}

// Cheshire and Baker's COBS, written out the simple way: split at zeros, blocks of <= 254 bytes.
Bytes ref_cobs(const Bytes& in) {
  Bytes out;
  std::size_t code_at = 0;
  out.push_back(0);
  uint8_t code = 1;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = out.size();
      out.push_back(0);
      code = 1;
      continue;
    }
    out.push_back(in[i]);
    if (++code == 0xFF) {
      out[code_at] = code;
      code = 1;
      if (i + 1 < in.size()) {  // no extra block after a full one at the very end
        code_at = out.size();
        out.push_back(0);
      }
    }
  }
  if (out[code_at] == 0) out[code_at] = code;  // the open last block
  return out;
}

Bytes payload_of(const std::string& channel, const Bytes& m) {
  Bytes p;
  p.push_back(static_cast<uint8_t>(channel.size()));
  p.insert(p.end(), channel.begin(), channel.end());
  p.insert(p.end(), m.begin(), m.end());
  const uint32_t crc = ref_crc32(p);
  for (int i = 0; i < 4; ++i) p.push_back(static_cast<uint8_t>(crc >> (8 * i)));
  return p;
}

Bytes ref_frame(const std::string& channel, const Bytes& m) {
  Bytes f = ref_cobs(payload_of(channel, m));
  f.push_back(0);
  return f;
}

Bytes frame(const std::string& channel, const Bytes& m) {
  Bytes f(m.size() + 64 + m.size() / 254 + 1, 0xAA);
  const std::size_t n = wire::frame_encode(channel.c_str(), m.data(), m.size(), f.data(), f.size());
  EXPECT_GT(n, 0u);
  f.resize(n);
  return f;
}

struct Totals {
  uint32_t ok, crc, framing, overrun;
  uint32_t errors() const { return crc + framing + overrun; }
};
Totals totals(const wire::FrameDecoderState& d) {
  return {d.frames_ok, d.crc_errors, d.framing_errors, d.overruns};
}

// Push every byte; the number of pushes that reported a good frame.
template <class D>
int feed(D& d, const Bytes& bytes) {
  int good = 0;
  for (uint8_t b : bytes) good += d.push(b) ? 1 : 0;
  return good;
}

Bytes random_bytes(std::mt19937_64& rng, std::size_t n, bool nonzero) {
  Bytes b(n);
  for (auto& x : b) {
    x = static_cast<uint8_t>(rng());
    if (nonzero && x == 0) x = 1;
  }
  return b;
}

TEST(Crc32, IsZlibsCrc32) {
  const char* check = "123456789";
  EXPECT_EQ(wire::crc32(reinterpret_cast<const uint8_t*>(check), 9), 0xCBF43926u);
  EXPECT_EQ(wire::crc32(nullptr, 0), 0u);
  std::mt19937_64 rng(3);
  for (std::size_t n : {1u, 2u, 3u, 17u, 255u, 1000u}) {
    const Bytes b = random_bytes(rng, n, false);
    EXPECT_EQ(wire::crc32(b.data(), n), ref_crc32(b)) << n;
    const std::size_t half = n / 2;  // continued in two parts, as zlib's crc32(crc, ...)
    const uint32_t first = wire::crc32(b.data(), half);
    EXPECT_EQ(wire::crc32(b.data() + half, n - half, first), ref_crc32(b)) << n;
  }
}

// ---- frames ------------------------------------------------------------------------------------

TYPED_TEST(LcmCodec, FramesRoundTrip) {
  using X = TypeParam;
  Values v(17);
  wire::FrameDecoder d;
  for (int i = 0; i < 200; ++i) {
    const auto l = Ops<X>::random(v);
    const X c = Ops<X>::to_core(l);
    Bytes f(wire::kMaxFrame + 8);
    const std::size_t n = wire::frame_message(Ops<X>::channel(), c, f.data(), f.size());
    ASSERT_GT(n, 0u);
    f.resize(n);
    EXPECT_LE(n, wire::kMaxFrame);
    EXPECT_EQ(f, ref_frame(Ops<X>::channel(), lcm_encode(l))) << "reference layout, message " << i;
    for (std::size_t k = 0; k + 1 < n; ++k) ASSERT_NE(f[k], 0) << "a 0x00 inside, at " << k;
    ASSERT_EQ(f.back(), 0);
    for (std::size_t k = 0; k + 1 < n; ++k) ASSERT_FALSE(d.push(f[k])) << "a frame before its end";
    ASSERT_TRUE(d.push(0)) << "message " << i;
    EXPECT_TRUE(d.channel_is(Ops<X>::channel()));
    EXPECT_STREQ(d.channel(), Ops<X>::channel());
    EXPECT_EQ(d.channel_len(), std::strlen(Ops<X>::channel()));
    ASSERT_EQ(d.message_len(), wire::kEncodedSize<X>);
    X out;
    ASSERT_TRUE(wire::decode(d.message(), d.message_len(), out));
    EXPECT_EQ(Ops<X>::differ(out, l), "") << "message " << i;
  }
  EXPECT_EQ(d.frames_ok, 200u);
  EXPECT_EQ(totals(d).errors(), 0u);
}

TEST(Frame, SizesOfEveryMessage) {
  // What the line carries per message (printed for docs/wire.md), each within kMaxFrame.
  for_each_type(AllTypes{}, [&](auto* tag) {
    using X = std::remove_pointer_t<decltype(tag)>;
    Bytes f(wire::kMaxFrame);
    const std::size_t n = wire::frame_message(Ops<X>::channel(), X{}, f.data(), f.size());
    EXPECT_GT(n, 0u);
    EXPECT_LE(n, wire::kMaxFrame);
    std::printf("%-20s %-15s message %3zu B, frame %3zu B\n", Ops<X>::kName, Ops<X>::channel(),
                wire::kEncodedSize<X>, n);
  });
  std::printf("kMaxPayload %zu B, kMaxFramePayload %zu B, kMaxFrame %zu B\n", wire::kMaxPayload,
              wire::kMaxFramePayload, wire::kMaxFrame);
  // The longest frame the decoder takes: kMaxPayload on a 32-byte channel, no zero to spare.
  const std::string ch32(32, 'C');
  const Bytes big(wire::kMaxPayload, 0x5A);
  const Bytes f = frame(ch32, big);
  EXPECT_LE(f.size(), wire::kMaxFrame);
  wire::FrameDecoder d;
  EXPECT_EQ(feed(d, f), 1);
  EXPECT_EQ(d.message_len(), wire::kMaxPayload);
  EXPECT_EQ(Bytes(d.message(), d.message() + d.message_len()), big);
}

// COBS at its edges: zero runs, and non-zero runs of 253..256 and 508..510 bytes placed at every
// offset so that the 254-byte block boundary falls before, on and after the end of the payload.
TEST(Frame, CobsEdges) {
  wire::BasicFrameDecoder<2048> d;
  std::mt19937_64 rng(19);
  std::vector<Bytes> messages;
  for (std::size_t n = 0; n <= 600; ++n) messages.push_back(random_bytes(rng, n, true));
  for (std::size_t n = 0; n <= 600; n += 7) messages.push_back(Bytes(n, 0));
  for (std::size_t run : {253u, 254u, 255u, 256u, 508u, 509u, 510u}) {
    for (std::size_t zeros : {1u, 2u, 3u, 300u}) {
      Bytes m = random_bytes(rng, run, true);
      m.insert(m.end(), zeros, 0);
      Bytes tail = random_bytes(rng, run, true);
      m.insert(m.end(), tail.begin(), tail.end());
      m.insert(m.begin(), zeros, 0);
      messages.push_back(m);
    }
  }
  for (const Bytes& m : messages) {
    const Bytes f = frame("RRR_EDGE", m);
    ASSERT_EQ(f, ref_frame("RRR_EDGE", m)) << "message of " << m.size() << " bytes";
    const std::size_t payload = 1 + 8 + m.size() + 4;
    EXPECT_LE(f.size(), wire::cobs_max_encoded(payload) + 1) << m.size();
    for (std::size_t k = 0; k + 1 < f.size(); ++k) ASSERT_NE(f[k], 0) << m.size();
    const uint32_t before = d.frames_ok;
    ASSERT_EQ(feed(d, f), 1) << "message of " << m.size() << " bytes";
    EXPECT_EQ(d.frames_ok, before + 1);
    ASSERT_EQ(Bytes(d.message(), d.message() + d.message_len()), m) << m.size();
  }
  EXPECT_EQ(totals(d).errors(), 0u);
}

// cobs_encode is the framing's own COBS: known vectors, a payload ending on a full block (no
// extra code byte, as frame_encode), and the frame of a message byte for byte.
TEST(Frame, CobsEncodeIsTheFramesOwn) {
  using V = std::vector<uint8_t>;
  auto enc = [](const V& in) {
    V out(wire::cobs_max_encoded(in.size()) + 1);
    out.resize(wire::cobs_encode(in.data(), in.size(), out.data(), out.size()));
    return out;
  };
  EXPECT_EQ(enc({}), (V{0x01, 0x00}));
  EXPECT_EQ(enc({0x00}), (V{0x01, 0x01, 0x00}));
  EXPECT_EQ(enc({0x11, 0x22, 0x00, 0x33}), (V{0x03, 0x11, 0x22, 0x02, 0x33, 0x00}));
  V full(254, 0x01);
  V want(256, 0x01);
  want.front() = 0xFF;
  want.back() = 0x00;
  EXPECT_EQ(enc(full), want);
  full.push_back(0x02);  // one more byte opens a second block: code 2, the byte
  want.back() = 0x02;
  want.push_back(0x02);
  want.push_back(0x00);
  EXPECT_EQ(enc(full), want);
  // The frame of a message: [len][channel][message][CRC-32 LE], COBS-encoded.
  const char* ch = "RRR_SERVO";
  const V msg{1, 0, 2, 0, 0, 3};
  V payload;
  payload.push_back(static_cast<uint8_t>(std::strlen(ch)));
  for (const char* c = ch; *c != '\0'; ++c) payload.push_back(static_cast<uint8_t>(*c));
  for (uint8_t b : msg) payload.push_back(b);
  const uint32_t crc = wire::crc32(payload.data(), payload.size());
  for (int i = 0; i < 4; ++i) payload.push_back(static_cast<uint8_t>(crc >> (8 * i)));
  V frame(wire::kMaxFrame);
  frame.resize(wire::frame_encode(ch, msg.data(), msg.size(), frame.data(), frame.size()));
  EXPECT_EQ(enc(payload), frame);
  // Too small a buffer, or no input with a length: 0.
  uint8_t small[3];
  EXPECT_EQ(wire::cobs_encode(msg.data(), msg.size(), small, sizeof small), 0u);
  EXPECT_EQ(wire::cobs_encode(nullptr, 1, small, sizeof small), 0u);
  EXPECT_EQ(wire::cobs_encode(nullptr, 0, small, sizeof small), 2u);
}

TEST(Frame, EncodeRefusesBadArgumentsAndSmallBuffers) {
  const Bytes m = {1, 2, 3, 0, 5};
  Bytes out(64);
  EXPECT_EQ(wire::frame_encode("", m.data(), m.size(), out.data(), out.size()), 0u);
  EXPECT_EQ(wire::frame_encode(std::string(33, 'x').c_str(), m.data(), m.size(), out.data(),
                               out.size()), 0u);
  EXPECT_GT(wire::frame_encode(std::string(32, 'x').c_str(), m.data(), m.size(), out.data(),
                               out.size()), 0u);
  EXPECT_EQ(wire::frame_encode(nullptr, m.data(), m.size(), out.data(), out.size()), 0u);
  EXPECT_EQ(wire::frame_encode("A", nullptr, 1, out.data(), out.size()), 0u);
  EXPECT_EQ(wire::frame_encode("A", m.data(), m.size(), nullptr, out.size()), 0u);
  const Bytes f = frame("RRR_POSE", m);
  for (std::size_t cap = 0; cap < f.size(); ++cap) {
    EXPECT_EQ(wire::frame_encode("RRR_POSE", m.data(), m.size(), out.data(), cap), 0u) << cap;
  }
  EXPECT_EQ(wire::frame_encode("RRR_POSE", m.data(), m.size(), out.data(), f.size()), f.size());
  msg::ControllerStatus s;
  EXPECT_EQ(wire::frame_message(msg::kChannelStatus, s, out.data(), out.size()), 0u)
      << "a status frame does not fit in 64 bytes";
}

const Bytes kGood = [] {
  msg::SimAck a;
  a.utime = 123456789;
  a.tick = 42;
  a.node = msg::SimAck::NODE_CONTROLLER;
  Bytes f(wire::kMaxFrame);
  f.resize(wire::frame_message(msg::kChannelSimAck, a, f.data(), f.size()));
  return f;
}();

// After whatever came before, the next good frame still decodes.
template <class D>
void expect_recovers(D& d) {
  const uint32_t ok = d.frames_ok;
  EXPECT_EQ(feed(d, kGood), 1);
  EXPECT_EQ(d.frames_ok, ok + 1);
  EXPECT_TRUE(d.channel_is(msg::kChannelSimAck));
  msg::SimAck a;
  ASSERT_TRUE(wire::decode(d.message(), d.message_len(), a));
  EXPECT_EQ(a.tick, 42);
}

TEST(Frame, IdleDelimitersAreNotCounted) {
  wire::FrameDecoder d;
  EXPECT_EQ(feed(d, Bytes(10, 0)), 0);
  EXPECT_EQ(totals(d).errors(), 0u);
  Bytes led = {0};
  led.insert(led.end(), kGood.begin(), kGood.end());
  EXPECT_EQ(feed(d, led), 1);
}

TEST(Frame, RandomBytesNeverMakeAFrame) {
  // Each non-empty run between two 0x00 is one bad frame, counted exactly once.
  for (const unsigned zero_one_in : {256u, 16u, 4u}) {
    wire::FrameDecoder d;
    std::mt19937_64 rng(23 + zero_one_in);
    Bytes s(100000);
    for (auto& x : s) x = rng() % zero_one_in == 0 ? 0 : static_cast<uint8_t>(1 + rng() % 255);
    s.push_back(0);
    uint32_t segments = 0;
    for (std::size_t i = 1; i < s.size(); ++i) segments += (s[i] == 0 && s[i - 1] != 0) ? 1 : 0;
    EXPECT_EQ(feed(d, s), 0) << "1 zero in " << zero_one_in;
    EXPECT_EQ(d.frames_ok, 0u);
    EXPECT_EQ(totals(d).errors(), segments) << "1 zero in " << zero_one_in;
    std::printf("1 zero in %3u: %u runs: %u crc, %u framing, %u overruns\n", zero_one_in, segments,
                d.crc_errors, d.framing_errors, d.overruns);
    expect_recovers(d);
  }
}

TEST(Frame, OneFlippedBitIsNeverAFrame) {
  // Which bytes of kGood are COBS code bytes.
  std::vector<bool> is_code(kGood.size(), false);
  for (std::size_t k = 0; k + 1 < kGood.size(); k += kGood[k]) is_code[k] = true;
  int crc_cases = 0;
  for (std::size_t k = 0; k + 1 < kGood.size(); ++k) {
    for (int bit = 0; bit < 8; ++bit) {
      wire::FrameDecoder d;
      Bytes f = kGood;
      f[k] = static_cast<uint8_t>(f[k] ^ (1u << bit));
      EXPECT_EQ(feed(d, f), 0) << "byte " << k << " bit " << bit;
      const Totals t = totals(d);
      if (f[k] != 0) {
        EXPECT_EQ(t.errors(), 1u) << "byte " << k << " bit " << bit;
        // A payload byte after the channel length: the COBS and the length still hold, so only
        // the CRC can tell.
        if (!is_code[k] && k > 1) {
          EXPECT_EQ(t.crc, 1u) << "byte " << k << " bit " << bit;
          ++crc_cases;
        }
      } else {
        EXPECT_GE(t.errors(), 1u) << "byte " << k << " bit " << bit << " became a delimiter";
      }
      expect_recovers(d);
    }
  }
  EXPECT_GT(crc_cases, 8 * 20);
}

TEST(Frame, TruncatedFrameIsNeverAFrame) {
  for (std::size_t keep = 1; keep + 1 < kGood.size(); ++keep) {
    wire::FrameDecoder d;
    Bytes f(kGood.begin(), kGood.begin() + static_cast<std::ptrdiff_t>(keep));
    f.push_back(0);
    EXPECT_EQ(feed(d, f), 0) << keep;
    EXPECT_EQ(totals(d).errors(), 1u) << keep;
    EXPECT_EQ(d.overruns, 0u);
    expect_recovers(d);
  }
}

TEST(Frame, OverlongFrameIsOneOverrun) {
  const std::string ch32(32, 'C');
  for (std::size_t extra : {1u, 2u, 100u, 5000u}) {
    wire::FrameDecoder d;
    // A well-formed frame (good CRC) one or more bytes longer than the decoder's buffer.
    const Bytes f = ref_frame(ch32, Bytes(wire::kMaxPayload + extra, 0x33));
    EXPECT_EQ(feed(d, f), 0) << extra;
    EXPECT_EQ(d.overruns, 1u) << extra;
    EXPECT_EQ(d.crc_errors + d.framing_errors, 0u) << extra;
    expect_recovers(d);
  }
  // The same with zeros inside, where the overrun falls on a COBS block's implied zero.
  wire::FrameDecoder d;
  EXPECT_EQ(feed(d, ref_frame(ch32, Bytes(wire::kMaxPayload + 1, 0))), 0);
  EXPECT_EQ(d.overruns, 1u);
  expect_recovers(d);
}

TEST(Frame, BadChannelLengthsAndShortFramesAreFramingErrors) {
  auto framed_payload = [](Bytes p, bool add_crc) {
    if (add_crc) {
      const uint32_t crc = ref_crc32(p);
      for (int i = 0; i < 4; ++i) p.push_back(static_cast<uint8_t>(crc >> (8 * i)));
    }
    Bytes f = ref_cobs(p);
    f.push_back(0);
    return f;
  };
  const Bytes m = {9, 8, 7, 6, 5, 4, 3, 2};
  std::vector<std::pair<std::string, Bytes>> cases;
  {
    Bytes p = {0};  // channel length 0
    p.insert(p.end(), m.begin(), m.end());
    cases.emplace_back("channel length 0", framed_payload(p, true));
  }
  {
    Bytes p = {33};
    p.insert(p.end(), 33, 'C');
    p.insert(p.end(), m.begin(), m.end());
    cases.emplace_back("channel length 33", framed_payload(p, true));
  }
  {
    Bytes p = {4, 'R', 0, 'R', 'R'};
    p.insert(p.end(), m.begin(), m.end());
    cases.emplace_back("NUL in the channel", framed_payload(p, true));
  }
  {
    Bytes p = {20, 'R', 'R', 'R'};  // channel longer than the payload
    cases.emplace_back("channel past the end", framed_payload(p, true));
  }
  cases.emplace_back("five bytes", framed_payload({1, 'R', 0xA, 0xB, 0xC}, false));
  cases.emplace_back("a code byte alone", Bytes{0x01, 0x00});
  cases.emplace_back("a block cut short", Bytes{0x09, 1, 2, 3, 0x00});
  for (const auto& [what, f] : cases) {
    wire::FrameDecoder d;
    EXPECT_EQ(feed(d, f), 0) << what;
    EXPECT_EQ(d.framing_errors, 1u) << what;
    EXPECT_EQ(d.crc_errors + d.overruns, 0u) << what;
    expect_recovers(d);
  }
}

// The example of docs/wire.md, byte for byte.
TEST(Frame, DocumentedExample) {
  msg::SimTick t;
  t.utime = 1000000;
  t.tick = 1;
  Bytes f(wire::kMaxFrame);
  f.resize(wire::frame_message(msg::kChannelSimTick, t, f.data(), f.size()));
  rrr_msgs::sim_tick_t l{};
  l.utime = 1000000;
  l.tick = 1;
  EXPECT_EQ(f, ref_frame(msg::kChannelSimTick, lcm_encode(l)));
  EXPECT_EQ(hex(f),
            "160c5252525f53494d5f5449434b707e320906bcfe0701010101040f42400101010101010601"
            "89ccfef400");
}

}  // namespace

// The bulk push (a span at a time, as the firmware's shell feeds it) is push() of each byte in
// turn: the same frames, in the same order, with the same channels, messages and counters, over
// good frames, long frames, garbage and overruns cut into spans of every size.
TEST(Frame, BulkPushIsBytewisePush) {
  std::mt19937_64 rng(77);
  Bytes s;
  for (int k = 0; k < 400; ++k) {
    switch (rng() % 5) {
      case 0: s.insert(s.end(), kGood.begin(), kGood.end()); break;
      case 1: {  // a long frame: several full COBS blocks
        Bytes m(200 + rng() % 600);
        for (auto& x : m) x = rng() % 7 == 0 ? 0 : static_cast<uint8_t>(rng());
        Bytes f(wire::kMaxFrame);
        f.resize(wire::frame_encode("RRR_LONG", m.data(), m.size(), f.data(), f.size()));
        s.insert(s.end(), f.begin(), f.end());
        break;
      }
      case 2: for (int i = 0; i < 50; ++i) s.push_back(static_cast<uint8_t>(rng() % 3 == 0 ? 0 : rng())); break;
      case 3: s.insert(s.end(), 3000, 0x55); s.push_back(0); break;  // an overrun
      default: s.insert(s.end(), kGood.begin(), kGood.begin() + static_cast<std::ptrdiff_t>(rng() % kGood.size()));
    }
  }
  struct Seen {
    std::string channel;
    Bytes message;
    bool operator==(const Seen&) const = default;
  };
  std::vector<Seen> one, bulk;
  wire::FrameDecoder a, b;
  for (uint8_t x : s) {
    if (a.push(x)) one.push_back({a.channel(), Bytes(a.message(), a.message() + a.message_len())});
  }
  std::size_t k = 0;
  while (k < s.size()) {
    const std::size_t span = std::min<std::size_t>(s.size() - k, 1 + rng() % 300);
    std::size_t used = 0;
    while (used < span) {
      bool frame = false;
      const std::size_t took = b.push(s.data() + k + used, span - used, frame);
      ASSERT_GT(took, 0u);
      used += took;
      if (frame) bulk.push_back({b.channel(), Bytes(b.message(), b.message() + b.message_len())});
    }
    k += span;
  }
  EXPECT_GT(one.size(), 40u);
  EXPECT_TRUE(one == bulk) << one.size() << " frames byte by byte, " << bulk.size() << " in spans";
  EXPECT_EQ(a.frames_ok, b.frames_ok);
  EXPECT_EQ(a.crc_errors, b.crc_errors);
  EXPECT_EQ(a.framing_errors, b.framing_errors);
  EXPECT_EQ(a.overruns, b.overruns);
  EXPECT_GT(a.overruns, 0u);
  EXPECT_GT(a.framing_errors + a.crc_errors, 0u);
}

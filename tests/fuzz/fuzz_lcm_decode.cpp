// Decode of every message type the controller and the vision service accept, from arbitrary
// bytes: the same bytes are offered to every type (a foreign type must fail on its
// fingerprint). A decode that succeeds must have consumed no more than it was given, and the
// message must encode back to exactly the bytes it came from (every type is fixed-size).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/control_model_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"

namespace {

template <class Msg>
int decode_and_check(const uint8_t* data, size_t size) {
  Msg m;
  const int n = m.decode(data, 0, static_cast<int>(size));
  if (n < 0) return 0;
  if (static_cast<size_t>(n) > size) {
    std::fprintf(stderr, "%s: decode consumed %d of %zu bytes\n", Msg::getTypeName(), n, size);
    std::abort();
  }
  std::vector<uint8_t> out(static_cast<size_t>(m.getEncodedSize()));
  const int w = m.encode(out.data(), 0, static_cast<int>(out.size()));
  if (w != n || std::memcmp(out.data(), data, static_cast<size_t>(n)) != 0) {
    std::fprintf(stderr, "%s: decode(%d bytes) does not encode back (%d bytes)\n", Msg::getTypeName(), n, w);
    std::abort();
  }
  return 1;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  int decoded = 0;
  decoded += decode_and_check<rrr_msgs::encoder_feedback_t>(data, size);
  decoded += decode_and_check<rrr_msgs::pose_measurement_t>(data, size);
  decoded += decode_and_check<rrr_msgs::move_request_t>(data, size);
  decoded += decode_and_check<rrr_msgs::control_model_t>(data, size);
  decoded += decode_and_check<rrr_msgs::camera_scene_t>(data, size);
  if (decoded > 1) {
    std::fprintf(stderr, "the same bytes decoded as %d types\n", decoded);
    std::abort();
  }
  return 0;
}

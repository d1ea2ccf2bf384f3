// Writes the generated part of the seed corpus (corpus/<target>/): valid encoded messages, node
// scenarios made of them, and frames with marker-like spots. Header-only use of the generated
// message types; rebuild and rerun by hand when a message type changes:
//   g++ -std=c++20 -I build/lcmtypes/include tests/fuzz/make_seeds.cpp -o /tmp/make_seeds
//   /tmp/make_seeds tests/fuzz/corpus
// The model seeds are copies of common/models/*.yaml and the calibration seeds a selector byte
// (0 camera, 1 stage) followed by the files `rrr render` writes (see scripts/fuzz.sh).
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/control_model_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"

namespace {

using Bytes = std::vector<uint8_t>;
std::string g_root;

void write(const std::string& target, const std::string& name, const Bytes& b) {
  std::filesystem::create_directories(g_root + "/" + target);
  std::ofstream(g_root + "/" + target + "/" + name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

template <class M>
Bytes enc(const M& m) {
  Bytes b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

int32_t counts(double rad) { return static_cast<int32_t>(std::lround(rad / (2 * M_PI) * 16777216.0)); }

rrr_msgs::encoder_feedback_t encoder(int64_t t, int64_t seq) {
  rrr_msgs::encoder_feedback_t m{};
  m.utime = t;
  m.seq = seq;
  m.boot_id = 1;
  // Home pose (0, 0, 0) of the theoretical model (rrr ik).
  m.theta_counts[0] = counts(1.45325691053696);
  m.theta_counts[1] = counts(-2.73553329424943);
  m.theta_counts[2] = counts(-0.641138191856236);
  return m;
}

rrr_msgs::move_request_t move(int64_t t, int8_t command, int8_t controller, int32_t x_nm) {
  rrr_msgs::move_request_t m{};
  m.utime = t;
  m.seq = 1;
  m.request_id = 7;
  m.command = command;
  m.controller = controller;
  m.x_nm = x_nm;
  m.y_nm = -x_nm / 2;
  m.phi_nrad = 1000000;
  m.tolerance_xy_nm = 10000;
  m.max_adjustments = 5;
  return m;
}

rrr_msgs::pose_measurement_t pose(int64_t t, int64_t seq, int32_t x_nm) {
  rrr_msgs::pose_measurement_t m{};
  m.utime = t;
  m.seq = seq;
  m.x_nm = x_nm;
  m.sigma_x_nm = m.sigma_y_nm = 500;
  m.sigma_phi_nrad = 5000;
  m.markers = 3;
  m.status = rrr_msgs::pose_measurement_t::STATUS_OK;
  m.processing_us = 2000;
  return m;
}

rrr_msgs::control_model_t model() {
  rrr_msgs::control_model_t m{};
  m.utime = 100;
  m.seq = 1;
  const double alpha_deg[3] = {210, 330, 90};
  for (int i = 0; i < 3; ++i) {
    m.a_nm[i] = 245000000;
    m.b_nm[i] = 242000000;
    m.h_nm[i] = 112000000;
    m.d_nm[i] = 400000000;
    m.alpha_nrad[i] = m.beta_nrad[i] = std::llround(alpha_deg[i] * M_PI / 180 * 1e9);
    m.elbow[i] = 1;
  }
  return m;
}

// Node records: [op][n lo][n hi][bytes]; op 4 = tick after 1 + n lo ms.
void rec(Bytes& out, int op, const Bytes& payload) {
  out.push_back(static_cast<uint8_t>(op));
  out.push_back(static_cast<uint8_t>(payload.size() & 0xff));
  out.push_back(static_cast<uint8_t>(payload.size() >> 8));
  out.insert(out.end(), payload.begin(), payload.end());
}
void tick(Bytes& out, int ms) { out.insert(out.end(), {4, static_cast<uint8_t>(ms - 1), 0}); }

// Frame records (fuzz_measure_frame.cpp): flags, w code, h code, background, n, n spots.
Bytes frame(uint8_t flags, int w, int h, uint8_t bg, const std::vector<std::array<int, 4>>& spots) {
  Bytes b{flags, static_cast<uint8_t>((w - 16) / 2), static_cast<uint8_t>((h - 16) / 2), bg,
          static_cast<uint8_t>(spots.size())};
  for (const auto& s : spots) {
    b.insert(b.end(), {static_cast<uint8_t>(s[0] & 0xff), static_cast<uint8_t>(s[0] >> 8),
                       static_cast<uint8_t>(s[1] & 0xff), static_cast<uint8_t>(s[1] >> 8),
                       static_cast<uint8_t>(s[2]), static_cast<uint8_t>(s[3])});
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  g_root = argv[1];
  using M = rrr_msgs::move_request_t;

  // Every accepted type, valid.
  write("fuzz_lcm_decode", "encoder", enc(encoder(1000, 1)));
  write("fuzz_lcm_decode", "pose", enc(pose(1000, 1, 1500)));
  write("fuzz_lcm_decode", "move", enc(move(1000, M::COMMAND_MOVE, M::CONTROLLER_FUZZY_PI, 2000000)));
  write("fuzz_lcm_decode", "abort", enc(move(1000, M::COMMAND_ABORT, M::CONTROLLER_PI, 0)));
  write("fuzz_lcm_decode", "model", enc(model()));
  rrr_msgs::camera_scene_t sc{};
  sc.utime = 1000;
  sc.seq = 3;
  sc.x_mm = 1.5;
  sc.y_mm = -0.5;
  sc.phi_rad = 0.01;
  sc.noise_seed = 42;
  write("fuzz_lcm_decode", "scene", enc(sc));

  // Node scenarios: feedback, a move, feedback and measurements while it runs.
  {
    Bytes s;
    rec(s, 0, enc(encoder(500, 1)));
    tick(s, 1);
    rec(s, 2, enc(move(1500, M::COMMAND_MOVE, M::CONTROLLER_FUZZY_PI, 2000000)));
    for (int k = 0; k < 6; ++k) {
      rec(s, 0, enc(encoder(2000 + 1000 * k, 2 + k)));
      tick(s, 1);
    }
    rec(s, 1, enc(pose(5000, 1, 1990000)));
    tick(s, 3);
    rec(s, 0, enc(encoder(9000, 9)));
    rec(s, 1, enc(pose(8000, 2, 2000500)));
    tick(s, 2);
    write("fuzz_controller_node", "move", s);
  }
  {
    Bytes s;
    rec(s, 0, enc(encoder(500, 1)));
    rec(s, 3, enc(model()));
    tick(s, 1);
    rec(s, 2, enc(move(1500, M::COMMAND_MOVE, M::CONTROLLER_PI, -3000000)));
    rec(s, 0, enc(encoder(1600, 2)));
    tick(s, 1);
    rec(s, 2, enc(move(2500, M::COMMAND_ABORT, M::CONTROLLER_PI, 0)));
    rec(s, 0, enc(encoder(2600, 3)));
    tick(s, 2);
    write("fuzz_controller_node", "model_move_abort", s);
  }
  {
    Bytes s;
    rec(s, 0, enc(encoder(500, 1)));
    tick(s, 1);
    Bytes junk = enc(pose(600, 1, 0));
    junk.resize(junk.size() - 3);  // truncated
    rec(s, 1, junk);
    rec(s, 2, enc(pose(700, 2, 0)));  // a foreign type on the move channel
    tick(s, 60);                      // feedback lost
    write("fuzz_controller_node", "bad_traffic", s);
  }

  // Frames: the marker plate (relative positions as `rrr render` places it), 8- and 16-bit,
  // one marker hidden, a stray, and an empty frame.
  const std::vector<std::array<int, 4>> plate{{60, 300, 200, 20}, {62, 90, 200, 20}, {340, 303, 200, 20}};
  write("fuzz_measure_frame", "plate8", frame(0, 400, 400, 3, plate));
  write("fuzz_measure_frame", "plate8_track", frame(2, 400, 400, 3, plate));
  write("fuzz_measure_frame", "plate16", frame(1, 400, 400, 3, plate));
  write("fuzz_measure_frame", "two_markers", frame(0, 400, 400, 3, {plate[0], plate[2]}));
  auto stray = plate;
  stray.push_back({200, 200, 180, 40});
  write("fuzz_measure_frame", "stray", frame(2, 400, 400, 3, stray));
  write("fuzz_measure_frame", "small_spot", frame(0, 48, 40, 10, {{20, 20, 250, 16}}));
  write("fuzz_measure_frame", "empty", frame(0, 16, 16, 0, {}));
  return 0;
}

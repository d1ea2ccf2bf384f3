// Golden scenarios of the controller service: the gate (intake), step() and the wire encoding,
// fed a scripted message stream tick by tick, as a shell would, with the drive and camera of
// service_bench.hpp. Each line is one status the
// service sent (its key fields and an FNV-1a hash of its encoded bytes), plus one summary line
// per scenario with the hash of every encoded setpoint. The x86 build and the firmware's core
// run this same code; ctest compares the two outputs byte for byte.
#include "service_scenarios.hpp"

#include <new>

#include "builtin_models.hpp"
#include "rrr/core/service.hpp"
#include "rrr/core/units.hpp"
#include "rrr/wire/lcm_codec.hpp"
#include "service_bench.hpp"

namespace rrr::golden {
namespace {

namespace core = rrr::core;
namespace msg = rrr::core::msg;
using StatusMsg = msg::ControllerStatus;

// The service against the ideal drive and the camera of service_bench.hpp, with a window in
// which the drives fall silent.
struct Run {
  ServiceBench bench{};
  int64_t gap_from_us = -1, gap_to_us = -1;  // no feedback from then ... (drives lost)
  Fnv64 servo_hash{};
  int statuses = 0;
  msg::ControllerStatus last{};
};

template <class W>
uint64_t bytes_hash(const W& m) noexcept {
  uint8_t buf[wire::kEncodedSize<W>];
  const size_t n = wire::encode(m, buf, sizeof buf);
  Fnv64 h;
  for (size_t i = 0; i < n; ++i) h.add(buf[i]);
  h.add(n);
  return h.h;
}

void print_status(const Sink& sink, const char* name, int64_t t_us, const msg::ControllerStatus& s) noexcept {
  Line l;
  l.key(name).i64(t_us).i64(s.state).i64(s.stop_reason).i64(s.adjustments)
      .i64(s.error_x_nm).i64(s.error_y_nm).i64(s.error_phi_nrad)
      .i64(s.refused_reason).i64(s.refused_limit).i64(s.refused_chain).i64(s.refused_value)
      .i64(s.measurements_rejected).i64(s.messages_dropped).i64(s.requests_refused)
      .i64(s.requests_without_feedback).i64(s.encoder_readings_rejected).i64(s.last_model_result)
      .hex(bytes_hash(s));
  l.emit(sink);
}

// One tick: the drive's reading (unless in the gap), a camera frame when one is due, and the
// extra messages given; then the service; status lines only when the state changes.
__attribute__((noinline)) void tick(Run& r, int64_t t_us, const Sink& sink, const char* name,
                                    const msg::MoveRequest* move, const msg::PoseMeasurement* extra_pose,
                                    const msg::ControlModel* model, const msg::EncoderFeedback* extra_enc) noexcept {
  r.bench.drives_on = !(t_us >= r.gap_from_us && t_us < r.gap_to_us);
  core::TickMessages extra;
  extra.encoders = extra_enc;
  extra.n_encoders = extra_enc != nullptr ? 1 : 0;
  extra.poses = extra_pose;
  extra.n_poses = extra_pose != nullptr ? 1 : 0;
  extra.moves = move;
  extra.n_moves = move != nullptr ? 1 : 0;
  extra.models = model;
  extra.n_models = model != nullptr ? 1 : 0;
  msg::EncoderFeedback enc[2];
  msg::PoseMeasurement poses[2];
  const core::ServiceOutputs o = bench_tick(r.bench, t_us, extra, enc, poses);
  if (o.has_servo) r.servo_hash.add(bytes_hash(o.servo));
  if (o.has_status) {
    const bool changed = o.status.state != r.last.state || o.status.stop_reason != r.last.stop_reason ||
                         o.status.adjustments != r.last.adjustments ||
                         o.status.requests_refused != r.last.requests_refused ||
                         o.status.measurements_rejected != r.last.measurements_rejected ||
                         o.status.messages_dropped != r.last.messages_dropped ||
                         o.status.last_model_result != r.last.last_model_result ||
                         o.status.requests_without_feedback != r.last.requests_without_feedback ||
                         o.status.encoder_readings_rejected != r.last.encoder_readings_rejected;
    if (changed) {
      print_status(sink, name, t_us, o.status);
      ++r.statuses;
    }
    r.last = o.status;
  }
}

msg::MoveRequest move_to(int32_t request_id, int32_t x_nm, int32_t y_nm, int32_t phi_nrad) noexcept {
  msg::MoveRequest m;
  m.utime = 0;
  m.request_id = request_id;
  m.command = msg::MoveRequest::COMMAND_MOVE;
  m.controller = msg::MoveRequest::CONTROLLER_FUZZY_PI;
  m.x_nm = x_nm;
  m.y_nm = y_nm;
  m.phi_nrad = phi_nrad;
  return m;
}

// The camera sees the model error `bias`; its frames arrive 4 ms after capture, 1 ms of it
// measurement, with a sigma of 300 nm; the drives' readings carry boot id 7.
void start(Run& r, int64_t bias_x_nm, int64_t bias_y_nm, int32_t bias_phi_nrad) noexcept {
  // Field by field: a whole Run{} temporary would be this function's stack frame.
  ServiceBench& b = r.bench;
  b.bias_x_nm = bias_x_nm;
  b.bias_y_nm = bias_y_nm;
  b.bias_phi_nrad = bias_phi_nrad;
  b.camera_period_us = 33333;
  b.capture_delay_us = 4000;
  b.sigma_nm = 300;
  b.processing_us = 1000;
  b.encoder_boot_id = 7;
  b.camera_on = true;
  r.gap_from_us = r.gap_to_us = -1;
  r.servo_hash = Fnv64{};
  r.statuses = 0;
  r.last = msg::ControllerStatus{};
  // Constructed in place (a prvalue is never a temporary here): no copy in this frame.
  b.cfg.~ServiceConfig();
  new (&b.cfg) core::ServiceConfig(core::default_service_config(kBuiltinModels[0].model));
  b.cfg.boot_id = 3;
  bench_start(b);
}

int finish(const Sink& sink, const char* name, const Run& r, int64_t t_end_us) noexcept {
  Line l;
  l.key(name).key("end").i64(t_end_us).i64(r.statuses).hex(r.servo_hash.h).hex(bytes_hash(r.last));
  l.emit(sink);
  return r.statuses + 1;
}

// Requests before any feedback, every bound broken once, then a move that converges against a
// 60 um / -40 um / 20 urad model error.
__attribute__((noinline)) int scenario_bounds_and_move(const Sink& sink) noexcept {
  static Run r;   // static: the service state is too large for one stack frame (<= 1 KiB)
  start(r, 60000, -40000, 20000);
  const char* name = "svc_move";
  // Before the first encoder reading: refused, counted, no setpoint.
  r.gap_from_us = 0;
  r.gap_to_us = 2000;
  const msg::MoveRequest early = move_to(1, 30000000, 60000000, 0);
  tick(r, 1000, sink, name, &early, nullptr, nullptr, nullptr);
  msg::MoveRequest bad[8];
  bad[0] = move_to(2, 0, 0, 0);
  bad[0].command = 9;                               // unknown command
  bad[1] = move_to(3, 0, 0, 0);
  bad[1].controller = 5;                            // unknown controller
  bad[2] = move_to(4, 0, 0, 0);
  bad[2].tolerance_xy_nm = 2100000;                 // tolerance 2.1 mm
  bad[3] = move_to(5, 0, 0, 0);
  bad[3].tolerance_phi_nrad = -1;
  bad[4] = move_to(6, 0, 0, 0);
  bad[4].max_adjustments = 32767;
  bad[5] = move_to(7, 400000000, 0, 0);             // 400 mm: beyond reach
  bad[6] = move_to(8, 150000000, 150000000, 1500000000);  // far and rotated 1.5 rad
  bad[7] = move_to(9, INT32_MAX, INT32_MIN, INT32_MIN);
  int64_t t = 2000;
  for (const msg::MoveRequest& m : bad) {
    tick(r, t, sink, name, &m, nullptr, nullptr, nullptr);
    t += 1000;
  }
  const msg::MoveRequest go = move_to(10, 30000000, 60000000, 0);
  tick(r, t, sink, name, &go, nullptr, nullptr, nullptr);
  for (t += 1000; t < 20000000; t += 1000) {
    tick(r, t, sink, name, nullptr, nullptr, nullptr, nullptr);
    if (r.last.state == StatusMsg::STATE_CONVERGED || r.last.state == StatusMsg::STATE_FAILED) break;
  }
  return finish(sink, name, r, t);
}

// Measurements the gate must refuse while a cycle waits for one: stale, repeated, from the
// future, absurd, no pose; a repeated encoder reading; models while busy, out of range and
// after the move; a second request pre-empting the first; and a feedback gap that stops motion.
__attribute__((noinline)) int scenario_gate(const Sink& sink) noexcept {
  static Run r;
  start(r, -25000, 35000, 0);
  const char* name = "svc_gate";
  int64_t t = 1000;
  tick(r, t, sink, name, nullptr, nullptr, nullptr, nullptr);
  t += 1000;
  const msg::MoveRequest first = move_to(21, -30000000, 30000000, 10000000);
  tick(r, t, sink, name, &first, nullptr, nullptr, nullptr);
  // Pre-empted 200 ms into its first movement by a second target.
  for (t += 1000; t < 200000; t += 1000) tick(r, t, sink, name, nullptr, nullptr, nullptr, nullptr);
  const msg::MoveRequest second = move_to(22, 60000000, -60000000, -20000000);
  tick(r, t, sink, name, &second, nullptr, nullptr, nullptr);
  // A model while busy: refused (busy). (Messages static: this frame stays under 1 KiB.)
  static msg::ControlModel model;
  model = msg::ControlModel{};
  model.model_id = 5;
  for (size_t i = 0; i < 3; ++i) {
    const core::ChainFx& c = kBuiltinModels[1].model.chains[i];
    model.a_nm[i] = c.a_nm;
    model.b_nm[i] = c.b_nm;
    model.h_nm[i] = c.h_nm;
    model.d_nm[i] = c.d_nm;
    model.alpha_nrad[i] = static_cast<int64_t>(c.alpha.raw()) * 1000000000 / core::kBamPerRad;
    model.beta_nrad[i] = static_cast<int64_t>(c.beta.raw()) * 1000000000 / core::kBamPerRad;
    model.zero_offset_nrad[i] = 0;
    model.elbow[i] = c.elbow;
  }
  t += 1000;
  tick(r, t, sink, name, nullptr, nullptr, &model, nullptr);
  static msg::ControlModel far;
  far = model;
  far.model_id = 6;
  far.alpha_nrad[1] = 20000000000;               // 20 rad: out of range
  t += 1000;
  tick(r, t, sink, name, nullptr, nullptr, &far, nullptr);
  // A repeated encoder reading (same seq, same boot).
  msg::EncoderFeedback again;
  again.utime = t;
  again.seq = r.bench.enc_seq;
  again.boot_id = 7;
  t += 1000;
  tick(r, t, sink, name, nullptr, nullptr, nullptr, &again);
  // Bad measurements, one per tick, during the move.
  msg::PoseMeasurement p;
  p.sigma_x_nm = p.sigma_y_nm = 300;
  p.markers = 3;
  p.status = msg::PoseMeasurement::STATUS_OK;
  static msg::PoseMeasurement bad[6];
  for (msg::PoseMeasurement& b : bad) b = p;
  bad[0].utime = t - 150000;                      // stale
  bad[1].utime = r.bench.st.poses.last_capture_us;      // not newer
  bad[2].utime = t + 50000;                       // from the future
  bad[3].utime = t - 1000;
  bad[3].x_nm = 600000000;                        // 0.6 m: absurd
  bad[4].utime = t - 1000;
  bad[4].status = msg::PoseMeasurement::STATUS_NO_POSE;
  bad[4].markers = 1;
  bad[5].utime = t - 1000;
  bad[5].markers = 2;                             // STATUS_OK from two markers: absurd
  for (const msg::PoseMeasurement& b : bad) {
    t += 1000;
    tick(r, t, sink, name, nullptr, &b, nullptr, nullptr);
  }
  for (t += 1000; t < 20000000; t += 1000) {
    tick(r, t, sink, name, nullptr, nullptr, nullptr, nullptr);
    if (r.last.state == StatusMsg::STATE_CONVERGED || r.last.state == StatusMsg::STATE_FAILED) break;
  }
  // Between moves the model is taken.
  model.model_id = 8;
  t += 1000;
  tick(r, t, sink, name, nullptr, nullptr, &model, nullptr);
  // A move, then the drives fall silent for 80 ms: motion stops, reason feedback lost.
  r.gap_from_us = t + 300000;
  r.gap_to_us = t + 380000;
  const msg::MoveRequest third = move_to(23, 0, 0, 0);
  t += 1000;
  tick(r, t, sink, name, &third, nullptr, nullptr, nullptr);
  const int64_t t_stop = t + 1000000;
  for (t += 1000; t < t_stop; t += 1000) {
    tick(r, t, sink, name, nullptr, nullptr, nullptr, nullptr);
    if (r.last.state == StatusMsg::STATE_CONVERGED || r.last.state == StatusMsg::STATE_FAILED) break;
  }
  return finish(sink, name, r, t);
}

}  // namespace

int scenario_service(const Sink& sink) noexcept {
  int lines = 0;
  lines += scenario_bounds_and_move(sink);
  lines += scenario_gate(sink);
  return lines;
}

}  // namespace rrr::golden

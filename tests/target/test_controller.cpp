// The correction cycle (section 4.2, steps 2-6) driven through step(): against the scripted
// plant, against a rigid-body plant (the true geometry is Table 4, the control model one of
// Table 5, the measurement its forward kinematics), and at the edges: measurement-after-settle,
// watchdog, model and parameter replacement, time and inputs out of range.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "golden.hpp"
#include "rrr/core/controller.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/workspace.hpp"
#include "scripted_plant.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;

core::PreparedModel prepared(const std::string& name) {
  core::PreparedModel pm;
  EXPECT_EQ(core::prepare_model(convert::to_fixed(rrr::load_model(name)), pm), core::ModelStatus::ok);
  return pm;
}

TEST(Controller, DefaultsFollowThePaper) {
  const core::PreparedModel pm = prepared("theoretical");
  const core::ControllerParams p = core::default_params(pm);
  EXPECT_EQ(core::validate_params(p, core::kDefaultServoPeriodUs), core::ParamStatus::ok);
  EXPECT_EQ(p.threshold_x_nm, 10000);
  EXPECT_EQ(p.threshold_y_nm, 10000);
  // 10 um over h = 112 mm, in bam: 8.93e-5 rad.
  EXPECT_NEAR(p.threshold_phi_bam / convert::kBamPerRadD, 0.01 / 112.0, 2e-9);
  EXPECT_EQ(p.axis[0].kp0, core::Q16::from_int(1));
  EXPECT_EQ(p.axis[0].ki0, core::Q16::from_int(1));
}

// Scripted plant, every paper point, both modes: converges, below threshold, and the last
// error really is below the threshold.
TEST(Controller, ScriptedPlantConvergesAtAllPaperPoints) {
  core::ControllerState st;
  for (core::PiMode mode : {core::PiMode::conventional, core::PiMode::fuzzy}) {
    int worst = 0;
    for (const rrr::TestPoint& tp : rrr::paper_test_points()) {
      rrr::golden::CycleSetup s;
      s.control_model = convert::to_fixed(rrr::load_model("theoretical"));
      core::PreparedModel pm;
      core::prepare_model(s.control_model, pm);
      s.params = rrr::golden::golden_params(pm);
      s.params.mode = mode;
      s.use_default_params = false;
      s.target = convert::to_fixed(tp.pose);
      const rrr::golden::CycleResult r = rrr::golden::run_cycle(s, st);
      ASSERT_EQ(r.last.phase, core::Phase::converged) << "point " << tp.number << ": "
                                                      << core::to_string(r.last.reason);
      EXPECT_LT(std::abs(r.last.last_error.x_nm), 10000);
      EXPECT_LT(std::abs(r.last.last_error.y_nm), 10000);
      EXPECT_GE(r.last.adjustments, 1);  // the scripted error is 150 um: one move cannot do it
      worst = std::max<int>(worst, r.last.adjustments);
    }
    std::printf("[ scripted %s ] max adjustments %d\n",
                mode == core::PiMode::fuzzy ? "fuzzy" : "conventional", worst);
  }
}

// The paper's experiment in simulation: true stage = Table 4, control model = Table 5 model k,
// the camera sees the rigid-body pose (forward kinematics of the true geometry at the encoder
// angles) with +-1 um / +-2 um noise (section 4: the measured repeatability).
struct RigidPlantResult {
  core::Outputs out;
  double first_error_mm = 0;
};
RigidPlantResult run_rigid(const rrr::StageModel& truth, const std::string& control,
                           const rrr::Pose& target, core::PiMode mode, uint32_t seed) {
  core::PreparedModel pm = prepared(control);
  core::ControllerParams params = rrr::golden::golden_params(pm);
  params.mode = mode;
  core::ControllerState st;
  core::init(st, pm, params);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> nx(-0.001, 0.001), ny(-0.002, 0.002);
  core::Joints enc = core::inverse_kinematics(pm, core::PoseFx{}).theta;
  rrr::Pose seed_pose{};
  core::Inputs in;
  in.encoder = enc;
  in.command = {core::CommandKind::move_to, convert::to_fixed(target)};
  RigidPlantResult res;
  uint64_t next_frame = 0;
  bool pending = false;
  core::Measurement frame;
  for (uint64_t t = 0; t < 20000000; t += 1000) {
    const core::Outputs out = core::step(st, in);
    if (out.evaluated && std::getenv("RRR_TRACE") != nullptr) {
      std::printf("  t=%llu adj=%d e=(%d, %d, %d) c=(%d, %d, %d)\n", static_cast<unsigned long long>(t),
                  out.adjustments, out.last_error.x_nm, out.last_error.y_nm, out.last_error.phi_bam,
                  out.commanded.x_nm, out.commanded.y_nm, out.commanded.phi_bam);
    }
    if (out.evaluated && out.adjustments <= 1 && res.first_error_mm == 0) {
      res.first_error_mm = std::hypot(out.last_error.x_nm, out.last_error.y_nm) * 1e-6;
    }
    res.out = out;
    if (out.phase == core::Phase::converged || out.phase == core::Phase::failed) break;
    in = core::Inputs{};
    in.t_us = t + 1000;
    for (unsigned i = 0; i < 3; ++i) {  // drives: first-order lag
      const int32_t gap = core::bam_diff(out.setpoint[i], enc[i]);
      enc[i] = enc[i] + core::Bam32::from_signed(gap / 8 != 0 ? gap / 8 : gap);
    }
    in.encoder = enc;
    if (!pending && in.t_us >= next_frame) {
      const rrr::Joints th{convert::rad_from_bam(enc[0]), convert::rad_from_bam(enc[1]), convert::rad_from_bam(enc[2])};
      const rrr::FkResult fk = rrr::forward_kinematics(truth, th, seed_pose);
      seed_pose = fk.pose;
      rrr::Pose m = fk.pose;
      m.x_mm += nx(rng);
      m.y_mm += ny(rng);
      frame = {convert::to_fixed(m), in.t_us};
      pending = true;
      next_frame = in.t_us + 33333;
    }
    if (pending && in.t_us >= frame.t_capture_us + 20000) {
      in.has_measurement = true;
      in.measurement = frame;
      pending = false;
    }
  }
  return res;
}

TEST(Controller, RigidBodyPlantWithModifiedModelsConverges) {
  const rrr::StageModel truth = rrr::load_model("theoretical");
  for (const char* control : {"theoretical", "modified-1", "modified-2", "modified-4"}) {
    for (core::PiMode mode : {core::PiMode::conventional, core::PiMode::fuzzy}) {
      int worst = 0, total = 0;
      double worst_first = 0;
      for (const rrr::TestPoint& tp : rrr::paper_test_points()) {
        const RigidPlantResult r = run_rigid(truth, control, tp.pose, mode, static_cast<uint32_t>(tp.number));
        ASSERT_EQ(r.out.phase, core::Phase::converged)
            << control << " point " << tp.number << ": " << core::to_string(r.out.reason)
            << " e = " << r.out.last_error.x_nm << ", " << r.out.last_error.y_nm;
        worst = std::max<int>(worst, r.out.adjustments);
        total += r.out.adjustments;
        worst_first = std::max(worst_first, r.first_error_mm);
      }
      std::printf("[ rigid %-11s %-12s ] adjustments: max %d, mean %.2f; first-move error up to %.3f mm\n",
                  control, mode == core::PiMode::fuzzy ? "fuzzy" : "conventional", worst,
                  total / 24.0, worst_first);
    }
  }
}

// Hand-driven step() for the edge cases.
struct Rig {
  core::PreparedModel pm = prepared("theoretical");
  core::ControllerParams params = rrr::golden::golden_params(pm);
  core::ControllerState st;
  core::Joints enc{};
  uint64_t t = 0;
  Rig() {
    core::init(st, pm, params);
    enc = core::inverse_kinematics(pm, core::PoseFx{}).theta;
  }
  core::Outputs tick(core::Inputs in = {}) {  // perfect drives: encoders = last setpoints
    in.t_us = t;
    in.encoder = enc;
    const core::Outputs out = core::step(st, in);
    enc = out.setpoint;
    t += 1000;
    return out;
  }
  static core::Inputs frame(const core::PoseFx& p, uint64_t captured) {
    core::Inputs in;
    in.has_measurement = true;
    in.measurement = {p, captured};
    return in;
  }
  // Run with fresh frames every 30 ms (pose `p`, captured 10 ms before delivery) until phase.
  core::Outputs run_until(core::Phase phase, const core::PoseFx& p, int max_steps = 20000) {
    core::Outputs out;
    for (int k = 0; k < max_steps; ++k) {
      out = tick(t % 30000 == 0 && t >= 10000 ? frame(p, t - 10000) : core::Inputs{});
      if (out.phase == phase) return out;
    }
    return out;
  }
};

TEST(Controller, UsesOnlyFramesCapturedAfterSettling) {
  Rig r;
  core::Inputs go;
  go.command = {core::CommandKind::move_to, {30000000, 60000000, 0}};
  r.tick(go);
  const core::PoseFx off{30100000, 60000000, 0};  // 100 um off in x
  core::Outputs out = r.run_until(core::Phase::measuring, off);
  ASSERT_EQ(out.phase, core::Phase::measuring);
  // A frame exposed before settling arrives now: ignored.
  out = r.tick(Rig::frame(off, r.t - 60000));
  EXPECT_FALSE(out.evaluated);
  EXPECT_EQ(out.phase, core::Phase::measuring);
  // One exposed now: evaluated, a correction of -100 um * (Kp + Ki T) starts.
  out = r.tick(Rig::frame(off, r.t));
  EXPECT_TRUE(out.evaluated);
  EXPECT_EQ(out.last_error.x_nm, -100000);
  EXPECT_EQ(out.phase, core::Phase::moving);
  EXPECT_EQ(out.adjustments, 1);
  // fuzzy: e = -0.1 mm is -0.2 on the domain (e_1 = 2 mm), ec = 0: Z wins both tables, so
  // Kp = Ki = 1 and u = e + Ki T e = -100 um - 0.1 um (T = 1 ms).
  EXPECT_EQ(out.commanded.x_nm, 30000000 - 100100);
  EXPECT_EQ(out.commanded.y_nm, 60000000);
  // The correction converges once the stage reports the target.
  out = r.run_until(core::Phase::converged, {30000000 + 3000, 60000000 - 2000, 100});
  EXPECT_EQ(out.phase, core::Phase::converged);
  EXPECT_EQ(out.reason, core::Reason::converged);
}

// A move to (30, 60) mm with frames for 100 ms, then none: ticks until the watchdog halts the
// cycle or max_ticks have passed. Returns the last output.
core::Outputs move_then_lose_frames(Rig& r, int max_ticks) {
  core::Inputs go;
  go.command = {core::CommandKind::move_to, {30000000, 60000000, 0}};
  r.tick(go);
  for (int k = 0; k < 100; ++k) r.tick(k % 30 == 0 ? Rig::frame({}, r.t) : core::Inputs{});
  core::Outputs out;
  for (int k = 0; k < max_ticks && !out.halted; ++k) out = r.tick();
  return out;
}

TEST(Controller, WatchdogStopsMotionAndResumesOnFreshFrame) {
  Rig r;
  // No frame for longer than meas_timeout: halted, setpoints frozen.
  core::Outputs out = move_then_lose_frames(r, 300);
  ASSERT_TRUE(out.halted);
  EXPECT_EQ(out.halt_reason, core::Reason::no_measurement);
  EXPECT_EQ(out.phase, core::Phase::moving);
  const core::Joints frozen = out.setpoint;
  for (int k = 0; k < 50; ++k) EXPECT_EQ(r.tick().setpoint, frozen);
  // A stale frame does not resume.
  out = r.tick(Rig::frame({}, r.t - r.params.meas_max_age_us - 1));
  EXPECT_TRUE(out.halted);
  EXPECT_EQ(out.setpoint, frozen);
  // A frame from the future is not fresh either.
  out = r.tick(Rig::frame({}, r.t + 5000));
  EXPECT_TRUE(out.halted);
  // A fresh one resumes the move from where it stopped.
  out = r.tick(Rig::frame({}, r.t));
  EXPECT_FALSE(out.halted);
  out = r.tick(Rig::frame({}, r.t));
  EXPECT_NE(out.setpoint, frozen);
  // A stale frame during a move halts at once, with its reason.
  out = r.tick(Rig::frame({}, r.t - 10 * r.params.meas_max_age_us));
  EXPECT_TRUE(out.halted);
  EXPECT_EQ(out.halt_reason, core::Reason::stale_measurement);
}

TEST(Controller, GivesUpAfterHoldingTooLongWithoutAMeasurement) {
  Rig r;
  core::Outputs out = move_then_lose_frames(r, 1000);
  ASSERT_TRUE(out.halted);
  const uint64_t halted_at = r.t - 1000;  // the step that halted ran at the previous r.t
  const core::Joints frozen = out.setpoint;
  // Held, not given up, until hold_give_up_us has passed; then failed with the halt's reason.
  while (r.t - halted_at <= r.params.hold_give_up_us) {
    out = r.tick();
    ASSERT_TRUE(out.halted) << "gave up early, " << (r.t - halted_at) << " us into the hold";
    ASSERT_EQ(out.setpoint, frozen);
  }
  for (int k = 0; k < 5 && out.phase != core::Phase::failed; ++k) out = r.tick();
  EXPECT_EQ(out.phase, core::Phase::failed);
  EXPECT_EQ(out.reason, core::Reason::no_measurement);
  EXPECT_FALSE(out.halted);
  EXPECT_EQ(out.setpoint, frozen);  // ends where the stage stands
  // A late measurement does not bring the cycle back.
  out = r.tick(Rig::frame({}, r.t));
  EXPECT_EQ(out.phase, core::Phase::failed);
  EXPECT_EQ(out.setpoint, frozen);
}

TEST(Controller, ModelAndParamsReplacedOnlyBetweenCycles) {
  Rig r;
  const core::ModelFx other = convert::to_fixed(rrr::load_model("modified-1"));
  core::Inputs in;
  in.new_model = &other;
  EXPECT_EQ(r.tick(in).model_update, core::ReplaceStatus::accepted);
  EXPECT_EQ(r.st.model.mean_h_nm, 110000000);
  core::Inputs go;
  go.command = {core::CommandKind::move_to, {0, 30000000, 0}};
  r.tick(go);
  const core::ModelFx theo = convert::to_fixed(rrr::load_model("theoretical"));
  in.new_model = &theo;
  EXPECT_EQ(r.tick(in).model_update, core::ReplaceStatus::rejected_busy);
  EXPECT_EQ(r.st.model.mean_h_nm, 110000000);
  core::ControllerParams bad = r.params;
  bad.joint_speed_bam_per_s = 0;
  core::Inputs pin;
  pin.new_params = &bad;
  EXPECT_EQ(r.tick(pin).params_update, core::ReplaceStatus::rejected_busy);
  core::Inputs stop;
  stop.command.kind = core::CommandKind::stop;
  const core::Outputs so = r.tick(stop);
  EXPECT_EQ(so.phase, core::Phase::idle);
  EXPECT_EQ(so.reason, core::Reason::stopped);
  EXPECT_EQ(r.tick(pin).params_update, core::ReplaceStatus::rejected_invalid);
  core::ModelFx broken = theo;
  broken.chains[0].b_nm = 1000;
  in.new_model = &broken;
  const core::Outputs mo = r.tick(in);
  EXPECT_EQ(mo.model_update, core::ReplaceStatus::rejected_invalid);
  EXPECT_EQ(mo.model_status, core::ModelStatus::cannot_assemble);
  EXPECT_TRUE(r.st.model.valid);  // the old one stays in use
}

TEST(Controller, ExtremeInputsGiveDefinedResults) {
  {  // no model
    core::ControllerState st;
    core::init(st, core::PreparedModel{}, core::ControllerParams{});
    core::Inputs in;
    in.command = {core::CommandKind::move_to, {0, 0, 0}};
    const core::Outputs out = core::step(st, in);
    EXPECT_EQ(out.phase, core::Phase::failed);
    EXPECT_EQ(out.reason, core::Reason::no_model);
  }
  {  // invalid parameters
    Rig r;
    r.st.params.threshold_x_nm = 0;
    core::Inputs go;
    go.command = {core::CommandKind::move_to, {0, 0, 0}};
    EXPECT_EQ(r.tick(go).reason, core::Reason::invalid_params);
  }
  {  // int32 extremes as a target, and as a measurement
    Rig r;
    core::Inputs go;
    go.command = {core::CommandKind::move_to, {INT32_MAX, INT32_MIN, INT32_MAX}};
    EXPECT_EQ(r.tick(go).reason, core::Reason::target_unreachable);
    go.command = {core::CommandKind::move_to, {0, 20000000, 0}};
    r.tick(go);
    const core::Outputs out = r.run_until(core::Phase::failed, {INT32_MIN, INT32_MAX, INT32_MIN});
    EXPECT_EQ(out.reason, core::Reason::implausible_error);
    EXPECT_EQ(out.last_error.x_nm, INT32_MAX);  // 20 mm - INT32_MIN saturates
  }
  {  // time going backwards is the same instant; the controller keeps its clock
    Rig r;
    core::Inputs go;
    go.command = {core::CommandKind::move_to, {0, 20000000, 0}};
    r.tick(go);
    for (int k = 0; k < 20; ++k) r.tick(Rig::frame({}, r.t));
    const core::Joints sp = r.st.setpoint;
    core::Inputs back;
    back.t_us = 0;
    back.encoder = r.enc;
    const core::Outputs out = core::step(r.st, back);
    EXPECT_EQ(out.setpoint, sp);
    EXPECT_EQ(out.phase, core::Phase::moving);
  }
}

}  // namespace

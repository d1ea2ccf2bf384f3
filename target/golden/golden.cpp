#include "golden.hpp"

#include "builtin_models.hpp"
#include "service_scenarios.hpp"
#include "rrr/core/fuzzy.hpp"
#include "rrr/core/kinematics.hpp"

namespace rrr::golden {

namespace core = rrr::core;

core::ControllerParams golden_params(const core::PreparedModel& model) noexcept {
  core::ControllerParams p = core::default_params(model);
  p.joint_speed_bam_per_s = 715827883;     // 60 deg/s
  p.joint_accel_bam_per_s2 = 3579139413;   // 300 deg/s^2
  // The scenarios' own measurement time-out, longer than the controller's 90 ms: the blackout,
  // stale and camera_lost lines were recorded with it, and the image must reproduce them.
  p.meas_timeout_us = 250000;
  return p;
}

__attribute__((noinline)) CycleResult run_cycle(const CycleSetup& setup, core::ControllerState& state) noexcept {
  CycleResult r;
  core::PreparedModel pm;
  if (core::prepare_model(setup.control_model, pm) != core::ModelStatus::ok) return r;
  r.prepared = true;
  const core::ControllerParams params = setup.use_default_params ? golden_params(pm) : setup.params;
  core::init(state, pm, params);
  ScriptedPlant plant;
  plant.script = setup.script;
  plant.lcg = setup.script.seed;
  plant.encoder = core::inverse_kinematics(pm, core::PoseFx{}).theta;  // at home
  core::Inputs in;
  in.t_us = 0;
  in.encoder = plant.encoder;
  in.command = {core::CommandKind::move_to, setup.target};
  Fnv64 h;
  bool was_halted = false;
  for (uint64_t t = 0; t <= setup.max_time_us; t += setup.servo_period_us) {
    if (setup.stop_at_us != 0 && t == setup.stop_at_us) in.command = {core::CommandKind::stop, {}};
    if (setup.model_at != nullptr && t == setup.model_at_us) in.new_model = setup.model_at;
    in.servo_period_us = setup.servo_period_us;  // the scripted plant steps at the core's period
    const core::Outputs out = core::step(state, in);
    if (out.model_update != core::ReplaceStatus::none) {
      r.model_update = out.model_update;
      r.model_status = out.model_status;
    }
    ++r.steps;
    for (const core::Bam32 a : out.setpoint) h.add(a.raw());
    if (out.halted && !was_halted) ++r.halts;
    was_halted = out.halted;
    r.last = out;
    r.t_end_us = t;
    if (out.phase == core::Phase::converged || out.phase == core::Phase::failed ||
        out.phase == core::Phase::idle) {
      break;
    }
    in = core::Inputs{};
    plant_step(plant, out, t + setup.servo_period_us, in);
  }
  r.setpoint_hash = h.h;
  return r;
}

namespace {

__attribute__((noinline)) void print_cycle(const Sink& sink, const char* name, int a, int b, const CycleResult& r) noexcept {
  Line l;
  l.key(name).i64(a).i64(b)
      .key(core::to_string(r.last.phase)).key(core::to_string(r.last.reason))
      .u64(r.last.adjustments).u64(r.halts)
      .i64(r.last.last_error.x_nm).i64(r.last.last_error.y_nm).i64(r.last.last_error.phi_bam)
      .i64(r.last.commanded.x_nm).i64(r.last.commanded.y_nm).i64(r.last.commanded.phi_bam)
      .u64(r.t_end_us).hex(r.setpoint_hash);
  l.emit(sink);
}

__attribute__((noinline)) int scenario_ik(const Sink& sink) noexcept {
  int lines = 0;
  for (const NamedModel& nm : kBuiltinModels) {
    core::PreparedModel pm;
    const core::ModelStatus st = core::prepare_model(nm.model, pm);
    Fnv64 h;
    int ok = 0, total = 0;
    for (int ix = -10; ix <= 10; ++ix)
      for (int iy = -10; iy <= 10; ++iy)
        for (int ip = -2; ip <= 2; ++ip) {
          // 7.5 mm pitch, phi in 5 deg steps (59652324 bam per 5 deg)
          const core::PoseFx pose{ix * 7500000, iy * 7500000, ip * 59652324};
          const core::IkFx r = core::inverse_kinematics(pm, pose);
          for (unsigned j = 0; j < 3; ++j) {
            h.add(r.theta[j].raw());
            h.add_signed(r.elbow_nm[j]);
          }
          h.add(static_cast<uint64_t>(r.status));
          ok += r.status == core::IkStatus::ok;
          ++total;
        }
    Line l;
    l.key("ik").key(nm.name).key(core::to_string(st)).i64(total).i64(ok).hex(h.h);
    l.emit(sink);
    ++lines;
    const core::PoseFx samples[3] = {{0, 0, 0}, {30000000, 60000000, 0}, {-75000000, 75000000, -119304647}};
    for (const core::PoseFx& s : samples) {
      const core::IkFx r = core::inverse_kinematics(pm, s);
      Line m;
      m.key("ik_pt").key(nm.name).i64(s.x_nm).i64(s.y_nm).i64(s.phi_bam)
          .hex(r.theta[0].raw()).hex(r.theta[1].raw()).hex(r.theta[2].raw())
          .i64(r.elbow_nm[0]).i64(static_cast<int64_t>(r.status));
      m.emit(sink);
      ++lines;
    }
  }
  return lines;
}

__attribute__((noinline)) int scenario_fuzzy(const Sink& sink) noexcept {
  int lines = 0;
  const core::RuleTable* tables[2] = {&core::kRulesKp, &core::kRulesKi};
  const char* names[2] = {"kp", "ki"};
  for (unsigned t = 0; t < 2; ++t) {
    Fnv64 h;
    int64_t sum = 0;
    for (int i = 0; i <= 160; ++i)
      for (int k = 0; k <= 160; ++k) {
        // -4 + 0.05 i in Q16, rounded: the grid of the tests.
        const auto e = static_cast<int32_t>(core::div_round(int64_t{i} * 8 * 65536, 160) - 4 * 65536);
        const auto ec = static_cast<int32_t>(core::div_round(int64_t{k} * 8 * 65536, 160) - 4 * 65536);
        const int32_t v = core::fuzzy_infer_q16(*tables[t], e, ec);
        h.add_signed(v);
        sum += v;
      }
    Line l;
    l.key("fuzzy").key(names[t]).i64(sum).hex(h.h);
    l.emit(sink);
    ++lines;
    const int32_t pts[4][2] = {{0, 0}, {65536, 0}, {-150000, 200000}, {262144, -262144}};
    for (const auto& p : pts) {
      Line m;
      m.key("fuzzy_pt").key(names[t]).i64(p[0]).i64(p[1]).i64(core::fuzzy_infer_q16(*tables[t], p[0], p[1]));
      m.emit(sink);
      ++lines;
    }
  }
  return lines;
}

// The paper's 24 test points: 5 x 5 grid at 30 mm pitch, home left out, row by row from the top.
core::PoseFx paper_point(int n) noexcept {
  int k = n - 1;
  if (k >= 12) ++k;  // skip home (index 12 of the 25)
  const int row = k / 5, col = k % 5;
  return {(col - 2) * 30000000, (2 - row) * 30000000, 0};
}

// Scratch for the cycles, in static storage rather than on the stack.
core::ControllerState g_state;
CycleSetup g_setup;

__attribute__((noinline)) int scenario_cycles(const Sink& sink) noexcept {
  int lines = 0;
  for (unsigned m = 0; m < kBuiltinModels.size(); m += 2) {  // theoretical, modified-2, modified-4
    for (int mode = 0; mode < 2; ++mode) {
      for (int n = 1; n <= 24; ++n) {
        CycleSetup& s = g_setup;
        s = CycleSetup{};
        s.control_model = kBuiltinModels[m].model;
        s.target = paper_point(n);
        core::PreparedModel pm;
        core::prepare_model(s.control_model, pm);
        s.params = golden_params(pm);
        s.params.mode = mode == 0 ? core::PiMode::conventional : core::PiMode::fuzzy;
        s.use_default_params = false;
        s.script.seed = static_cast<uint32_t>(n * 7919 + mode);
        const CycleResult r = run_cycle(s, g_state);
        print_cycle(sink, mode == 0 ? "cycle_pi" : "cycle_fuzzy", static_cast<int>(m), n, r);
        ++lines;
      }
    }
  }
  return lines;
}

__attribute__((noinline)) int scenario_extremes(const Sink& sink) noexcept {
  int lines = 0;
  const core::ModelFx& theo = kBuiltinModels[0].model;
  core::PreparedModel pm;
  core::prepare_model(theo, pm);
  auto base = [&]() -> CycleSetup& {
    CycleSetup& s = g_setup;
    s = CycleSetup{};
    s.control_model = theo;
    s.params = golden_params(pm);
    s.use_default_params = false;
    s.target = {30000000, 60000000, 0};
    return s;
  };
  auto run = [&](const char* name, int a, const CycleSetup& s) {
    const CycleResult r = run_cycle(s, g_state);
    print_cycle(sink, name, a, static_cast<int>(r.model_update), r);
    ++lines;
  };
  {  // far outside the workspace
    CycleSetup& s = base();
    s.target = {400000000, 0, 0};
    run("unreachable_target", 0, s);
  }
  {  // int32 extremes as a target
    CycleSetup& s = base();
    s.target = {INT32_MIN, INT32_MAX, INT32_MIN};
    run("extreme_target", 0, s);
  }
  {  // at the edge of the reachable workspace along +y: the corrected pose leaves it
    CycleSetup& s = base();
    int32_t y = 100000000;
    while (core::inverse_kinematics(pm, core::PoseFx{0, y + 100000, 0}).status == core::IkStatus::ok) y += 100000;
    s.target = {0, y, 0};
    s.script.bias = {0, -400000, 0};  // the stage falls short: the correction must go beyond the edge
    run("edge_target", y / 1000, s);
  }
  {  // camera dark for 400 ms during the first move: halt, then resume and converge
    CycleSetup& s = base();
    s.script.blackout_from_us = 200000;
    s.script.blackout_until_us = 600000;
    run("blackout", 0, s);
  }
  {  // frames delivered 150 ms late for a while: stale, halt, resume
    CycleSetup& s = base();
    s.script.extra_delay_from_us = 100000;
    s.script.extra_delay_until_us = 400000;
    s.script.extra_delay_us = 150000;
    run("stale", 0, s);
  }
  {  // camera never comes back: halted for good (the run ends at max_time)
    CycleSetup& s = base();
    s.script.blackout_from_us = 100000;
    s.script.blackout_until_us = UINT64_MAX;
    s.max_time_us = 3000000;
    run("camera_lost", 0, s);
  }
  {  // one adjustment allowed, large model error: give up with max_adjustments
    CycleSetup& s = base();
    s.params.max_adjustments = 1;
    s.script.bias = {900000, -700000, 200000};
    s.script.slope_ppm = 20000;
    run("max_adjustments", 1, s);
  }
  {  // a measurement 30 mm off: implausible, fault
    CycleSetup& s = base();
    s.script.bias = {30000000, 0, 0};
    run("implausible", 0, s);
  }
  {  // huge camera noise: large, alternating ec (saturated fuzzy inputs)
    CycleSetup& s = base();
    s.script.noise_nm = 3000000;
    s.params.max_adjustments = 6;
    run("noisy_huge_ec", 0, s);
  }
  for (int form = 0; form < 2; ++form) {
    // A strongly pose-dependent error (5 %), so the first correction cannot remove it all. The
    // paper's Kp = 1 in the positional form then oscillates (pole at |z| >= 1, see
    // CorrectionForm) and gives up; the incremental form converges.
    CycleSetup& s = base();
    s.params.mode = core::PiMode::conventional;
    s.params.form = form == 0 ? core::CorrectionForm::positional : core::CorrectionForm::incremental;
    s.script.slope_ppm = 50000;
    run(form == 0 ? "positional_kp1" : "incremental_kp1", 0, s);
  }
  {  // drives that barely follow: following error
    CycleSetup& s = base();
    s.script.lag_shift = 14;
    run("following_error", 0, s);
  }
  {  // stop command during the first move
    CycleSetup& s = base();
    s.stop_at_us = 150000;
    run("stop", 0, s);
  }
  {  // a model that cannot assemble, offered mid-cycle (busy) and then between cycles
    core::ModelFx broken = theo;  // outlives both runs below
    broken.chains[2].a_nm = 100000000;
    broken.chains[2].b_nm = 100000000;
    CycleSetup& s = base();
    s.model_at = &broken;
    s.model_at_us = 100000;
    run("model_busy", 0, s);
    s.model_at_us = 0;  // offered with the move command: not active yet, so validated and refused
    run("model_broken", static_cast<int>(core::ModelStatus::cannot_assemble), s);
  }
  {  // a control model that cannot assemble as the starting model
    CycleSetup& s = base();
    s.control_model.chains[0].d_nm = 10000000;
    s.control_model.chains[0].a_nm = 10000000;
    s.control_model.chains[0].b_nm = 10000000;
    const CycleResult r = run_cycle(s, g_state);
    Line l;
    l.key("unassemblable_model").i64(r.prepared ? 1 : 0);
    l.emit(sink);
    ++lines;
  }
  return lines;
}

}  // namespace

int run_golden(const Sink& sink) noexcept {
  int lines = 0;
  Line hdr;
  hdr.key("golden").key("rrr-core").i64(1);
  hdr.emit(sink);
  ++lines;
  lines += scenario_ik(sink);
  lines += scenario_fuzzy(sink);
  lines += scenario_cycles(sink);
  lines += scenario_extremes(sink);
  lines += scenario_service(sink);
  Line end;
  end.key("end").i64(lines + 1);
  end.emit(sink);
  return lines + 1;
}

}  // namespace rrr::golden

// rrr_bench_core: one servo-rate step with a correction in flight (3 joints of IK, 3 fuzzy-PI
// axes) in the core's fixed point, beside the same computation in double by the reference code
// (common/'s chain_ik and the double fuzzy/PI of reference_controller.hpp), in one run.
//   rrr_bench_core --benchmark_repetitions=20 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <array>

#include "golden.hpp"
#include "reference_controller.hpp"
#include "rrr/core/controller.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/core/intake.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;

const rrr::StageModel& model_d() {
  static const rrr::StageModel m = rrr::load_model("modified-1");
  return m;
}
const core::PreparedModel& model_fx() {
  static const core::PreparedModel pm = [] {
    core::PreparedModel p;
    core::prepare_model(convert::to_fixed(model_d()), p);
    return p;
  }();
  return pm;
}

// A measured error typical of the first movement with a Table 5 model: 1-2 mm, ~1 deg.
constexpr core::PoseFx kTarget{30000000, 60000000, 0};
constexpr core::PoseFx kError{-1237438, 32165, -10767304};

// ---- the correction computation alone: 3 fuzzy-PI axes + IK of the corrected pose ----------
void BM_Fixed_Correction(benchmark::State& st) {
  const core::ControllerParams p = core::default_params(model_fx());
  std::array<core::AxisState, 3> axes{};
  const int32_t e[3] = {kError.x_nm, kError.y_nm, kError.phi_bam};
  for (auto _ : st) {
    int32_t u[3];
    for (unsigned i = 0; i < 3; ++i) {
      axes[i] = core::AxisState{};
      benchmark::DoNotOptimize(e[i]);
      u[i] = core::pi_update(axes[i], p.axis[i], core::PiMode::fuzzy, e[i], p.pi_period_ms);
    }
    const core::PoseFx c{kTarget.x_nm + u[0], kTarget.y_nm + u[1], kTarget.phi_bam + u[2]};
    const core::IkFx ik = core::inverse_kinematics(model_fx(), c);
    benchmark::DoNotOptimize(ik);
  }
}
BENCHMARK(BM_Fixed_Correction);

void BM_Double_Correction(benchmark::State& st) {
  rrr::ref::AxisGainsD g{1, 1, 2.0, 2.0, 0.25, 0.25, 0, 2, 0, 2, 10.0, 5.0};  // mm, as the defaults
  rrr::ref::AxisGainsD gphi = g;
  const double h = 110.0;
  gphi.e1 /= h; gphi.ec1 /= h; gphi.sum_limit /= h; gphi.u_limit /= h;
  const rrr::Pose target = convert::to_double(kTarget);
  const rrr::Pose err = convert::to_double(kError);
  std::array<rrr::ref::AxisStateD, 3> axes{};
  for (auto _ : st) {
    double e[3] = {err.x_mm, err.y_mm, err.phi_rad};
    double u[3];
    for (unsigned i = 0; i < 3; ++i) {
      axes[i] = rrr::ref::AxisStateD{};
      benchmark::DoNotOptimize(e[i]);
      u[i] = rrr::ref::pi_update(axes[i], i == 2 ? gphi : g, true, e[i], 0.001);
    }
    const rrr::Pose c{target.x_mm + u[0], target.y_mm + u[1], target.phi_rad + u[2]};
    std::array<double, 3> th{};
    bool ok = true;
    for (unsigned i = 0; i < 3; ++i) ok = rrr::chain_ik(model_d().chains[i], c, th[i]) && ok;
    benchmark::DoNotOptimize(th);
    benchmark::DoNotOptimize(ok);
  }
}
BENCHMARK(BM_Double_Correction);

// ---- the parts -------------------------------------------------------------------------------
void BM_Fixed_Ik3(benchmark::State& st) {
  core::PoseFx p = kTarget;
  for (auto _ : st) {
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(core::inverse_kinematics(model_fx(), p));
  }
}
BENCHMARK(BM_Fixed_Ik3);

void BM_Double_ChainIk3(benchmark::State& st) {
  rrr::Pose p = convert::to_double(kTarget);
  for (auto _ : st) {
    benchmark::DoNotOptimize(p);
    std::array<double, 3> th{};
    for (unsigned i = 0; i < 3; ++i) rrr::chain_ik(model_d().chains[i], p, th[i]);
    benchmark::DoNotOptimize(th);
  }
}
BENCHMARK(BM_Double_ChainIk3);

// The reference's full inverse_kinematics also computes the Jacobian's condition number (SVD).
void BM_Double_InverseKinematicsWithCondition(benchmark::State& st) {
  rrr::Pose p = convert::to_double(kTarget);
  for (auto _ : st) {
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(rrr::inverse_kinematics(model_d(), p));
  }
}
BENCHMARK(BM_Double_InverseKinematicsWithCondition);

// ---- conditioning: condition_milli against common/'s condition_number (JacobiSVD), the same
// 64 poses (8 x 8 positions over +-70 mm, phi in [-0.5, 0.5] rad), each with its own IK solved
// beforehand, cycled through.
struct CondCase {
  core::PoseFx pf;
  core::IkFx ik;
  rrr::Pose pose;
  rrr::Joints theta;
};
const std::array<CondCase, 64>& cond_cases() {
  static const std::array<CondCase, 64> cases = [] {
    std::array<CondCase, 64> c{};
    for (unsigned k = 0; k < 64; ++k) {
      CondCase& x = c[k];
      x.pf = convert::to_fixed(rrr::Pose{-70.0 + 20.0 * (k % 8), -70.0 + 20.0 * (k / 8), -0.5 + (k % 11) * 0.1});
      x.pose = convert::to_double(x.pf);
      x.ik = core::inverse_kinematics(model_fx(), x.pf);
      for (unsigned i = 0; i < 3; ++i) x.theta[i] = convert::rad_from_bam(x.ik.theta[i]);
    }
    return c;
  }();
  return cases;
}

void BM_Fixed_ConditionMilli(benchmark::State& st) {
  const auto& cases = cond_cases();
  unsigned k = 0;
  for (auto _ : st) {
    const CondCase& c = cases[k++ & 63u];
    benchmark::DoNotOptimize(core::condition_milli(model_fx(), c.pf, c.ik));
  }
}
BENCHMARK(BM_Fixed_ConditionMilli);

void BM_Double_ConditionNumber(benchmark::State& st) {
  const auto& cases = cond_cases();
  unsigned k = 0;
  for (auto _ : st) {
    const CondCase& c = cases[k++ & 63u];
    benchmark::DoNotOptimize(rrr::condition_number(model_d(), c.pose, c.theta));
  }
}
BENCHMARK(BM_Double_ConditionNumber);

void BM_Fixed_FuzzyPi3(benchmark::State& st) {
  const core::ControllerParams p = core::default_params(model_fx());
  const int32_t e[3] = {kError.x_nm, kError.y_nm, kError.phi_bam};
  for (auto _ : st) {
    for (unsigned i = 0; i < 3; ++i) {
      core::AxisState a;
      benchmark::DoNotOptimize(e[i]);
      benchmark::DoNotOptimize(core::pi_update(a, p.axis[i], core::PiMode::fuzzy, e[i], 1));
    }
  }
}
BENCHMARK(BM_Fixed_FuzzyPi3);

void BM_Double_FuzzyPi3(benchmark::State& st) {
  const rrr::ref::AxisGainsD g{1, 1, 2.0, 2.0, 0.25, 0.25, 0, 2, 0, 2, 10.0, 5.0};
  const rrr::Pose err = convert::to_double(kError);
  const double e[3] = {err.x_mm, err.y_mm, err.phi_rad * 110.0};
  for (auto _ : st) {
    for (unsigned i = 0; i < 3; ++i) {
      rrr::ref::AxisStateD a;
      benchmark::DoNotOptimize(e[i]);
      benchmark::DoNotOptimize(rrr::ref::pi_update(a, g, true, e[i], 0.001));
    }
  }
}
BENCHMARK(BM_Double_FuzzyPi3);

// ---- whole step() calls ----------------------------------------------------------------------
// The step in which the measurement after settling arrives: evaluation, 3 fuzzy-PI axes, IK of
// the corrected pose, profile planning. Includes copying the ~0.9 KiB state back each time.
struct Snapshot {
  core::ControllerState state;
  core::Inputs in;
};
const Snapshot& measuring_snapshot() {
  static const Snapshot snap = [] {
    Snapshot s;
    core::ControllerParams params = rrr::golden::golden_params(model_fx());
    core::init(s.state, model_fx(), params);
    core::Joints enc = core::inverse_kinematics(model_fx(), core::PoseFx{}).theta;
    core::Inputs in;
    in.encoder = enc;
    in.command = {core::CommandKind::move_to, kTarget};
    uint64_t t = 0;
    for (int k = 0; k < 100000 && s.state.phase != core::Phase::measuring; ++k) {
      const core::Outputs out = core::step(s.state, in);
      t += 1000;
      in = core::Inputs{};
      in.t_us = t;
      in.encoder = out.setpoint;
      if (t % 30000 == 0) {
        in.has_measurement = true;
        in.measurement = {kTarget, t};
      }
    }
    s.in = core::Inputs{};
    s.in.t_us = t;
    s.in.encoder = s.state.setpoint;
    s.in.has_measurement = true;
    const core::PoseFx y{kTarget.x_nm - kError.x_nm, kTarget.y_nm - kError.y_nm,
                         kTarget.phi_bam - kError.phi_bam};
    s.in.measurement = {y, t};
    return s;
  }();
  return snap;
}

void BM_Fixed_StepStartingCorrection(benchmark::State& st) {
  const Snapshot& snap = measuring_snapshot();
  core::ControllerState s;
  for (auto _ : st) {
    s = snap.state;
    const core::Outputs out = core::step(s, snap.in);
    benchmark::DoNotOptimize(out);
  }
  st.counters["adjustments"] = static_cast<double>(core::step(s = snap.state, snap.in).adjustments);
}
BENCHMARK(BM_Fixed_StepStartingCorrection);

void BM_StateCopyOnly(benchmark::State& st) {
  const Snapshot& snap = measuring_snapshot();
  core::ControllerState s;
  for (auto _ : st) {
    s = snap.state;
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_StateCopyOnly);

// An ordinary servo tick during a correction movement: sample the trapezoid.
void BM_Fixed_StepDuringMove(benchmark::State& st) {
  Snapshot snap = measuring_snapshot();
  core::step(snap.state, snap.in);  // starts the correction move
  core::Inputs in = snap.in;
  in.has_measurement = false;
  in.t_us += 2000;
  core::ControllerState s;
  for (auto _ : st) {
    s = snap.state;
    benchmark::DoNotOptimize(core::step(s, in));
  }
}
BENCHMARK(BM_Fixed_StepDuringMove);

}  // namespace

BENCHMARK_MAIN();

// Drive play in the core: a model with each drive's backlash puts the drive rods where IK puts
// them, whichever way each drive comes from; without it they stand half the play off. The
// plant: motors following the setpoints, each rod dragged at the ends of its motor's play.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "golden.hpp"
#include "rrr/core/controller.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/workspace.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;

constexpr double kPlayRad = 40e-6;  // ten times the simulated stage's default

struct PlayPlant {
  core::Joints motor{}, rod{};
  int32_t play_bam = 0;
  void step(const core::Joints& setpoint) {
    for (unsigned i = 0; i < 3; ++i) {
      const int32_t gap = core::bam_diff(setpoint[i], motor[i]);
      motor[i] = motor[i] + core::Bam32::from_signed(gap / 8 != 0 ? gap / 8 : gap);
      const int32_t half = play_bam / 2;
      const int32_t lead = core::bam_diff(motor[i], rod[i]);
      if (lead > half) rod[i] = motor[i] - core::Bam32::from_signed(half);
      if (lead < -half) rod[i] = motor[i] + core::Bam32::from_signed(half);
    }
  }
};

struct Visit {
  int worst_rod_error_bam = 0;  // |rod - IK(target)| over the joints, at the settled end
  int approach_plus = 0, approach_minus = 0;
};

// Moves (first movement only: no correction) to every paper point in turn, then back to the
// first, with `control` as the controller's model; the true play is kPlayRad.
Visit visit_paper_points(const rrr::StageModel& control) {
  core::PreparedModel pm;
  EXPECT_EQ(core::prepare_model(convert::to_fixed(control), pm), core::ModelStatus::ok);
  core::ControllerParams params = rrr::golden::golden_params(pm);
  params.max_adjustments = 0;
  params.meas_max_age_us = 0;  // no camera here: the watchdog off
  params.meas_timeout_us = 0;
  core::ControllerState st;
  core::init(st, pm, params);
  PlayPlant plant;
  plant.play_bam = static_cast<int32_t>(std::lround(kPlayRad * convert::kBamPerRadD));
  plant.motor = plant.rod = core::inverse_kinematics(pm, core::PoseFx{}).theta;
  Visit v;
  uint64_t t = 0;
  std::vector<rrr::Pose> targets;
  for (const rrr::TestPoint& tp : rrr::paper_test_points()) targets.push_back(tp.pose);
  targets.push_back(targets.front());
  for (const rrr::Pose& target : targets) {
    core::Inputs in;
    in.t_us = t;
    in.encoder = plant.motor;
    in.command = {core::CommandKind::move_to, convert::to_fixed(target)};
    core::Outputs out = core::step(st, in);
    // One servo period: the drives follow the last setpoints, the controller steps.
    auto servo_period = [&] {
      plant.step(out.setpoint);
      t += 1000;
      in = core::Inputs{};
      in.t_us = t;
      in.encoder = plant.motor;
      out = core::step(st, in);
    };
    for (int k = 0; k < 20000 && out.phase != core::Phase::measuring; ++k) servo_period();
    if (out.phase != core::Phase::measuring) {
      ADD_FAILURE() << "did not settle: " << core::to_string(out.phase) << ", " << core::to_string(out.reason);
      return v;
    }
    // Settled within the controller's tolerance; the drives then creep onto the setpoint.
    for (int k = 0; k < 200; ++k) servo_period();
    const core::IkFx ik = core::inverse_kinematics(pm, convert::to_fixed(target));
    for (unsigned i = 0; i < 3; ++i) {
      v.worst_rod_error_bam = std::max(v.worst_rod_error_bam, std::abs(core::bam_diff(plant.rod[i], ik.theta[i])));
      v.approach_plus += st.approach[i] > 0;
      v.approach_minus += st.approach[i] < 0;
    }
    // Hand the measurement over so the cycle ends (max_adjustments 0: converged or failed).
    in = core::Inputs{};
    t += 1000;
    in.t_us = t;
    in.encoder = plant.motor;
    in.has_measurement = true;
    in.measurement = {convert::to_fixed(target), t};
    core::step(st, in);
  }
  return v;
}

TEST(Backlash, TheRodsStandWhereIkPutsThemFromEitherSide) {
  rrr::StageModel m = rrr::load_model("theoretical");
  for (rrr::Chain& c : m.chains) c.backlash_rad = kPlayRad;
  const Visit with = visit_paper_points(m);
  for (rrr::Chain& c : m.chains) c.backlash_rad = 0;
  const Visit without = visit_paper_points(m);
  const double urad = 1e6 / convert::kBamPerRadD;
  std::printf("rod error at the settled end, worst over 25 moves and 3 joints: %.2f urad with the play in the "
              "model, %.2f urad without (play %.0f urad); approaches %d + and %d -\n",
              with.worst_rod_error_bam * urad, without.worst_rod_error_bam * urad, kPlayRad * 1e6,
              with.approach_plus, with.approach_minus);
  // Both directions were exercised.
  EXPECT_GT(with.approach_plus, 10);
  EXPECT_GT(with.approach_minus, 10);
  // With the play: within an encoder count (256 bam); without: half the play off.
  EXPECT_LE(with.worst_rod_error_bam, 256);
  EXPECT_GT(without.worst_rod_error_bam, 0.45 * kPlayRad * convert::kBamPerRadD);
}

TEST(Backlash, AModelsPlayIsCheckedAndConverted) {
  rrr::StageModel m = rrr::load_model("theoretical");
  m.chains[1].backlash_rad = 40e-6;
  const core::ModelFx f = convert::to_fixed(m);
  EXPECT_EQ(f.chains[0].backlash_bam, 0);
  EXPECT_NEAR(f.chains[1].backlash_bam / convert::kBamPerRadD, 40e-6, 1e-9);
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(f, pm), core::ModelStatus::ok);
  EXPECT_EQ(pm.chains[1].half_backlash_bam, (f.chains[1].backlash_bam + 1) / 2);
  core::ModelFx bad = f;
  bad.chains[2].backlash_bam = -1;
  core::PreparedModel untouched;
  EXPECT_EQ(core::prepare_model(bad, untouched), core::ModelStatus::bad_backlash);
  bad.chains[2].backlash_bam = core::kMaxBacklashBam + 1;
  EXPECT_EQ(core::prepare_model(bad, untouched), core::ModelStatus::bad_backlash);
  EXPECT_FALSE(untouched.valid);
  bad.chains[2].backlash_bam = core::kMaxBacklashBam;
  EXPECT_EQ(core::prepare_model(bad, untouched), core::ModelStatus::ok);
}

}  // namespace

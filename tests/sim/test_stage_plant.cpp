// The simulated stage: drives follow setpoints with their dynamics, encoders quantise, the true
// geometry is seeded and deviates from the nominal, and the pose follows from FK.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "rrr/convert/convert.hpp"
#include "rrr/sim/stage_plant.hpp"
#include "rrr/workspace.hpp"

namespace rrr::sim {
namespace {

int32_t counts(double rad) { return convert::counts_from_rad(rad).value(); }

std::array<int32_t, 3> setpoint_for(const StageModel& m, const Pose& p) {
  const IkResult ik = inverse_kinematics(m, p);
  EXPECT_NE(ik.status, IkStatus::unreachable);
  return {counts(ik.theta_rad[0]), counts(ik.theta_rad[1]), counts(ik.theta_rad[2])};
}

TEST(StagePlant, TrueGeometryIsSeededAndDeviatesByTheConfiguredAmount) {
  const StageModel nominal = load_model("theoretical");
  FlawParams f;
  const StageModel a = true_geometry(nominal, f), b = true_geometry(nominal, f);
  f.seed = 2;
  const StageModel c = true_geometry(nominal, f);
  double dev = 0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.chains[i].a_mm, b.chains[i].a_mm);
    EXPECT_NE(a.chains[i].a_mm, c.chains[i].a_mm);
    dev = std::max(dev, std::abs(a.chains[i].a_mm - nominal.chains[i].a_mm));
  }
  EXPECT_GT(dev, 0.0);
  EXPECT_LT(dev, 5 * f.length_sigma_mm);
}

TEST(StagePlant, StartsAtHomeAtRest) {
  PlantParams p;
  const PlantState s = make_plant(p);
  EXPECT_TRUE(s.assembled);
  EXPECT_LT(std::hypot(s.pose.x_mm, s.pose.y_mm), 1e-3);  // within an encoder count of home
  for (const auto& d : s.drives) EXPECT_EQ(d.speed_rad_s, 0.0);
}

TEST(StagePlant, DrivesReachTheSetpointAndThePoseFollowsFk) {
  PlantParams p;
  p.flaws.length_sigma_mm = 0;
  p.flaws.angle_sigma_rad = 0;
  p.flaws.drift_ppm_per_hour = 0;
  p.drive.backlash_rad = 0;
  PlantState s = make_plant(p);
  const Pose target{30, 60, 0.02};
  const auto sp = setpoint_for(s.geometry, target);
  double peak_speed = 0;
  for (int k = 0; k < 3000; ++k) {
    step_plant(s, p, sp, true);
    for (const auto& d : s.drives) peak_speed = std::max(peak_speed, std::abs(d.speed_rad_s));
  }
  EXPECT_LE(peak_speed, p.drive.max_speed_rad_s + 1e-12);
  const auto enc = encoder_counts(s);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(enc[i], sp[i], 1) << "drive " << i;
  // Half an encoder count on each joint moves the platform by well under a micrometre.
  EXPECT_NEAR(s.pose.x_mm, target.x_mm, 5e-4);
  EXPECT_NEAR(s.pose.y_mm, target.y_mm, 5e-4);
  EXPECT_NEAR(s.pose.phi_rad, target.phi_rad, 5e-6);
}

TEST(StagePlant, DisabledDrivesHold) {
  PlantParams p;
  PlantState s = make_plant(p);
  const auto before = encoder_counts(s);
  const auto sp = setpoint_for(s.geometry, Pose{50, 0, 0});
  for (int k = 0; k < 500; ++k) step_plant(s, p, sp, false);
  EXPECT_EQ(encoder_counts(s), before);
}

TEST(StagePlant, BacklashMakesTheLinkLagTheMotorOnReversal) {
  PlantParams p;
  p.drive.backlash_rad = 1e-3;
  PlantState s = make_plant(p);
  auto sp = encoder_counts(s);
  const int32_t delta = counts(0.01);
  for (auto& c : sp) c += delta;
  for (int k = 0; k < 2000; ++k) step_plant(s, p, sp, true);
  for (const auto& d : s.drives) EXPECT_NEAR(d.motor_rad - d.link_rad, 0.5e-3, 1e-9);
  for (auto& c : sp) c -= 2 * delta;
  for (int k = 0; k < 2000; ++k) step_plant(s, p, sp, true);
  for (const auto& d : s.drives) EXPECT_NEAR(d.motor_rad - d.link_rad, -0.5e-3, 1e-9);
}

TEST(StagePlant, DriftGrowsLengthsSlowly) {
  PlantParams p;
  const PlantState s = make_plant(p);
  const StageModel g0 = geometry_at(s, p, 0), g1 = geometry_at(s, p, 3600);
  EXPECT_NEAR(g1.chains[0].a_mm / g0.chains[0].a_mm - 1.0, p.flaws.drift_ppm_per_hour * 1e-6, 1e-12);
}

// The first movement with a control model that is not the true geometry lands off target; the
// experiment reports this error. Here: the rigid-body size of it for each shipped model.
TEST(StagePlant, FirstMoveErrorOfTheShippedModels) {
  PlantParams p;
  const PlantState s0 = make_plant(p);
  for (const std::string& name : builtin_model_names()) {
    const StageModel control = load_model(name);
    double worst_um = 0;
    for (const TestPoint& tp : paper_test_points()) {
      const IkResult ik = inverse_kinematics(control, tp.pose);
      ASSERT_EQ(ik.status, IkStatus::ok);
      const FkResult fk = forward_kinematics(s0.geometry, ik.theta_rad, tp.pose);
      ASSERT_TRUE(fk.converged);
      worst_um = std::max(worst_um, 1e3 * std::hypot(fk.pose.x_mm - tp.pose.x_mm, fk.pose.y_mm - tp.pose.y_mm));
    }
    std::printf("[ %s ] worst rigid-body first-move error over the 24 points: %.1f um\n", name.c_str(), worst_um);
    EXPECT_GT(worst_um, 10.0);  // every control model needs correcting against the flawed stage
  }
}

}  // namespace
}  // namespace rrr::sim

// The simulated stage's truth: the true geometry from a model file, seeded and scaled flaws, and
// the transmission's flaws (stiction, passive joint play, compliance), each against the plant
// without it.
#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "rrr/convert/convert.hpp"
#include "rrr/sim/stage_plant.hpp"
#include "rrr/sim/truth_options.hpp"
#include "rrr/workspace.hpp"

namespace rrr::sim {
namespace {

int32_t counts(double rad) { return convert::counts_from_rad(rad).value(); }

std::array<int32_t, 3> setpoint_for(const StageModel& m, const Pose& p) {
  const IkResult ik = inverse_kinematics(m, p);
  EXPECT_EQ(ik.status, IkStatus::ok);
  return {counts(ik.theta_rad[0]), counts(ik.theta_rad[1]), counts(ik.theta_rad[2])};
}

Joints links(const PlantState& s) { return {s.drives[0].link_rad, s.drives[1].link_rad, s.drives[2].link_rad}; }

// Every geometric field of chain i, for comparing geometries field by field.
std::array<double, 7> fields(const Chain& c) {
  return {c.a_mm, c.b_mm, c.h_mm, c.d_mm, c.alpha_rad, c.beta_rad, c.zero_offset_rad};
}

TEST(StageTruth, ModelFileIsTheTruthAtZeroFlaws) {
  StageModel file_model = load_model("theoretical");
  file_model.name = "measured";
  file_model.chains[0].a_mm += 0.3;
  file_model.chains[1].d_mm -= 0.2;
  file_model.chains[2].beta_rad += 2e-3;
  file_model.chains[1].zero_offset_rad += 1e-3;
  const std::string path = ::testing::TempDir() + "/rrr_truth_model.yaml";
  std::ofstream(path) << to_yaml(file_model);

  StageTruthOptions o;
  o.truth_model = path;
  o.flaw_scale = 0;
  const PlantParams p = plant_params(o);
  PlantState s = make_plant(p);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(fields(s.geometry.chains[i]), fields(file_model.chains[i])) << "chain " << i;

  const auto sp = setpoint_for(file_model, Pose{40, -30, 0.05});
  for (int k = 0; k < 2000; ++k) step_plant(s, p, sp, true);
  const FkResult of_file = forward_kinematics(file_model, links(s), s.pose);
  const FkResult of_theoretical = forward_kinematics(load_model("theoretical"), links(s), s.pose);
  ASSERT_TRUE(of_file.converged && of_theoretical.converged);
  EXPECT_NEAR(s.pose.x_mm, of_file.pose.x_mm, 1e-12);
  EXPECT_NEAR(s.pose.y_mm, of_file.pose.y_mm, 1e-12);
  EXPECT_NEAR(s.pose.phi_rad, of_file.pose.phi_rad, 1e-14);
  // ... and not the theoretical model's pose: the file's changes move the platform.
  const double off_um = 1e3 * std::hypot(s.pose.x_mm - of_theoretical.pose.x_mm, s.pose.y_mm - of_theoretical.pose.y_mm);
  std::printf("[ file ] the file's truth is %.0f um from the theoretical model's FK at the same joints\n", off_um);
  EXPECT_GT(off_um, 50.0);
}

TEST(StageTruth, SameSeedSameGeometryOtherSeedOther) {
  StageTruthOptions o;
  o.flaw_seed = 7;
  o.joint_clearance_mm = 0.003;
  const PlantState a = make_plant(plant_params(o)), b = make_plant(plant_params(o));
  o.flaw_seed = 8;
  const PlantState c = make_plant(plant_params(o));
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(fields(a.geometry.chains[i]), fields(b.geometry.chains[i]));
    const auto fa = fields(a.geometry.chains[i]), fc = fields(c.geometry.chains[i]);
    for (size_t f = 0; f < fa.size(); ++f) EXPECT_NE(fa[f], fc[f]) << "chain " << i << " field " << f;
    EXPECT_EQ(a.rod_play_mm[i], b.rod_play_mm[i]);
    EXPECT_NE(a.rod_play_mm[i], c.rod_play_mm[i]);
  }
}

TEST(StageTruth, FlawScaleMultipliesEveryDeviation) {
  const StageModel nominal = load_model("theoretical");
  StageTruthOptions o;
  o.joint_clearance_mm = 0.002;
  o.dead_band_rad = 1e-5;
  o.compliance_s2 = 6e-7;
  const PlantParams p1 = plant_params(o);
  o.flaw_scale = 10;
  const PlantParams p10 = plant_params(o);
  EXPECT_DOUBLE_EQ(p10.flaws.length_sigma_mm, 10 * p1.flaws.length_sigma_mm);
  EXPECT_DOUBLE_EQ(p10.flaws.angle_sigma_rad, 10 * p1.flaws.angle_sigma_rad);
  EXPECT_DOUBLE_EQ(p10.flaws.zero_offset_sigma_rad, 10 * p1.flaws.zero_offset_sigma_rad);
  EXPECT_DOUBLE_EQ(p10.flaws.drift_ppm_per_hour, 10 * p1.flaws.drift_ppm_per_hour);
  EXPECT_DOUBLE_EQ(p10.flaws.joint_clearance_mm, 10 * p1.flaws.joint_clearance_mm);
  EXPECT_DOUBLE_EQ(p10.drive.backlash_rad, 10 * p1.drive.backlash_rad);
  EXPECT_DOUBLE_EQ(p10.drive.dead_band_rad, 10 * p1.drive.dead_band_rad);
  EXPECT_DOUBLE_EQ(p10.drive.compliance_s2, 10 * p1.drive.compliance_s2);
  const PlantState s1 = make_plant(p1), s10 = make_plant(p10);
  double largest = 0;
  for (int i = 0; i < 3; ++i) {
    const auto n = fields(nominal.chains[i]), g1 = fields(s1.geometry.chains[i]), g10 = fields(s10.geometry.chains[i]);
    for (size_t f = 0; f < n.size(); ++f) {
      const double d1 = g1[f] - n[f], d10 = g10[f] - n[f];
      EXPECT_NE(d1, 0.0);
      // Rounding of a 100 mm length is 1.4e-14 mm; ten of them stay below 1e-12.
      EXPECT_NEAR(d10, 10 * d1, 1e-12) << "chain " << i << " field " << f;
      largest = std::max(largest, std::abs(d10));
    }
    EXPECT_NEAR(s10.rod_play_mm[i], 10 * s1.rod_play_mm[i], 1e-15);
  }
  std::printf("[ scale ] largest deviation of a field at scale 10: %.3f (mm or rad)\n", largest);
}

// Stiction: the drive does not move for a step below breakaway, and for a larger one stops
// within the dead band of its setpoint.
TEST(StageTruth, DeadBandHoldsSmallStepsAndPassesLargeOnes) {
  StageTruthOptions o;
  o.dead_band_rad = 1e-4;  // 267 encoder counts
  const PlantParams p = plant_params(o);
  const int32_t band = counts(o.dead_band_rad);
  auto run = [](const PlantParams& pp, int32_t step) {
    PlantState s = make_plant(pp);
    auto sp = encoder_counts(s);
    const auto start = sp;
    for (auto& c : sp) c += step;
    for (int k = 0; k < 2000; ++k) step_plant(s, pp, sp, true);
    std::array<int32_t, 3> moved{}, left{};
    const auto enc = encoder_counts(s);
    for (int i = 0; i < 3; ++i) {
      moved[i] = enc[i] - start[i];
      left[i] = sp[i] - enc[i];
    }
    return std::pair{moved, left};
  };
  const auto [small_moved, small_left] = run(p, band / 2);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(small_moved[i], 0) << "drive " << i;
  const auto [large_moved, large_left] = run(p, 10 * band);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(large_moved[i], 9 * band) << "drive " << i;
    EXPECT_LE(std::abs(large_left[i]), band + 1) << "drive " << i;
  }
  std::printf("[ dead band ] %d counts: a %d-count step moves 0; a %d-count step stops %d, %d, %d counts short\n",
              band, band / 2, 10 * band, large_left[0], large_left[1], large_left[2]);
  // Without the dead band the same small step is followed to within a count.
  PlantParams free_p = p;
  free_p.drive.dead_band_rad = 0;
  const auto [free_moved, free_left] = run(free_p, band / 2);
  for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(free_left[i]), 1) << "drive " << i;
}

// The platform's pose with rod lengths b_i + e_i, |e_i| <= c, is within sum_i |dp/db_i| c of the
// pose without play at the same joint angles (first order; 1 % for the second).
TEST(StageTruth, JointClearanceMovesThePoseWithinThePlay) {
  StageTruthOptions o;
  o.joint_clearance_mm = 0.005;
  const PlantParams with = plant_params(o);
  PlantParams rigid = with;
  rigid.flaws.joint_clearance_mm = 0;
  PlantState s = make_plant(with), r = make_plant(rigid);
  const double c = o.joint_clearance_mm;
  const Pose targets[] = {{30, 0, 0}, {-30, 20, 0.02}, {30, 0, 0}, {0, 0, 0}, {0, -40, -0.05}, {0, 0, 0}};
  double worst_ratio = 0, worst_um = 0;
  std::vector<Pose> at_home;
  for (const Pose& t : targets) {
    const auto sp = setpoint_for(r.geometry, t);
    for (int k = 0; k < 1500; ++k) {
      step_plant(s, with, sp, true);
      step_plant(r, rigid, sp, true);
      ASSERT_EQ(links(s), links(r));  // the drives do not feel the play
      if (k % 50 != 49) continue;
      const StageModel g = geometry_at(s, with, s.t_s);
      const auto r2 = loop_residual_mm2(g, s.pose, links(s));
      double bound = 0;
      for (int i = 0; i < 3; ++i) {
        const double len = std::sqrt(r2[i] + g.chains[i].b_mm * g.chains[i].b_mm);
        EXPECT_LE(std::abs(len - g.chains[i].b_mm), c * (1 + 1e-9)) << "rod " << i;
        // d pose / d b_i by a central difference at the pose without play.
        StageModel gp = geometry_at(r, rigid, r.t_s), gm = gp;
        gp.chains[i].b_mm += 1e-4;
        gm.chains[i].b_mm -= 1e-4;
        const Pose pp = forward_kinematics(gp, links(r), r.pose).pose, pm = forward_kinematics(gm, links(r), r.pose).pose;
        bound += std::hypot(pp.x_mm - pm.x_mm, pp.y_mm - pm.y_mm) / 2e-4 * c;
      }
      const double d = std::hypot(s.pose.x_mm - r.pose.x_mm, s.pose.y_mm - r.pose.y_mm);
      EXPECT_LE(d, 1.01 * bound) << "at t " << s.t_s;
      worst_ratio = std::max(worst_ratio, d / c);
      worst_um = std::max(worst_um, 1e3 * d);
    }
    if (t.x_mm == 0 && t.y_mm == 0) at_home.push_back(s.pose);
  }
  // The same setpoints reached from two directions leave the platform in two places.
  ASSERT_EQ(at_home.size(), 2u);
  const double between_um = 1e3 * std::hypot(at_home[0].x_mm - at_home[1].x_mm, at_home[0].y_mm - at_home[1].y_mm);
  std::printf("[ clearance ] +-%.1f um per rod: pose off the rigid one by up to %.2f um (%.2f x the play); "
              "home reached from +x and from -y: %.2f um apart\n", 1e3 * c, worst_um, worst_ratio, between_um);
  EXPECT_GT(worst_ratio, 0.2);  // the play shows
  EXPECT_GT(between_um, 0.2 * 1e3 * c);
}

// Compliance: the drive rod lags the motor by compliance times its acceleration, so the
// platform's deflection doubles with the compliance, and vanishes at rest.
TEST(StageTruth, ComplianceDeflectsInProportion) {
  auto run = [](double compliance_s2, std::vector<Pose>& poses, std::vector<std::array<double, 3>>& motors) {
    StageTruthOptions o;
    o.backlash_rad = 0;
    o.compliance_s2 = compliance_s2;
    const PlantParams p = plant_params(o);
    PlantState s = make_plant(p);
    const auto sp = setpoint_for(s.geometry, Pose{20, 10, 0.01});
    for (int k = 0; k < 2000; ++k) {
      step_plant(s, p, sp, true);
      poses.push_back(s.pose);
      motors.push_back({s.drives[0].motor_rad, s.drives[1].motor_rad, s.drives[2].motor_rad});
      for (const DriveState& d : s.drives) {
        EXPECT_NEAR(d.link_rad, d.motor_rad - compliance_s2 * d.accel_rad_s2, 1e-15);
      }
    }
  };
  std::vector<Pose> p0, p1, p2;
  std::vector<std::array<double, 3>> m0, m1, m2;
  run(0, p0, m0);
  run(6.3e-7, p1, m1);  // a drive train resonating at 200 Hz
  run(12.6e-7, p2, m2);
  EXPECT_EQ(m0, m1);  // the motors do not feel the compliance
  EXPECT_EQ(m0, m2);
  double peak1 = 0, peak2 = 0;
  for (size_t k = 0; k < p0.size(); ++k) {
    peak1 = std::max(peak1, std::hypot(p1[k].x_mm - p0[k].x_mm, p1[k].y_mm - p0[k].y_mm));
    peak2 = std::max(peak2, std::hypot(p2[k].x_mm - p0[k].x_mm, p2[k].y_mm - p0[k].y_mm));
  }
  const double at_rest = std::hypot(p2.back().x_mm - p0.back().x_mm, p2.back().y_mm - p0.back().y_mm);
  std::printf("[ compliance ] peak deflection during the move %.2f um at 6.3e-7 s^2, %.2f um at 1.26e-6 s^2; "
              "%.2g um at rest\n", 1e3 * peak1, 1e3 * peak2, 1e3 * at_rest);
  EXPECT_GT(peak1, 1e-4);
  EXPECT_NEAR(peak2 / peak1, 2.0, 0.02);
  EXPECT_LT(at_rest, 1e-6);
}

}  // namespace
}  // namespace rrr::sim

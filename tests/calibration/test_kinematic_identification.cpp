// Identification of the chain parameters from synthetic measurements of a stage with known
// deviations: the truth is recovered within its reported uncertainty, the first move to the
// paper's points lands within 10 um, outliers are reported and ignored, and a design that
// cannot identify the geometry says so.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "calibration_test_support.hpp"
#include "rrr/calibration/kinematic_identification.hpp"
#include "rrr/calibration/pose_design.hpp"

namespace rrr::calibration {
namespace {

using testing::first_move;
using testing::measure;
using testing::measure_with_play;
using testing::perturbed;

const StageModel& theoretical() {
  static const StageModel m = load_model("theoretical");
  return m;
}

const PoseDesign& design30() {
  static const PoseDesign d = design_poses(theoretical(), DesignOptions{});
  return d;
}

TEST(PoseDesign, ThirtyPosesClearOfThePaperPointsAndWellConditioned) {
  const PoseDesign& d = design30();
  std::printf("design: %d candidates, %zu poses, log det %.2f, condition %.1f, sigma_min %.3g "
              "(relative %.3g)\n",
              d.candidates, d.poses.size(), d.log_det, d.condition, d.min_singular_value,
              d.min_relative_singular_value);
  ASSERT_EQ(d.poses.size(), 30u);
  EXPECT_GT(d.candidates, 300);
  double phi_min = 1, phi_max = -1;
  for (const Pose& p : d.poses) {
    for (const TestPoint& t : paper_test_points()) {
      EXPECT_GE(std::hypot(p.x_mm - t.pose.x_mm, p.y_mm - t.pose.y_mm), 5.0)
          << "pose (" << p.x_mm << ", " << p.y_mm << ") is paper point " << t.number;
    }
    const IkResult ik = inverse_kinematics(theoretical(), p);
    EXPECT_EQ(ik.status, IkStatus::ok);
    EXPECT_LE(ik.condition, 5.0);
    phi_min = std::min(phi_min, p.phi_rad);
    phi_max = std::max(phi_max, p.phi_rad);
  }
  // The design uses the rotation range (h_i, beta_i and the base joints separate only by it).
  EXPECT_LT(phi_min, -0.1);
  EXPECT_GT(phi_max, 0.1);
  // Every direction identifiable, by two decades over the 1e-4 threshold.
  EXPECT_GT(d.min_relative_singular_value, 1e-3);
  // The greedy D-optimal choice beats the first 30 candidates of the grid in log det.
  const std::vector<Pose> cand = candidate_poses(theoretical(), DesignOptions{});
  const std::vector<Pose> first(cand.begin(), cand.begin() + 30);
  const Identifiability naive = analyse_identifiability(
      identification_jacobian(theoretical(), ideal_observations(theoretical(), first), NoiseModel{}), 0);
  std::printf("first 30 grid candidates: log det %.2f, condition %.3g\n", naive.log_det, naive.condition);
  EXPECT_GT(d.log_det, naive.log_det + 10.0);
}

TEST(KinematicIdentification, JacobianAgreesWithCentralDifferences) {
  const StageModel truth = perturbed(theoretical(), 3, 0.5, 2e-3);
  const std::vector<Observation> obs = measure(truth, design30().poses, 3);
  const NoiseModel noise;
  const Eigen::MatrixXd J = identification_jacobian(truth, obs, noise);
  const std::array<double, kParams> p0 = model_parameters(truth);
  double worst = 0;
  for (int k = 0; k < kParams; ++k) {
    const double h = is_length(k) ? 1e-5 : 1e-7;
    std::array<double, kParams> pp = p0, pm = p0;
    pp[k] += h;
    pm[k] -= h;
    for (size_t n = 0; n < obs.size(); ++n) {
      const auto rp = loop_closure_residual_mm(with_parameters(truth, pp), obs[n]);
      const auto rm = loop_closure_residual_mm(with_parameters(truth, pm), obs[n]);
      const auto s = loop_closure_sigma_mm(truth, obs[n], noise);
      for (int i = 0; i < 3; ++i) {
        const double fd = (rp[i] - rm[i]) / (2 * h) / s[i];
        const double ad = J(3 * static_cast<Eigen::Index>(n) + i, k);
        worst = std::max(worst, std::abs(fd - ad) / std::max(1.0, std::abs(ad)));
      }
    }
  }
  EXPECT_LT(worst, 1e-5);
}

struct Case {
  const char* start;
  double sigma_len_mm, sigma_ang_rad;
};

// Over several seeds: the fit's error in each parameter against its reported sigma, and the
// first move with the fitted model against the true stage.
void check_recovery(const Case& c, int seeds) {
  const StageModel start = load_model(c.start);
  int within3 = 0, counted = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const StageModel truth = perturbed(theoretical(), static_cast<unsigned>(seed), c.sigma_len_mm, c.sigma_ang_rad);
    const std::vector<Observation> obs = measure(truth, design30().poses, static_cast<unsigned>(seed));
    ASSERT_EQ(obs.size(), 30u);
    const IdentificationResult r = identify_kinematics(start, obs);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_TRUE(r.fully_identified());
    EXPECT_EQ(r.outliers, 0);
    const std::array<double, kParams> pt = model_parameters(truth);
    for (int k = 0; k < kParams; ++k) {
      if (r.parameters[k].held) continue;
      ASSERT_GT(r.parameters[k].sigma, 0.0) << parameter_name(k);
      ++counted;
      if (std::abs(r.parameters[k].value - pt[k]) <= 3.0 * r.parameters[k].sigma) ++within3;
    }
    const auto before = first_move(start, truth);
    const auto after = first_move(r.model, truth);
    std::printf("%s, deviations %.2f mm / %.1f mrad, seed %d: first move before %.1f um (max), "
                "after max %.2f um (|dx| %.2f, |dy| %.2f), median %.2f um; sigma scale %.2f, "
                "rms %.3f um, %d iterations\n",
                c.start, c.sigma_len_mm, c.sigma_ang_rad * 1e3, seed, before.max_um, after.max_um,
                after.max_abs_dx_um, after.max_abs_dy_um, after.median_um, r.sigma_scale,
                r.residual_rms_mm * 1e3, r.iterations);
    EXPECT_TRUE(after.all_reached);
    EXPECT_LE(after.max_abs_dx_um, 10.0);
    EXPECT_LE(after.max_abs_dy_um, 10.0);
    EXPECT_LE(after.max_um, 10.0);
    EXPECT_LE(after.median_um, 3.0);
    EXPECT_GT(r.sigma_scale, 0.5);
    EXPECT_LT(r.sigma_scale, 1.5);
  }
  std::printf("%d of %d parameter errors within 3 sigma\n", within3, counted);
  EXPECT_GE(within3, 0.95 * counted);
}

TEST(KinematicIdentification, RecoversSmallDeviationsFromTheTheoreticalModel) {
  check_recovery({"theoretical", 0.05, 2e-4}, 5);
}

TEST(KinematicIdentification, RecoversTenTimesLargerDeviations) {
  check_recovery({"theoretical", 0.5, 2e-3}, 5);
}

TEST(KinematicIdentification, RecoversFromTheModifiedModel) {
  check_recovery({"modified-1", 0.5, 2e-3}, 3);
}

// Drives with play (ten times the simulated stage's default), poses approached from both
// sides: the play is identified with the geometry, each within 3 of its sigmas, and the first
// move lands; with the sides not given, the play is not observed and the fit absorbs it as a
// bias (the first move's median then misses the 3 um).
TEST(KinematicIdentification, IdentifiesTheDrivesPlayWhenPosesAreApproachedFromBothSides) {
  constexpr double kPlay = 40e-6;
  int within3 = 0, counted = 0;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    StageModel truth = perturbed(theoretical(), seed, 0.5, 2e-3);
    for (Chain& c : truth.chains) c.backlash_rad = kPlay;
    const std::vector<Observation> obs = measure_with_play(truth, design30().poses, seed, kPlay);
    const IdentificationResult r = identify_kinematics(theoretical(), obs);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_TRUE(r.fully_identified());
    EXPECT_TRUE(r.at_start.not_observed.empty());
    EXPECT_TRUE(r.held.empty());
    const std::array<double, kParams> pt = model_parameters(truth);
    for (int k = 0; k < kParams; ++k) {
      ASSERT_GT(r.parameters[k].sigma, 0.0) << parameter_name(k);
      ++counted;
      if (std::abs(r.parameters[k].value - pt[k]) <= 3.0 * r.parameters[k].sigma) ++within3;
    }
    const auto after = first_move(r.model, truth);
    std::vector<Observation> blind = obs;
    for (Observation& o : blind) o.approach = {};
    const IdentificationResult rb = identify_kinematics(theoretical(), blind);
    ASSERT_TRUE(rb.ok) << rb.message;
    EXPECT_EQ(rb.at_start.not_observed.size(), 3u);
    EXPECT_EQ(rb.held.size(), 3u);
    const auto biased = first_move(rb.model, truth);
    std::printf("seed %u: play identified %.2f %.2f %.2f urad (sigma %.2f, truth %.0f); first move max %.2f um, "
                "median %.2f um; with the sides unknown max %.2f um, median %.2f um\n",
                seed, r.model.chains[0].backlash_rad * 1e6, r.model.chains[1].backlash_rad * 1e6,
                r.model.chains[2].backlash_rad * 1e6, r.parameters[kBacklash].sigma * 1e6, kPlay * 1e6,
                after.max_um, after.median_um, biased.max_um, biased.median_um);
    EXPECT_LE(after.max_abs_dx_um, 10.0);
    EXPECT_LE(after.max_abs_dy_um, 10.0);
    EXPECT_LE(after.median_um, 3.0);
    for (int i = 0; i < 3; ++i) {
      const double sigma = r.parameters[kParamsPerChain * i + kBacklash].sigma;
      EXPECT_LT(sigma, 4e-6);  // a tenth of the play
      EXPECT_NEAR(r.model.chains[i].backlash_rad, kPlay, 3 * sigma);
    }
    EXPECT_GT(biased.median_um, after.median_um);
  }
  std::printf("%d of %d parameter errors within 3 sigma\n", within3, counted);
  EXPECT_GE(within3, 0.95 * counted);
}

// All poses approached from one side: the play and the encoder zero are one, and the play is
// the one held (at its start value), not the zero.
TEST(KinematicIdentification, PlayApproachedFromOneSideIsHeldNotTheZero) {
  StageModel truth = perturbed(theoretical(), 5, 0.05, 2e-4);
  std::vector<Observation> obs = measure_with_play(truth, design30().poses, 5, 0.0);
  for (Observation& o : obs) o.approach = {1, 1, 1};
  const IdentificationResult r = identify_kinematics(theoretical(), obs);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.held.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.held[static_cast<size_t>(i)], kParamsPerChain * i + kBacklash) << parameter_name(r.held[static_cast<size_t>(i)]);
  }
  EXPECT_EQ(r.at_start.unidentifiable.size(), 3u);
  for (const Direction& d : r.at_start.unidentifiable) std::printf("one side: %s\n", d.description.c_str());
}

TEST(KinematicIdentification, OutlierAndOccludedMarkerReportedAndIgnored) {
  const StageModel truth = perturbed(theoretical(), 11, 0.5, 2e-3);
  std::vector<Observation> obs = measure(truth, design30().poses, 11);
  obs[4].pose_stage.x_mm += 1.0;  // a wrong pose, 1 mm off
  // A marker hidden: the pose from the two left, a few hundred um and a rotation off.
  obs[17].pose_stage.y_mm -= 0.25;
  obs[17].pose_stage.phi_rad += 2e-3;
  const IdentificationResult r = identify_kinematics(theoretical(), obs);
  ASSERT_TRUE(r.ok) << r.message;
  for (size_t n = 0; n < obs.size(); ++n) {
    const bool bad = n == 4 || n == 17;
    EXPECT_EQ(r.poses[n].down_weighted, bad) << "pose " << n << ": " << r.poses[n].norm_sigma
                                              << " sigma, weight " << r.poses[n].weight;
    if (bad) {
      std::printf("pose %zu: residuals %.1f %.1f %.1f um, %.0f sigma, weight %.2g\n", n,
                  r.poses[n].residual_mm[0] * 1e3, r.poses[n].residual_mm[1] * 1e3,
                  r.poses[n].residual_mm[2] * 1e3, r.poses[n].norm_sigma, r.poses[n].weight);
      EXPECT_GT(r.poses[n].norm_sigma, 50.0);
      EXPECT_LT(r.poses[n].weight, 0.01);
    }
  }
  EXPECT_EQ(r.outliers, 2);
  const auto after = first_move(r.model, truth);
  std::printf("with the two bad poses: first move max %.2f um, median %.2f um\n", after.max_um,
              after.median_um);
  EXPECT_LE(after.max_um, 10.0);
  EXPECT_LE(after.median_um, 3.0);
  // Without the robust loss the same poses spoil the fit: the bound above is not trivial.
  IdentificationOptions plain;
  plain.loss = RobustLoss::none;
  const IdentificationResult rp = identify_kinematics(theoretical(), obs, plain);
  ASSERT_TRUE(rp.ok) << rp.message;
  const auto spoiled = first_move(rp.model, truth);
  std::printf("plain least squares on the same poses: first move max %.2f um, median %.2f um\n",
              spoiled.max_um, spoiled.median_um);
  EXPECT_GT(spoiled.max_um, 10.0);
}

TEST(KinematicIdentification, OptimisticNoiseModelStillFindsOnlyTheBadPoses) {
  // The vision is five times noisier (5 um, 50 urad) than the noise model says.
  const StageModel truth = perturbed(theoretical(), 12, 0.5, 2e-3);
  std::vector<Observation> obs = measure(truth, design30().poses, 12, 5e-3, 5e-5);
  obs[9].pose_stage.x_mm += 1.0;
  obs[21].pose_stage.y_mm -= 0.3;
  const IdentificationResult r = identify_kinematics(theoretical(), obs);
  ASSERT_TRUE(r.ok) << r.message;
  std::printf("noise 5x the model's: loss scale raised to %.1f sigma, sigma scale %.2f, %d down-weighted\n",
              r.loss_scale_sigma, r.sigma_scale, r.outliers);
  EXPECT_GT(r.loss_scale_sigma, 15.0);
  for (size_t n = 0; n < obs.size(); ++n) {
    EXPECT_EQ(r.poses[n].down_weighted, n == 9 || n == 21) << "pose " << n << ": " << r.poses[n].norm_sigma;
  }
  EXPECT_GT(r.sigma_scale, 3.5);
  EXPECT_LT(r.sigma_scale, 7.0);
  const auto after = first_move(r.model, truth);
  std::printf("noise 5x: first move max %.2f um, median %.2f um\n", after.max_um, after.median_um);
  EXPECT_LE(after.max_um, 10.0);
}

TEST(KinematicIdentification, AllPosesAtOnePointReportUnidentifiableDirections) {
  const StageModel truth = perturbed(theoretical(), 5, 0.5, 2e-3);
  const std::vector<Pose> same(30, Pose{40.0, -20.0, 0.05});
  const std::vector<Observation> obs = measure(truth, same, 5);
  const IdentificationResult r = identify_kinematics(theoretical(), obs);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_FALSE(r.fully_identified());
  // Three residuals at one pose determine at most three combinations of the 21 parameters.
  EXPECT_EQ(r.at_start.unidentifiable.size(), 18u);
  // The 18 and the three drives' play, which no pose here says the side of.
  EXPECT_EQ(r.at_start.not_observed.size(), 3u);
  EXPECT_EQ(r.held.size(), 18u + 3u);
  const std::array<double, kParams> p0 = model_parameters(theoretical());
  for (int k : r.held) EXPECT_EQ(r.parameters[k].value, p0[k]) << parameter_name(k);
  for (int k = 0; k < kParams; ++k) {
    EXPECT_TRUE(std::isfinite(r.parameters[k].value)) << parameter_name(k);
    EXPECT_TRUE(std::isfinite(r.parameters[k].sigma)) << parameter_name(k);
    // Nothing moves further than the deviations could explain (no nonsense from a null space).
    EXPECT_LT(std::abs(r.parameters[k].value - p0[k]), is_length(k) ? 5.0 : 0.05) << parameter_name(k);
  }
  std::printf("one point: %zu directions unidentifiable, e.g. %s (relative sv %.2g)\n",
              r.at_start.unidentifiable.size(), r.at_start.unidentifiable.front().description.c_str(),
              r.at_start.unidentifiable.front().relative_singular_value);
}

TEST(KinematicIdentification, OneOrientationLeavesSixDirectionsAndStillHitsThePaperPoints) {
  // At a single phi only C_i - A_i enters the loop equations: per chain, the platform joint's
  // offset and the base joint's position trade against each other (2 directions per chain).
  DesignOptions o;
  o.phi_rad = {0.0};
  const PoseDesign d = design_poses(theoretical(), o);
  const StageModel truth = perturbed(theoretical(), 8, 0.5, 2e-3);
  const std::vector<Observation> obs = measure(truth, d.poses, 8);
  const IdentificationResult r = identify_kinematics(theoretical(), obs);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.at_start.unidentifiable.size(), 6u);
  for (const Direction& dir : r.at_start.unidentifiable) {
    // Exactly zero without noise; the 10 urad of phi noise lifts them to about 1e-6.
    EXPECT_LT(dir.relative_singular_value, 2e-5) << dir.description;
    std::printf("phi = 0 only: unidentifiable %s (relative sv %.2g)\n", dir.description.c_str(),
                dir.relative_singular_value);
  }
  EXPECT_EQ(r.at_start.not_observed.size(), 3u);  // the drives' play: no side given
  EXPECT_EQ(r.held.size(), 6u + 3u);
  // The other 15 are well determined.
  EXPECT_GT(r.at_start.singular_values[14] / r.at_start.singular_values[0], 1e-3);
  // The paper points are at phi = 0 too, where the held combination does not matter.
  const auto after = first_move(r.model, truth);
  EXPECT_LE(after.max_um, 10.0);
  EXPECT_LE(after.median_um, 3.0);
}

TEST(KinematicIdentification, RefusesBadInputWithAReason) {
  EXPECT_FALSE(identify_kinematics(theoretical(), {}).ok);
  std::vector<Observation> obs = measure(theoretical(), design30().poses, 2);
  obs[3].theta_joint_rad[1] = std::nan("");
  const IdentificationResult r = identify_kinematics(theoretical(), obs);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("observation 3"), std::string::npos) << r.message;
}

TEST(KinematicIdentification, ResultWritesAsAModelFile) {
  const StageModel truth = perturbed(theoretical(), 4, 0.5, 2e-3);
  const IdentificationResult r =
      identify_kinematics(theoretical(), measure(truth, design30().poses, 4));
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.model.name, "theoretical-identified");
  const StageModel back = parse_model_yaml(to_yaml(r.model), "round trip");
  const auto a = model_parameters(r.model), b = model_parameters(back);
  for (int k = 0; k < kParams; ++k) EXPECT_NEAR(a[k], b[k], 1e-12) << parameter_name(k);
  const auto fm = first_move(back, truth);
  EXPECT_LE(fm.max_um, 10.0);
}

}  // namespace
}  // namespace rrr::calibration

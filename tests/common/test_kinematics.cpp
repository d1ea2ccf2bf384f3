// Reference kinematics: IK/FK round trip, Jacobian against finite differences, statuses.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "rrr/kinematics.hpp"
#include "rrr/workspace.hpp"

namespace rrr {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

class AllModels : public ::testing::TestWithParam<std::string> {};

// IK then FK (seeded at home) returns the pose: 31 x 31 positions over the test square times
// 11 orientations in [-10, 10] deg = 10,571 poses per model.
TEST_P(AllModels, IkThenFkReturnsThePose) {
  const StageModel m = load_model(GetParam());
  int n = 0;
  double worst_mm = 0, worst_rad = 0;
  for (int ip = 0; ip <= 10; ++ip) {
    for (int iy = 0; iy <= 30; ++iy) {
      for (int ix = 0; ix <= 30; ++ix) {
        const Pose p{-75.0 + 5.0 * ix, -75.0 + 5.0 * iy, (-10.0 + 2.0 * ip) * kDeg};
        const IkResult ik = inverse_kinematics(m, p);
        ASSERT_EQ(ik.status, IkStatus::ok) << p.x_mm << " " << p.y_mm << " " << p.phi_rad;
        const FkResult fk = forward_kinematics(m, ik.theta_rad, Pose{});
        ASSERT_TRUE(fk.converged) << p.x_mm << " " << p.y_mm << " " << p.phi_rad;
        const double e_mm = std::max(std::abs(fk.pose.x_mm - p.x_mm), std::abs(fk.pose.y_mm - p.y_mm));
        const double e_rad = std::abs(fk.pose.phi_rad - p.phi_rad);
        worst_mm = std::max(worst_mm, e_mm);
        worst_rad = std::max(worst_rad, e_rad);
        ASSERT_LE(e_mm, 1e-9) << "pose " << p.x_mm << " " << p.y_mm << " " << p.phi_rad;
        ASSERT_LE(e_rad, 1e-12) << "pose " << p.x_mm << " " << p.y_mm << " " << p.phi_rad;
        ++n;
      }
    }
  }
  EXPECT_GE(n, 10000);
  std::printf("[ model %s ] %d poses, worst %.3g mm, %.3g rad\n", GetParam().c_str(), n, worst_mm,
              worst_rad);
}

// Jacobian of eq. (9) (theta_dot = J X_dot) against central differences of the IK.
TEST_P(AllModels, JacobianMatchesCentralDifferences) {
  const StageModel m = load_model(GetParam());
  double worst = 0;
  for (int k = 0; k < 7 * 7 * 5; ++k) {
    const Pose p{-75.0 + 25.0 * (k % 7), -75.0 + 25.0 * ((k / 7) % 7), (-10.0 + 5.0 * (k / 49)) * kDeg};
    const IkResult ik = inverse_kinematics(m, p);
    ASSERT_EQ(ik.status, IkStatus::ok);
    const Eigen::Matrix3d J = jacobian(m, p, ik.theta_rad);
    Eigen::Matrix3d Jfd;
    const double h[3] = {1e-4, 1e-4, 1e-6};
    for (int c = 0; c < 3; ++c) {
      Pose a = p, b = p;
      double* pa = c == 0 ? &a.x_mm : c == 1 ? &a.y_mm : &a.phi_rad;
      double* pb = c == 0 ? &b.x_mm : c == 1 ? &b.y_mm : &b.phi_rad;
      *pa += h[c];
      *pb -= h[c];
      const IkResult ia = inverse_kinematics(m, a), ib = inverse_kinematics(m, b);
      for (int r = 0; r < 3; ++r) {
        Jfd(r, c) = std::remainder(ia.theta_rad[r] - ib.theta_rad[r], 2 * kPi) / (2 * h[c]);
      }
    }
    for (int c = 0; c < 3; ++c) {
      const double rel = (J.col(c) - Jfd.col(c)).norm() / Jfd.col(c).norm();
      worst = std::max(worst, rel);
      EXPECT_LE(rel, 1e-6) << "column " << c << " at " << p.x_mm << " " << p.y_mm << " "
                           << p.phi_rad << "\nJ =\n" << J << "\nJfd =\n" << Jfd;
    }
  }
  std::printf("[ model %s ] worst relative Jacobian error %.3g\n", GetParam().c_str(), worst);
}

TEST_P(AllModels, TestSquareIsReachableAndWellConditioned) {
  const StageModel m = load_model(GetParam());
  for (double phi_deg : {-10.0, 0.0, 10.0}) {
    const ConditioningStats s = square_conditioning(m, phi_deg * kDeg, kTestSquareSideMm, 5.0);
    EXPECT_EQ(s.unreachable, 0);
    EXPECT_EQ(s.singular, 0);
    EXPECT_GE(s.min_condition, 1.0);
    EXPECT_LT(s.max_condition, 2.7) << "phi " << phi_deg;
  }
}

INSTANTIATE_TEST_SUITE_P(Paper, AllModels, ::testing::ValuesIn(builtin_model_names()),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s) c = c == '-' ? '_' : c;
                           return s;
                         });

// The per-chain solution satisfies the loop equation (4) and the documented working mode:
// B_i lies counter-clockwise of A_i -> C_i for elbow = +1.
TEST(Kinematics, ChainSolutionSatisfiesLoopEquationInItsWorkingMode) {
  StageModel m = load_model("theoretical");
  const Pose p{12.5, -33.0, 4 * kDeg};
  for (int elbow : {+1, -1}) {
    for (auto& c : m.chains) c.elbow = elbow;
    const IkResult ik = inverse_kinematics(m, p);
    ASSERT_EQ(ik.status, IkStatus::ok);
    const auto f = loop_residual_mm2(m, p, ik.theta_rad);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(std::abs(f[i]), 1e-9);
      const Chain& c = m.chains[i];
      const double ax = c.d_mm * std::cos(c.alpha_rad), ay = c.d_mm * std::sin(c.alpha_rad);
      const double cx = p.x_mm + c.h_mm * std::cos(c.beta_rad + p.phi_rad) - ax;
      const double cy = p.y_mm + c.h_mm * std::sin(c.beta_rad + p.phi_rad) - ay;
      const double bx = c.a_mm * std::cos(ik.theta_rad[i]), by = c.a_mm * std::sin(ik.theta_rad[i]);
      const double cross = cx * by - cy * bx;  // > 0: B counter-clockwise of A->C
      EXPECT_GT(cross * elbow, 0) << "chain " << i + 1 << " elbow " << elbow;
    }
  }
}

TEST(Kinematics, UnreachablePoseNamesTheChainAndHasNoNaN) {
  const StageModel m = load_model("theoretical");
  // Along -u_1 (30 deg) chain 1 is fully stretched at 199 mm.
  const Pose far{250.0 * std::cos(30 * kDeg), 250.0 * std::sin(30 * kDeg), 0};
  const IkResult r = inverse_kinematics(m, far);
  EXPECT_EQ(r.status, IkStatus::unreachable);
  EXPECT_EQ(r.chain, 1);
  for (double t : r.theta_rad) EXPECT_EQ(t, 0.0);
  const IkResult up = inverse_kinematics(m, Pose{0, -250, 0});
  EXPECT_EQ(up.status, IkStatus::unreachable);
  EXPECT_EQ(up.chain, 3);
  const IkResult nan = inverse_kinematics(m, Pose{std::nan(""), 0, 0});
  EXPECT_EQ(nan.status, IkStatus::unreachable);
  const IkResult inf = inverse_kinematics(m, Pose{0, 0, INFINITY});
  EXPECT_EQ(inf.status, IkStatus::unreachable);
}

TEST(Kinematics, NearlyStretchedChainIsSingular) {
  const StageModel m = load_model("theoretical");
  for (double s : {198.99999, 199.0}) {
    const IkResult r = inverse_kinematics(m, Pose{s * std::cos(30 * kDeg), s * std::sin(30 * kDeg), 0});
    EXPECT_EQ(r.status, IkStatus::singular) << s;
    EXPECT_GT(r.condition, kSingularConditionBound);
    for (double t : r.theta_rad) EXPECT_TRUE(std::isfinite(t));
  }
  // Well inside, the same direction is fine.
  EXPECT_EQ(inverse_kinematics(m, Pose{150 * std::cos(30 * kDeg), 150 * std::sin(30 * kDeg), 0}).status,
            IkStatus::ok);
}

TEST(Kinematics, ConditionIsInfiniteAtAParallelSingularity) {
  // Rotating the platform so far that the follower rods all point at the platform centre
  // makes E rank deficient; scan phi at home for the largest condition and check it is singular.
  const StageModel m = load_model("theoretical");
  double worst = 0;
  for (int k = -1800; k <= 1800; ++k) {
    const IkResult r = inverse_kinematics(m, Pose{0, 0, k * 0.1 * kDeg});
    if (r.status != IkStatus::unreachable) worst = std::max(worst, r.condition);
  }
  EXPECT_GT(worst, kSingularConditionBound);
}

TEST(Kinematics, AssemblyModesContainTheIkPoseAndAllCloseTheLoops) {
  const StageModel m = load_model("modified-1");
  const Pose p{30, 60, 0};
  const IkResult ik = inverse_kinematics(m, p);
  ASSERT_EQ(ik.status, IkStatus::ok);
  const auto modes = assembly_modes(m, ik.theta_rad, p);
  ASSERT_GE(modes.size(), 2u);
  EXPECT_LE(modes.size(), 6u);
  EXPECT_NEAR(modes[0].x_mm, p.x_mm, 1e-9);
  EXPECT_NEAR(modes[0].y_mm, p.y_mm, 1e-9);
  EXPECT_NEAR(modes[0].phi_rad, p.phi_rad, 1e-12);
  for (const Pose& q : modes) {
    for (double f : loop_residual_mm2(m, q, ik.theta_rad)) EXPECT_LT(std::abs(f), 1e-6);
  }
  // FK seeded near another mode finds that mode, not the IK pose.
  const FkResult other = forward_kinematics(m, ik.theta_rad, modes[1]);
  EXPECT_TRUE(other.converged);
  EXPECT_NEAR(other.pose.x_mm, modes[1].x_mm, 1e-9);
}

TEST(Kinematics, FkReportsNonConvergence) {
  const StageModel m = load_model("theoretical");
  // Joint angles no pose can close: every drive rod pointing away from the platform.
  Joints th{};
  for (int i = 0; i < 3; ++i) th[i] = m.chains[i].alpha_rad;
  const FkResult r = forward_kinematics(m, th, Pose{});
  EXPECT_FALSE(r.converged);
  EXPECT_TRUE(std::isfinite(r.pose.x_mm) && std::isfinite(r.pose.y_mm) &&
              std::isfinite(r.pose.phi_rad));
}

TEST(Kinematics, ZeroOffsetShiftsTheJointAngle) {
  StageModel m = load_model("theoretical");
  const Pose p{10, 20, 0.05};
  const IkResult a = inverse_kinematics(m, p);
  m.chains[1].zero_offset_rad = 0.25;
  const IkResult b = inverse_kinematics(m, p);
  EXPECT_NEAR(std::remainder(a.theta_rad[1] - b.theta_rad[1] - 0.25, 2 * kPi), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(a.theta_rad[0], b.theta_rad[0]);
  const FkResult fk = forward_kinematics(m, b.theta_rad, Pose{});
  EXPECT_NEAR(fk.pose.y_mm, p.y_mm, 1e-9);
}

}  // namespace
}  // namespace rrr

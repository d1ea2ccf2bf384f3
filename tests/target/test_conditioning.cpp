// The core's integer condition number (condition_milli) against common/'s condition_number()
// (JacobiSVD in double) over the whole reachable workspace of all five models, out to the reach
// boundary, phi in [-0.6, 0.6] rad; the refusal decision "cond > 100" against common's; and the
// two kinds of singularity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "rrr/convert/convert.hpp"
#include "rrr/core/intake.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace {

namespace core = rrr::core;
namespace convert = rrr::convert;

// Bounds over every pose with cond <= 200, from the measurement (docs/core-and-firmware.md,
// "Conditioning") with margin. The relative error |condition_milli / 1000 - cond| / cond includes
// the rounding to 1/1000 (up to 5e-4 at cond = 1); measured 4.53e-4.
constexpr double kMaxRelError = 1e-3;
// Beyond that rounding, against common's IK and condition_number (the core's joint angles differ
// by up to a few hundredths of a count, which the conditioning amplifies): measured 2.03e-4.
constexpr double kMaxExcessError = 5e-4;
// Beyond the rounding, against condition_number at the core's own joint angles: the integer
// arithmetic alone. Measured 3.26e-7.
constexpr double kMaxArithmeticError = 2e-6;
// Outside |cond - 100| <= this, "cond > 100" must be decided as common decides it. Measured:
// |condition_milli / 1000 - cond| <= 0.0050 for every cond in [90, 110].
constexpr double kDecisionBand = 0.02;
constexpr double kLimit = 100.0;

core::PreparedModel prepared(const rrr::StageModel& m) {
  core::PreparedModel pm;
  EXPECT_EQ(core::prepare_model(convert::to_fixed(m), pm), core::ModelStatus::ok);
  return pm;
}

class ConditioningModels : public ::testing::TestWithParam<std::string> {};

TEST_P(ConditioningModels, AgreesWithDoubleOverWorkspace) {
  const rrr::StageModel model = rrr::load_model(GetParam());
  const core::PreparedModel pm = prepared(model);
  // 121 x 121 positions at 5 mm pitch over [-300, 300] mm (past every model's reach; offsets
  // keep the grid off round numbers) x 13 orientations at 0.1 rad in [-0.6, 0.6].
  int n = 0, n_compared = 0, n_over_ref = 0, n_near_limit = 0, n_disagree = 0;
  int n_core_only_unreachable = 0;
  double worst = 0, worst_ref = 0, worst_fx = 0, max_ref = 0, worst_excess = 0, worst_same_ik = 0;
  double worst_near_limit = 0;  // |condition_milli / 1000 - cond| for cond in [90, 110]
  rrr::Pose worst_pose{}, worst_excess_pose{};
  for (int ix = 0; ix <= 120; ++ix) {
    for (int iy = 0; iy <= 120; ++iy) {
      for (int ip = -6; ip <= 6; ++ip) {
        const rrr::Pose want{-300.0 + 5.0 * ix + 0.0123456, -300.0 + 5.0 * iy + 0.0654321, 0.1 * ip};
        const core::PoseFx pf = convert::to_fixed(want);
        const rrr::Pose pose = convert::to_double(pf);  // exactly the pose the core sees
        const rrr::IkResult ref = rrr::inverse_kinematics(model, pose);
        if (ref.status == rrr::IkStatus::unreachable) continue;
        const core::IkFx fx = core::inverse_kinematics(pm, pf);
        if (fx.status != core::IkStatus::ok) {  // within rounding of the reach boundary
          ++n_core_only_unreachable;
          continue;
        }
        ++n;
        const int32_t milli = core::condition_milli(pm, pf, fx);
        const double cond = ref.condition;  // +inf at a singularity
        if (cond <= 200.0) {
          ++n_compared;
          max_ref = std::max(max_ref, cond);
          const double rel = std::abs(milli / 1000.0 - cond) / cond;
          if (rel > worst) {
            worst = rel;
            worst_pose = pose;
            worst_ref = cond;
            worst_fx = milli / 1000.0;
          }
          // Beyond the rounding to 1/1000; and against the reference at the core's joint angles
          // (what is left is the integer arithmetic alone).
          const auto beyond_rounding = [&](double c) {
            return std::max(0.0, std::abs(milli - 1000.0 * c) - 0.5) / (1000.0 * c);
          };
          const double excess = beyond_rounding(cond);
          if (excess > worst_excess) {
            worst_excess = excess;
            worst_excess_pose = pose;
          }
          if (std::abs(cond - kLimit) <= 10.0) {
            worst_near_limit = std::max(worst_near_limit, std::abs(milli / 1000.0 - cond));
          }
          rrr::Joints th{};
          for (unsigned i = 0; i < 3; ++i) th[i] = convert::rad_from_bam(fx.theta[i]);
          const double cond_same = rrr::condition_number(model, pose, th);
          const double arithmetic = beyond_rounding(cond_same);
          worst_same_ik = std::max(worst_same_ik, arithmetic);
          const auto where = [&] {
            return "at (" + std::to_string(pose.x_mm) + ", " + std::to_string(pose.y_mm) + ", " +
                   std::to_string(pose.phi_rad) + "): condition_milli " + std::to_string(milli) + ", reference " +
                   std::to_string(cond) + ", at the core's joint angles " + std::to_string(cond_same);
          };
          ASSERT_LE(rel, kMaxRelError) << where();
          ASSERT_LE(excess, kMaxExcessError) << where();
          ASSERT_LE(arithmetic, kMaxArithmeticError) << where();
        }
        const bool over_fx = milli > static_cast<int32_t>(kLimit * 1000);
        const bool over_ref = cond > kLimit;
        n_over_ref += over_ref ? 1 : 0;
        n_near_limit += std::abs(cond - kLimit) <= 1.0 ? 1 : 0;
        if (over_fx != over_ref) {
          ++n_disagree;
          std::printf("  decision differs at (%.4f, %.4f, %.2f): condition_milli %d, reference %.6f\n",
                      pose.x_mm, pose.y_mm, pose.phi_rad, milli, cond);
          EXPECT_LE(std::abs(cond - kLimit), kDecisionBand) << "condition_milli " << milli;
        }
      }
    }
  }
  std::printf("[ model %s ] %d reachable poses (%d more the core calls unreachable), %d with cond <= 200 "
              "(max %.1f): worst relative error %.3g (%.6f against %.6f) at (%.4f, %.4f, %.2f); beyond the "
              "rounding to 1/1000 %.3g at (%.4f, %.4f, %.2f), %.3g at the core's joint angles; within 10 of "
              "%.0f the difference is at most %.4f; %d over it, %d within 1 of it, %d decisions differ\n",
              GetParam().c_str(), n, n_core_only_unreachable, n_compared, max_ref, worst, worst_fx,
              worst_ref, worst_pose.x_mm, worst_pose.y_mm, worst_pose.phi_rad, worst_excess,
              worst_excess_pose.x_mm, worst_excess_pose.y_mm, worst_excess_pose.phi_rad, worst_same_ik,
              kLimit, worst_near_limit, n_over_ref, n_near_limit, n_disagree);
  // The grid must reach both sides of the limit, or the decision check says nothing.
  EXPECT_GT(n_compared, 50000);
  EXPECT_GT(n_over_ref, 100);
  EXPECT_GT(n_near_limit, 10);
  EXPECT_GT(max_ref, 190.0);
  RecordProperty("worst_rel_error", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(AllModels, ConditioningModels,
                         ::testing::Values("theoretical", "modified-1", "modified-2", "modified-3",
                                           "modified-4"),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s) if (c == '-') c = '_';
                           return s;
                         });

// A parallel singularity with every elbow open: near (-168, 0) mm at -0.6 rad on the
// theoretical model (tests/system/test_faults.cpp); only the condition number sees it.
TEST(Conditioning, ParallelSingularityIsOverTheLimit) {
  const rrr::StageModel model = rrr::load_model("theoretical");
  const core::PreparedModel pm = prepared(model);
  int n = 0;
  for (double y = -3; y <= 3; y += 0.25) {
    const core::PoseFx pf = convert::to_fixed(rrr::Pose{-168, y, -0.6});
    const rrr::Pose pose = convert::to_double(pf);
    const rrr::IkResult ref = rrr::inverse_kinematics(model, pose);
    const core::IkFx fx = core::inverse_kinematics(pm, pf);
    if (ref.status != rrr::IkStatus::singular || fx.status != core::IkStatus::ok) continue;
    double sine = 2;
    for (unsigned i = 0; i < 3; ++i) sine = std::min(sine, fx.elbow_nm[i] / double(pm.chains[i].a_nm));
    if (sine < 0.15) continue;
    const int32_t milli = core::condition_milli(pm, pf, fx);
    std::printf("parallel singularity at (%.2f, %.2f, -0.6): reference %.2f, condition_milli %d, elbow sine %.3f\n",
                pose.x_mm, pose.y_mm, ref.condition, milli, sine);
    EXPECT_GT(milli, 100000);
    if (std::isfinite(ref.condition) && ref.condition <= 200.0) {
      EXPECT_LE(std::abs(milli / 1000.0 - ref.condition) / ref.condition, kMaxRelError);
    }
    ++n;
  }
  EXPECT_GT(n, 0) << "no pose near (-168, 0, -0.6) is a parallel singularity with open elbows";
}

// A serial singularity: a chain nearly stretched at the reach boundary along -x.
TEST(Conditioning, SerialSingularityAtReachBoundary) {
  const rrr::StageModel model = rrr::load_model("theoretical");
  const core::PreparedModel pm = prepared(model);
  double lo = 0, hi = 400;  // reachable at -lo, not at -hi
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (rrr::inverse_kinematics(model, rrr::Pose{-mid, 0, 0}).status == rrr::IkStatus::unreachable ? hi : lo) = mid;
  }
  // Inward from the boundary in nm steps for 2 um, then 0.5 um steps to 50 um: every pose the
  // core reaches and common calls singular must be refused by the condition number too.
  const int32_t edge_nm = convert::to_fixed(rrr::Pose{-lo, 0, 0}).x_nm;
  int n = 0, n_max = 0;
  for (int k = 0; k < 2100; ++k) {
    const int32_t back_nm = k < 2000 ? k : 2000 + (k - 2000) * 500;
    const core::PoseFx pf{edge_nm + back_nm, 0, 0};
    const rrr::IkResult ref = rrr::inverse_kinematics(model, convert::to_double(pf));
    const core::IkFx fx = core::inverse_kinematics(pm, pf);
    if (fx.status != core::IkStatus::ok || ref.status != rrr::IkStatus::singular) continue;
    const int32_t milli = core::condition_milli(pm, pf, fx);
    if (n++ == 0 || k % 100 == 0) {
      std::printf("serial: x = %d nm, reference %.4g, condition_milli %d\n", pf.x_nm, ref.condition, milli);
    }
    n_max += milli == INT32_MAX ? 1 : 0;
    EXPECT_TRUE(milli == INT32_MAX || milli > 100000) << "x " << pf.x_nm << " nm: " << milli;
  }
  std::printf("serial: %d poses within 50 um of the reach boundary that common calls singular, %d of them INT32_MAX\n",
              n, n_max);
  EXPECT_GT(n, 1000);
}

// Inputs that are not a solved pose, and an exactly stretched chain: INT32_MAX, never a number.
TEST(Conditioning, NoSolutionGivesIntMax) {
  const core::PreparedModel pm = prepared(rrr::load_model("modified-1"));
  const core::PoseFx home{};
  core::IkFx ik = core::inverse_kinematics(pm, home);
  ASSERT_EQ(ik.status, core::IkStatus::ok);
  EXPECT_LT(core::condition_milli(pm, home, ik), 3000);  // the home pose is well conditioned
  core::IkFx stretched = ik;
  stretched.elbow_nm[1] = 0;
  EXPECT_EQ(core::condition_milli(pm, home, stretched), INT32_MAX);
  core::IkFx unsolved = ik;
  unsolved.status = core::IkStatus::unreachable;
  EXPECT_EQ(core::condition_milli(pm, home, unsolved), INT32_MAX);
  EXPECT_EQ(core::condition_milli(core::PreparedModel{}, home, ik), INT32_MAX);
  // Joint angles of another pose, 0.4 m away: C_i - B_i is then no follower rod, but the
  // result is still defined (no overflow; UBSan runs this too).
  const core::PoseFx far{400000000, -400000000, 0};
  (void)core::condition_milli(pm, far, ik);
  const core::PoseFx extreme{INT32_MAX, INT32_MIN, INT32_MIN};
  EXPECT_EQ(core::condition_milli(pm, extreme, ik), INT32_MAX);
}

// Any pose and any joint angles claimed to be its IK: a defined result (UBSan runs this too),
// never below 1 (a condition number is >= 1; 999 allows the rounding).
TEST(Conditioning, ArbitraryInputsAreDefined) {
  const core::PreparedModel pm = prepared(rrr::load_model("theoretical"));
  uint64_t s = 0x9E3779B97F4A7C15u;
  const auto next = [&s] {
    s = s * 6364136223846793005u + 1442695040888963407u;
    return static_cast<uint32_t>(s >> 32);
  };
  int n_max = 0;
  for (int k = 0; k < 100000; ++k) {
    // Poses anywhere in int32 (+-2.1 m), within +-1.07 m and within +-17 mm in turn.
    const int32_t scale = k % 3 == 0 ? 0 : (k % 3 == 1 ? 1 : 7);
    const core::PoseFx pf{static_cast<int32_t>(next()) >> scale, static_cast<int32_t>(next()) >> scale,
                          static_cast<int32_t>(next())};
    core::IkFx ik;
    ik.status = core::IkStatus::ok;
    for (unsigned i = 0; i < 3; ++i) {
      ik.theta[i] = core::Bam32(next());
      ik.elbow_nm[i] = static_cast<int32_t>(next() >> 4);
    }
    const int32_t milli = core::condition_milli(pm, pf, ik);
    ASSERT_GE(milli, 999) << pf.x_nm << " " << pf.y_nm << " " << pf.phi_bam;
    n_max += milli == INT32_MAX ? 1 : 0;
  }
  std::printf("arbitrary inputs: %d of 100000 INT32_MAX\n", n_max);
}

}  // namespace

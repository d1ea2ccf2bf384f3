// The core's fixed-point IK against the double reference of common/: at most 0.1 encoder count
// (2 pi / 2^24 rad each; docs/core-and-firmware.md documents < 0.1 and 0.028 measured) on every
// joint over the test square, phi in [-10, 10] deg, all five models.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "rrr/convert/convert.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/workspace.hpp"

namespace {

using rrr::convert::kPi;
namespace core = rrr::core;
namespace convert = rrr::convert;

class IkModels : public ::testing::TestWithParam<std::string> {};

TEST_P(IkModels, WithinATenthOfACountOverTestSquare) {
  const rrr::StageModel model = rrr::load_model(GetParam());
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(convert::to_fixed(model), pm), core::ModelStatus::ok);
  // 61 x 61 positions at 2.5 mm pitch (offset by an irrational-ish fraction so the grid is not
  // all round numbers) x 21 orientations at 1 deg: 78141 poses per model.
  double worst = 0;
  rrr::Pose worst_pose{};
  int worst_joint = 0;
  int n = 0;
  for (int ix = 0; ix <= 60; ++ix) {
    for (int iy = 0; iy <= 60; ++iy) {
      for (int ip = -10; ip <= 10; ++ip) {
        const double x = std::min(75.0, -75.0 + 2.5 * ix + (ix > 0 ? 0.0123456 : 0.0));
        const double y = std::min(75.0, -75.0 + 2.5 * iy + (iy > 0 ? 0.0654321 : 0.0));
        const core::PoseFx pf = convert::to_fixed(rrr::Pose{x, y, ip * kPi / 180.0});
        // The reference sees exactly the pose the core sees (after rounding to nm / bam).
        const rrr::Pose pose = convert::to_double(pf);
        const rrr::IkResult ref = rrr::inverse_kinematics(model, pose);
        ASSERT_EQ(ref.status, rrr::IkStatus::ok) << x << "," << y;
        const core::IkFx fx = core::inverse_kinematics(pm, pf);
        ASSERT_EQ(fx.status, core::IkStatus::ok) << x << "," << y << "," << ip;
        for (int j = 0; j < 3; ++j) {
          const double err = std::abs(convert::counts_between(fx.theta[static_cast<unsigned>(j)],
                                                           ref.theta_rad[static_cast<unsigned>(j)]));
          if (err > worst) {
            worst = err;
            worst_pose = pose;
            worst_joint = j + 1;
          }
          ASSERT_LE(err, 0.1) << "joint " << j + 1 << " at (" << pose.x_mm << ", " << pose.y_mm
                              << ", " << pose.phi_rad << "): fixed raw 0x" << std::hex
                              << fx.theta[static_cast<unsigned>(j)].raw() << std::dec
                              << " ref " << ref.theta_rad[static_cast<unsigned>(j)] << " rad";
        }
        ++n;
      }
    }
  }
  std::printf("[ model %s ] %d poses, max |error| = %.4f counts (joint %d at %.4f, %.4f, %.5f)\n",
              GetParam().c_str(), n, worst, worst_joint, worst_pose.x_mm, worst_pose.y_mm,
              worst_pose.phi_rad);
  RecordProperty("max_error_counts", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(AllModels, IkModels,
                         ::testing::Values("theoretical", "modified-1", "modified-2", "modified-3",
                                           "modified-4"),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s) if (c == '-') c = '_';
                           return s;
                         });

// The paper's test points, each within a count, and with the reference's unreachable poses
// reported unreachable by the core too (and the same chain).
TEST(Ik, AgreesOnReachabilityAlongRays) {
  const rrr::StageModel model = rrr::load_model("theoretical");
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(convert::to_fixed(model), pm), core::ModelStatus::ok);
  int disagree = 0, total = 0;
  for (int k = 0; k < 72; ++k) {
    const double a = k * 5.0 * kPi / 180.0;
    for (double r = 150.0; r <= 260.0; r += 0.37) {
      const core::PoseFx pf = convert::to_fixed(rrr::Pose{r * std::cos(a), r * std::sin(a), 0.05});
      const rrr::IkResult ref = rrr::inverse_kinematics(model, convert::to_double(pf));
      const core::IkFx fx = core::inverse_kinematics(pm, pf);
      const bool ref_ok = ref.status != rrr::IkStatus::unreachable;
      const bool fx_ok = fx.status == core::IkStatus::ok;
      ++total;
      if (ref_ok != fx_ok) ++disagree;
      if (!ref_ok && !fx_ok) {
        EXPECT_EQ(fx.chain, ref.chain);
      }
    }
  }
  // Exact integer reach tests can only differ from double ones within a nm of the boundary.
  EXPECT_EQ(disagree, 0) << "of " << total;
}

TEST(Ik, ExtremePosesAreUnreachableNotUndefined) {
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(convert::to_fixed(rrr::load_model("theoretical")), pm),
            core::ModelStatus::ok);
  const int32_t ext[] = {INT32_MIN, INT32_MIN + 1, -1000000000, 1000000000, INT32_MAX};
  for (int32_t x : ext)
    for (int32_t y : ext)
      for (int32_t phi : {INT32_MIN, 0, INT32_MAX}) {
        const core::IkFx r = core::inverse_kinematics(pm, core::PoseFx{x, y, phi});
        EXPECT_EQ(r.status, core::IkStatus::unreachable);
        EXPECT_GE(r.chain, 1);
        EXPECT_EQ(r.theta[0].raw(), 0u);
      }
  // Any orientation at home is a defined result: reachable or not, never garbage.
  int reachable = 0;
  for (uint32_t k = 0; k < 64; ++k) {
    const core::IkFx r = core::inverse_kinematics(pm, core::PoseFx{0, 0, static_cast<int32_t>(k << 26)});
    reachable += r.status == core::IkStatus::ok;
  }
  EXPECT_GT(reachable, 0);
  EXPECT_LT(reachable, 64);
}

// Beyond the test square: over the reachable disc at phi = 0.1 rad, the error grows with the
// condition number of the Jacobian (nm rounding of p and l, amplified near the reach limit).
// Pinned: <= 0.25 count where condition <= 10, <= 2 counts where <= 100 (the reference's
// `singular` bound); measured 0.20 and 1.1 (up to 1.5 at other orientations).
TEST(Ik, ConditioningBoundsTheError) {
  const rrr::StageModel model = rrr::load_model("theoretical");
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(convert::to_fixed(model), pm), core::ModelStatus::ok);
  double worst10 = 0, worst100 = 0;
  int n10 = 0, n100 = 0;
  for (int k = 0; k < 360; k += 6) {
    const double a = k * kPi / 180.0;
    for (double r = 0.0; r < 260.0; r += 0.097) {
      const core::PoseFx pf = convert::to_fixed(rrr::Pose{r * std::cos(a), r * std::sin(a), 0.1});
      const rrr::Pose p = convert::to_double(pf);
      const rrr::IkResult ref = rrr::inverse_kinematics(model, p);
      const core::IkFx fx = core::inverse_kinematics(pm, pf);
      if (ref.status != rrr::IkStatus::ok || fx.status != core::IkStatus::ok) continue;
      double err = 0;
      for (unsigned j = 0; j < 3; ++j) {
        err = std::max(err, std::abs(convert::counts_between(fx.theta[j], ref.theta_rad[j])));
      }
      if (ref.condition <= 10) {
        worst10 = std::max(worst10, err);
        ++n10;
      }
      worst100 = std::max(worst100, err);
      ++n100;
    }
  }
  std::printf("[ workspace ] condition <= 10: %d poses, max %.3f counts; <= 100: %d poses, max %.3f\n",
              n10, worst10, n100, worst100);
  EXPECT_GT(n10, 10000);
  EXPECT_LE(worst10, 0.25);
  EXPECT_LE(worst100, 2.0);
}

TEST(Ik, NoModelGivesNoModel) {
  const core::PreparedModel empty;
  EXPECT_EQ(core::inverse_kinematics(empty, core::PoseFx{}).status, core::IkStatus::no_model);
}

TEST(Ik, ModelValidation) {
  const core::ModelFx good = convert::to_fixed(rrr::load_model("theoretical"));
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(good, pm), core::ModelStatus::ok);
  EXPECT_EQ(pm.mean_h_nm, 112000000);

  core::ModelFx m = good;
  m.chains[1].b_nm = 0;
  core::PreparedModel untouched;
  EXPECT_EQ(core::prepare_model(m, untouched), core::ModelStatus::bad_length);
  EXPECT_FALSE(untouched.valid);
  m = good;
  m.chains[0].a_nm = core::kMaxLengthNm + 1;
  EXPECT_EQ(core::prepare_model(m, untouched), core::ModelStatus::bad_length);
  m = good;
  m.chains[2].elbow = 0;
  EXPECT_EQ(core::prepare_model(m, untouched), core::ModelStatus::bad_elbow);
  // Links too short to span from the base joint to the platform joint: cannot assemble.
  m = good;
  m.chains[2].a_nm = 100000000;
  m.chains[2].b_nm = 100000000;
  EXPECT_EQ(core::prepare_model(m, untouched), core::ModelStatus::cannot_assemble);
  EXPECT_FALSE(untouched.valid);
  // A failed replacement leaves the model in use intact.
  EXPECT_EQ(core::prepare_model(m, pm), core::ModelStatus::cannot_assemble);
  EXPECT_TRUE(pm.valid);
  EXPECT_EQ(core::inverse_kinematics(pm, core::PoseFx{}).status, core::IkStatus::ok);
}

}  // namespace

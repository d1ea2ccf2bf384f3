// IK and FK per pose. Baselines in the same run: IK by the paper's printed half-angle form of
// eq. (6) (corrected x-terms), FK by Newton with a finite-difference Jacobian.
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "rrr/kinematics.hpp"
#include "rrr/workspace.hpp"

namespace {

using namespace rrr;

std::vector<Pose> poses() {
  std::vector<Pose> v;
  for (int k = 0; k < 1024; ++k) {
    v.push_back({-75.0 + 150.0 * ((k * 37) % 101) / 100.0, -75.0 + 150.0 * ((k * 53) % 103) / 102.0,
                 -0.17 + 0.34 * ((k * 11) % 97) / 96.0});
  }
  return v;
}

const StageModel& model() {
  static const StageModel m = load_model("modified-1");
  return m;
}

void BM_IK_Reference(benchmark::State& st) {
  const auto ps = poses();
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(inverse_kinematics(model(), ps[i++ & 1023]));
  }
}
BENCHMARK(BM_IK_Reference);

// The three chain solutions alone, without the SVD conditioning that inverse_kinematics adds.
void BM_IK_ChainsOnly(benchmark::State& st) {
  const auto ps = poses();
  std::size_t i = 0;
  for (auto _ : st) {
    const Pose& p = ps[i++ & 1023];
    Joints th{};
    for (int c = 0; c < 3; ++c) chain_ik(model().chains[c], p, th[c]);
    benchmark::DoNotOptimize(th);
  }
}
BENCHMARK(BM_IK_ChainsOnly);

// Baseline: eq. (6) as printed, theta = 2 atan((-A +- sqrt(A^2 + B^2 - C^2)) / (C - B)), per chain,
// without status or conditioning.
void BM_IK_Baseline_HalfAngle(benchmark::State& st) {
  const auto ps = poses();
  std::size_t i = 0;
  for (auto _ : st) {
    const Pose& p = ps[i++ & 1023];
    Joints th{};
    for (int c = 0; c < 3; ++c) {
      const Chain& ch = model().chains[c];
      const double px = p.x_mm + ch.h_mm * std::cos(ch.beta_rad + p.phi_rad) - ch.d_mm * std::cos(ch.alpha_rad);
      const double py = p.y_mm + ch.h_mm * std::sin(ch.beta_rad + p.phi_rad) - ch.d_mm * std::sin(ch.alpha_rad);
      const double A = -2 * ch.a_mm * py, B = -2 * ch.a_mm * px;
      const double C = px * px + py * py + ch.a_mm * ch.a_mm - ch.b_mm * ch.b_mm;
      th[c] = 2 * std::atan((-A + std::sqrt(A * A + B * B - C * C)) / (C - B));
    }
    benchmark::DoNotOptimize(th);
  }
}
BENCHMARK(BM_IK_Baseline_HalfAngle);

void BM_FK_Reference(benchmark::State& st) {
  const auto ps = poses();
  std::vector<Joints> th;
  for (const Pose& p : ps) th.push_back(inverse_kinematics(model(), p).theta_rad);
  std::size_t i = 0;
  for (auto _ : st) {
    const std::size_t k = i++ & 1023;
    benchmark::DoNotOptimize(forward_kinematics(model(), th[k], Pose{}));
  }
}
BENCHMARK(BM_FK_Reference);

// Baseline: Newton with a forward-difference Jacobian of the loop residuals.
void BM_FK_Baseline_FiniteDifferenceNewton(benchmark::State& st) {
  const auto ps = poses();
  std::vector<Joints> th;
  for (const Pose& p : ps) th.push_back(inverse_kinematics(model(), p).theta_rad);
  std::size_t i = 0;
  for (auto _ : st) {
    const std::size_t k = i++ & 1023;
    Eigen::Vector3d X(0, 0, 0);
    for (int it = 0; it < 50; ++it) {
      auto f = [&](const Eigen::Vector3d& v) {
        const auto r = loop_residual_mm2(model(), Pose{v(0), v(1), v(2)}, th[k]);
        return Eigen::Vector3d(r[0], r[1], r[2]);
      };
      const Eigen::Vector3d f0 = f(X);
      Eigen::Matrix3d J;
      for (int c = 0; c < 3; ++c) {
        Eigen::Vector3d Xh = X;
        const double h = c < 2 ? 1e-6 : 1e-8;
        Xh(c) += h;
        J.col(c) = (f(Xh) - f0) / h;
      }
      const Eigen::Vector3d step = J.partialPivLu().solve(f0);
      X -= step;
      if (step.cwiseAbs().maxCoeff() < 1e-12) break;
    }
    benchmark::DoNotOptimize(X);
  }
}
BENCHMARK(BM_FK_Baseline_FiniteDifferenceNewton);

}  // namespace

BENCHMARK_MAIN();

// The identification of 30 poses (theoretical start, truth 0.5 mm / 2 mrad off, 40 urad of play
// in each drive with every pose's approach side known, 1 um / 10 urad noise): 24 parameters.
// Baseline in the same run: plain Gauss-Newton on the same standardised loop-closure
// residuals with a forward-difference Jacobian, no robust loss, no covariance, no
// identifiability analysis. Each reports the first move's worst miss at the paper points (um)
// as a counter, so a fast wrong answer shows.
#include <cmath>
#include <limits>
#include <vector>

#include <benchmark/benchmark.h>

#include "calibration_test_support.hpp"

namespace {

using namespace rrr;
using namespace rrr::calibration;

struct Data {
  StageModel start, truth;
  std::vector<Observation> obs;
};

Data make_data(bool with_bad_poses) {
  Data x;
  x.start = load_model("theoretical");
  x.truth = testing::perturbed(x.start, 1, 0.5, 2e-3);
  for (Chain& c : x.truth.chains) c.backlash_rad = 40e-6;
  x.obs = testing::measure_with_play(x.truth, design_poses(x.start).poses, 1, 40e-6);
  if (with_bad_poses) {  // as the outlier test: one pose 1 mm off, one with a hidden marker
    x.obs[4].pose_stage.x_mm += 1.0;
    x.obs[17].pose_stage.y_mm -= 0.25;
    x.obs[17].pose_stage.phi_rad += 2e-3;
  }
  return x;
}

const Data& data(bool with_bad_poses = false) {
  static const Data clean = make_data(false), bad = make_data(true);
  return with_bad_poses ? bad : clean;
}

// Standardised residuals (r / sigma), sigmas at the start model as identify_kinematics has them.
Eigen::VectorXd residuals(const Data& d, const std::array<double, kParams>& p,
                          const std::vector<std::array<double, 3>>& sigma) {
  const StageModel m = with_parameters(d.start, p);
  Eigen::VectorXd r(3 * static_cast<Eigen::Index>(d.obs.size()));
  for (size_t n = 0; n < d.obs.size(); ++n) {
    const auto rn = loop_closure_residual_mm(m, d.obs[n]);
    for (int i = 0; i < 3; ++i) r(3 * static_cast<Eigen::Index>(n) + i) = rn[i] / sigma[n][i];
  }
  return r;
}

StageModel gauss_newton_fd(const Data& d, int& iterations) {
  std::vector<std::array<double, 3>> sigma;
  for (const Observation& o : d.obs) sigma.push_back(loop_closure_sigma_mm(d.start, o, NoiseModel{}));
  std::array<double, kParams> p = model_parameters(d.start);
  Eigen::MatrixXd J(3 * static_cast<Eigen::Index>(d.obs.size()), kParams);
  double cost_before = std::numeric_limits<double>::infinity();
  for (iterations = 0; iterations < 50; ++iterations) {
    const Eigen::VectorXd r = residuals(d, p, sigma);
    // Converged when the cost no longer falls by a part in 1e10 (a forward difference cannot
    // resolve steps much below 1e-8 of the parameters, so a step criterion would never end).
    const double cost = r.squaredNorm();
    if (cost > cost_before * (1.0 - 1e-10)) break;
    cost_before = cost;
    for (int k = 0; k < kParams; ++k) {
      const double h = is_length(k) ? 1e-6 : 1e-8;
      std::array<double, kParams> q = p;
      q[k] += h;
      J.col(k) = (residuals(d, q, sigma) - r) / h;
    }
    const Eigen::VectorXd step = (J.transpose() * J).ldlt().solve(-J.transpose() * r);
    for (int k = 0; k < kParams; ++k) p[k] += step(k);
  }
  return with_parameters(d.start, p);
}

// Argument 1: two of the 30 poses bad (1 mm off; a hidden marker), as in the outlier test.
void BM_Identify_Ceres(benchmark::State& st) {
  const Data& d = data(st.range(0) != 0);
  IdentificationResult r;
  for (auto _ : st) {
    r = identify_kinematics(d.start, d.obs);
    benchmark::DoNotOptimize(r);
  }
  st.counters["first_move_max_um"] = testing::first_move(r.model, d.truth).max_um;
  st.counters["ceres_iterations"] = r.iterations;
}
BENCHMARK(BM_Identify_Ceres)->ArgName("bad_poses")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Ceres alone as the baseline solves: plain least squares, one stage (still with the
// identifiability analysis and the covariance).
void BM_Identify_CeresPlainLeastSquares(benchmark::State& st) {
  IdentificationOptions o;
  o.loss = RobustLoss::none;
  IdentificationResult r;
  for (auto _ : st) {
    r = identify_kinematics(data().start, data().obs, o);
    benchmark::DoNotOptimize(r);
  }
  st.counters["first_move_max_um"] = testing::first_move(r.model, data().truth).max_um;
  st.counters["ceres_iterations"] = r.iterations;
}
BENCHMARK(BM_Identify_CeresPlainLeastSquares)->Unit(benchmark::kMillisecond);

void BM_Identify_Baseline_GaussNewtonFiniteDifference(benchmark::State& st) {
  const Data& d = data(st.range(0) != 0);
  StageModel m;
  int iterations = 0;
  for (auto _ : st) {
    m = gauss_newton_fd(d, iterations);
    benchmark::DoNotOptimize(m);
  }
  st.counters["first_move_max_um"] = testing::first_move(m, d.truth).max_um;
  st.counters["iterations"] = iterations;
}
BENCHMARK(BM_Identify_Baseline_GaussNewtonFiniteDifference)
    ->ArgName("bad_poses")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

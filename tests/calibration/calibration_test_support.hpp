// Synthetic stages and measurements for the identification tests and benchmark: a true stage
// with known deviations from a start model, and what the vision and encoders would report.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "rrr/calibration/first_move.hpp"
#include "rrr/calibration/kinematic_identification.hpp"
#include "rrr/calibration/pose_design.hpp"
#include "rrr/workspace.hpp"

namespace rrr::calibration::testing {

// `base` with every length off by N(0, sigma_len_mm) and every angle by N(0, sigma_ang_rad)
// (the drives' play left as it is).
inline StageModel perturbed(const StageModel& base, unsigned seed, double sigma_len_mm,
                            double sigma_ang_rad) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::array<double, kParams> p = model_parameters(base);
  for (int k = 0; k < kParams; ++k) {
    if (k % kParamsPerChain == kBacklash) continue;  // geometry only: the play is the drives'
    p[k] += n01(rng) * (is_length(k) ? sigma_len_mm : sigma_ang_rad);
  }
  StageModel m = with_parameters(base, p);
  m.name = "truth";
  return m;
}

// What the stage's sensors make of exact observations: the encoder angles rounded to 24-bit
// counts, the vision's pose with Gaussian noise (seeded).
inline void add_counts_and_noise(std::vector<Observation>& obs, unsigned seed, double sigma_xy_mm,
                                 double sigma_phi_rad) {
  std::mt19937_64 rng(seed * 7919u + 17u);
  std::normal_distribution<double> n01(0.0, 1.0);
  constexpr double kCountRad = 2.0 * 3.14159265358979323846 / 16777216.0;
  for (Observation& o : obs) {
    for (double& th : o.theta_joint_rad) th = std::round(th / kCountRad) * kCountRad;
    o.pose_stage.x_mm += n01(rng) * sigma_xy_mm;
    o.pose_stage.y_mm += n01(rng) * sigma_xy_mm;
    o.pose_stage.phi_rad += n01(rng) * sigma_phi_rad;
  }
}

// The true stage at each pose: its IK gives the encoder angles (rounded to 24-bit counts), the
// vision reports the pose with Gaussian noise.
inline std::vector<Observation> measure(const StageModel& truth, const std::vector<Pose>& poses,
                                        unsigned seed, double sigma_xy_mm = 1e-3,
                                        double sigma_phi_rad = 1e-5) {
  std::vector<Observation> obs = ideal_observations(truth, poses);
  add_counts_and_noise(obs, seed, sigma_xy_mm, sigma_phi_rad);
  return obs;
}

// As measure(), on a stage whose drives have `play_rad` of play each: every pose is reached
// with each drive coming from a seeded side (+1 or -1, both on every joint), the encoder then
// reads the rod's angle plus half the play on that side, and the observation says the side.
inline std::vector<Observation> measure_with_play(const StageModel& truth, const std::vector<Pose>& poses,
                                                  unsigned seed, double play_rad) {
  std::vector<Observation> obs = ideal_observations(truth, poses);
  std::mt19937_64 rng(seed * 104729u + 3u);
  std::bernoulli_distribution side(0.5);
  for (size_t n = 0; n < obs.size(); ++n) {
    for (int i = 0; i < 3; ++i) {
      // The first two poses take both sides, whatever the draws, so every play is observed.
      const int a = n < 2 ? (n == 0 ? 1 : -1) : (side(rng) ? 1 : -1);
      obs[n].approach[i] = a;
      obs[n].theta_joint_rad[i] += 0.5 * a * play_rad;
    }
  }
  add_counts_and_noise(obs, seed, 1e-3, 1e-5);
  return obs;
}

// The first move to the paper points: the library's own (rrr/calibration/first_move.hpp).
using calibration::first_move;
using calibration::FirstMove;

}  // namespace rrr::calibration::testing

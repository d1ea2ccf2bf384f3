// The residual the identification minimises, templated for Ceres' Jets: one home for the
// equations, used by the fit, its Jacobian, the pose design and the benchmark's baseline.
#pragma once

#include <cmath>

#include <ceres/ceres.h>

#include "rrr/calibration/kinematic_identification.hpp"

namespace rrr::calibration::detail {

// Chain parameters p = (a, b, h, d, alpha, beta, zero, backlash), as ChainParam orders them.
template <typename T>
T chain_loop_residual(const T* p, const Pose& pose, double theta_joint_rad, int approach) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T ax = p[kD] * cos(p[kAlpha]);
  const T ay = p[kD] * sin(p[kAlpha]);
  const T th = theta_joint_rad + p[kZero] - (0.5 * approach) * p[kBacklash];
  const T bx = ax + p[kA] * cos(th);
  const T by = ay + p[kA] * sin(th);
  const T bp = p[kBeta] + pose.phi_rad;
  const T cx = pose.x_mm + p[kH] * cos(bp);
  const T cy = pose.y_mm + p[kH] * sin(bp);
  const T dx = cx - bx;
  const T dy = cy - by;
  return sqrt(dx * dx + dy * dy) - p[kB];
}

// One pose: three residuals, each divided by its sigma; a parameter block per chain.
struct LoopClosureCost {
  Observation obs;
  std::array<double, 3> inv_sigma{};

  template <typename T>
  bool operator()(const T* c0, const T* c1, const T* c2, T* r) const {
    const T* chains[3] = {c0, c1, c2};
    for (int i = 0; i < 3; ++i) {
      r[i] = chain_loop_residual(chains[i], obs.pose_stage, obs.theta_joint_rad[i], obs.approach[i]) * inv_sigma[i];
    }
    return true;
  }

  static ceres::CostFunction* create(const Observation& obs, const std::array<double, 3>& sigma_mm) {
    return new ceres::AutoDiffCostFunction<LoopClosureCost, 3, kParamsPerChain, kParamsPerChain,
                                           kParamsPerChain>(
        new LoopClosureCost{obs, {1.0 / sigma_mm[0], 1.0 / sigma_mm[1], 1.0 / sigma_mm[2]}});
  }
};

}  // namespace rrr::calibration::detail

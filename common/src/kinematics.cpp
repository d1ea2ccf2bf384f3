#include "rrr/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rrr {
namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * kPi);  // [-pi, pi]
  return a <= -kPi ? a + 2.0 * kPi : a;
}

// C_i - A_i in the stage frame.
Eigen::Vector2d base_to_platform_joint(const Chain& c, const Pose& p) {
  const double bp = c.beta_rad + p.phi_rad;
  return {p.x_mm + c.h_mm * std::cos(bp) - c.d_mm * std::cos(c.alpha_rad),
          p.y_mm + c.h_mm * std::sin(bp) - c.d_mm * std::sin(c.alpha_rad)};
}

// C_i - B_i in the stage frame (u, w of velocity_matrices).
Eigen::Vector2d follower(const Chain& c, const Pose& p, double theta_joint_rad) {
  const double th = theta_joint_rad + c.zero_offset_rad;
  return base_to_platform_joint(c, p) - c.a_mm * Eigen::Vector2d(std::cos(th), std::sin(th));
}

}  // namespace

const char* to_string(IkStatus s) {
  switch (s) {
    case IkStatus::ok: return "ok";
    case IkStatus::unreachable: return "unreachable";
    case IkStatus::singular: return "singular";
  }
  return "unknown";
}

bool chain_ik(const Chain& c, const Pose& pose, double& theta_rad) {
  const Eigen::Vector2d p = base_to_platform_joint(c, pose);
  const double rho = p.norm();
  if (!std::isfinite(rho) || rho > c.a_mm + c.b_mm || rho < std::abs(c.a_mm - c.b_mm) ||
      rho == 0.0) {
    return false;
  }
  // Law of cosines at A_i; clamp the last ulp so acos never sees |arg| > 1.
  const double cos_gamma =
      std::clamp((rho * rho + c.a_mm * c.a_mm - c.b_mm * c.b_mm) / (2.0 * c.a_mm * rho), -1.0, 1.0);
  const double theta_stage = std::atan2(p.y(), p.x()) + c.elbow * std::acos(cos_gamma);
  theta_rad = wrap_pi(theta_stage - c.zero_offset_rad);
  return true;
}

IkResult inverse_kinematics(const StageModel& model, const Pose& pose) {
  IkResult r;
  if (!std::isfinite(pose.x_mm) || !std::isfinite(pose.y_mm) || !std::isfinite(pose.phi_rad)) {
    r.status = IkStatus::unreachable;
    return r;
  }
  for (int i = 0; i < 3; ++i) {
    if (!chain_ik(model.chains[i], pose, r.theta_rad[i])) {
      r.theta_rad = {};
      r.status = IkStatus::unreachable;
      r.chain = i + 1;
      return r;
    }
  }
  r.condition = condition_number(model, pose, r.theta_rad);
  r.status = r.condition > kSingularConditionBound ? IkStatus::singular : IkStatus::ok;
  return r;
}

std::array<double, 3> loop_residual_mm2(const StageModel& model, const Pose& pose,
                                        const Joints& theta_rad) {
  std::array<double, 3> f{};
  for (int i = 0; i < 3; ++i) {
    const Chain& c = model.chains[i];
    f[i] = follower(c, pose, theta_rad[i]).squaredNorm() - c.b_mm * c.b_mm;
  }
  return f;
}

void velocity_matrices(const StageModel& model, const Pose& pose, const Joints& theta_rad,
                       Eigen::Matrix3d& D, Eigen::Matrix3d& E) {
  D.setZero();
  for (int i = 0; i < 3; ++i) {
    const Chain& c = model.chains[i];
    const double th = theta_rad[i] + c.zero_offset_rad;
    const Eigen::Vector2d uw = follower(c, pose, theta_rad[i]);
    const double u = uw.x(), w = uw.y();
    const double bp = c.beta_rad + pose.phi_rad;
    D(i, i) = c.a_mm * (w * std::cos(th) - u * std::sin(th));
    E(i, 0) = u;
    E(i, 1) = w;
    E(i, 2) = c.h_mm * (w * std::cos(bp) - u * std::sin(bp));
  }
}

Eigen::Matrix3d jacobian(const StageModel& model, const Pose& pose, const Joints& theta_rad) {
  Eigen::Matrix3d D, E;
  velocity_matrices(model, pose, theta_rad, D, E);
  return D.diagonal().cwiseInverse().asDiagonal() * E;
}

double condition_number(const StageModel& model, const Pose& pose, const Joints& theta_rad) {
  Eigen::Matrix3d D, E;
  velocity_matrices(model, pose, theta_rad, D, E);
  // Scale-free test for D: a chain whose links are (anti)parallel is at a serial singularity.
  for (int i = 0; i < 3; ++i) {
    const Chain& c = model.chains[i];
    if (std::abs(D(i, i)) <= 1e-12 * c.a_mm * c.b_mm) return std::numeric_limits<double>::infinity();
  }
  const double L = model.characteristic_length_mm();
  Eigen::Matrix3d Jh = D.diagonal().cwiseInverse().asDiagonal() * E;
  Jh.col(2) /= L;
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(Jh).singularValues();
  if (!(s(2) > 0.0) || !std::isfinite(s(0))) return std::numeric_limits<double>::infinity();
  const double k = s(0) / s(2);
  return std::isfinite(k) ? k : std::numeric_limits<double>::infinity();
}

FkResult forward_kinematics(const StageModel& model, const Joints& theta_rad, const Pose& seed,
                            const FkOptions& options) {
  FkResult r;
  r.pose = seed;
  Eigen::Matrix3d D, E;
  for (r.iterations = 0; r.iterations < options.max_iterations; ++r.iterations) {
    const auto f = loop_residual_mm2(model, r.pose, theta_rad);
    velocity_matrices(model, r.pose, theta_rad, D, E);
    // d f_i / d X = 2 E_i (differentiating eq. 4 with theta fixed).
    const Eigen::Vector3d fx(f[0], f[1], f[2]);
    Eigen::FullPivLU<Eigen::Matrix3d> lu(2.0 * E);
    if (!lu.isInvertible()) break;
    const Eigen::Vector3d step = lu.solve(fx);
    if (!step.allFinite()) break;
    r.pose.x_mm -= step(0);
    r.pose.y_mm -= step(1);
    r.pose.phi_rad -= step(2);
    const double L = model.characteristic_length_mm();
    const double step_mm = std::max({std::abs(step(0)), std::abs(step(1)), std::abs(step(2)) * L});
    if (step_mm < options.tolerance_mm) {
      ++r.iterations;
      break;
    }
    if (step_mm > 1e6) break;  // diverging
  }
  r.pose.phi_rad = wrap_pi(r.pose.phi_rad);
  r.residual_mm = 0;
  for (int i = 0; i < 3; ++i) {
    const Chain& c = model.chains[i];
    const double len = follower(c, r.pose, theta_rad[i]).norm();
    r.residual_mm = std::max(r.residual_mm, std::abs(len - c.b_mm));
  }
  const bool finite = std::isfinite(r.pose.x_mm) && std::isfinite(r.pose.y_mm) &&
                      std::isfinite(r.pose.phi_rad) && std::isfinite(r.residual_mm);
  r.converged = finite && r.iterations < options.max_iterations && r.residual_mm < 1e-9;
  if (!finite) {
    r.pose = seed;
    r.residual_mm = std::numeric_limits<double>::max();
    r.converged = false;
  }
  return r;
}

std::vector<Pose> assembly_modes(const StageModel& model, const Joints& theta_rad,
                                 const Pose& near) {
  // Seeds: C_1 on the circle of radius b_1 about B_1 (angle psi), platform at orientation phi.
  const Chain& c1 = model.chains[0];
  const double th1 = theta_rad[0] + c1.zero_offset_rad;
  const Eigen::Vector2d A1(c1.d_mm * std::cos(c1.alpha_rad), c1.d_mm * std::sin(c1.alpha_rad));
  const Eigen::Vector2d B1 = A1 + c1.a_mm * Eigen::Vector2d(std::cos(th1), std::sin(th1));
  const double L = model.characteristic_length_mm();
  std::vector<Pose> modes;
  constexpr int kSteps = 24;
  for (int ip = 0; ip < kSteps; ++ip) {
    for (int is = 0; is < kSteps; ++is) {
      const double phi = -kPi + 2.0 * kPi * ip / kSteps;
      const double psi = -kPi + 2.0 * kPi * is / kSteps;
      const Eigen::Vector2d C1 = B1 + c1.b_mm * Eigen::Vector2d(std::cos(psi), std::sin(psi));
      const double bp = c1.beta_rad + phi;
      const Pose seed{C1.x() - c1.h_mm * std::cos(bp), C1.y() - c1.h_mm * std::sin(bp), phi};
      const FkResult fk = forward_kinematics(model, theta_rad, seed);
      if (!fk.converged) continue;
      const bool dup = std::any_of(modes.begin(), modes.end(), [&](const Pose& m) {
        return std::hypot(m.x_mm - fk.pose.x_mm, m.y_mm - fk.pose.y_mm) < 1e-6 &&
               std::abs(wrap_pi(m.phi_rad - fk.pose.phi_rad)) * L < 1e-6;
      });
      if (!dup) modes.push_back(fk.pose);
    }
  }
  auto dist = [&](const Pose& m) {
    return std::hypot(m.x_mm - near.x_mm, m.y_mm - near.y_mm) +
           std::abs(wrap_pi(m.phi_rad - near.phi_rad)) * L;
  };
  std::sort(modes.begin(), modes.end(),
            [&](const Pose& a, const Pose& b) { return dist(a) < dist(b); });
  return modes;
}

}  // namespace rrr

// Double-precision reference kinematics of the 3-RRR stage: inverse (eq. 6), forward (Newton on
// eq. 4), assembly modes and the Jacobian (eqs. 8-9), corrected as in docs/errata.md. The fixed-point
// core, the simulator, the calibration and the tests all measure themselves against this.
// Never returns a NaN: a pose that cannot be solved gets a status instead.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Dense>

#include "rrr/core/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace rrr {

// Pose of the platform frame in the stage frame: X_stage_platform = (x, y, phi).
struct Pose {
  double x_mm = 0;
  double y_mm = 0;
  double phi_rad = 0;
};

// Joint angles theta_i as the encoders read them (theta_stage - zero_offset), rad.
using Joints = std::array<double, 3>;

enum class IkStatus { ok, unreachable, singular };
const char* to_string(IkStatus s);

// A pose whose homogeneous Jacobian has a condition number above this is `singular`: the
// controller's bound (core::kMaxConditionMilli, where the reason for it is), which refuses a move
// there.
inline constexpr double kSingularConditionBound = core::kMaxConditionMilli / 1000.0;

struct IkResult {
  Joints theta_rad{};            // valid when status != unreachable (0 otherwise)
  IkStatus status = IkStatus::unreachable;
  int chain = 0;                 // 1-based chain that cannot reach the pose; 0 if none
  double condition = 0;          // condition number of the homogeneous Jacobian; 0 if unreachable
};

// Per-chain inverse kinematics, eq. (6) in its geometric form:
//   p = C_i - A_i,  theta_stage = atan2(p_y, p_x) + elbow * acos((|p|^2 + a^2 - b^2) / (2 a |p|)).
// elbow = +1 puts B_i counter-clockwise of the line A_i C_i. Returns false when |p| is outside
// [|a - b|, a + b]. `theta_rad` is the joint angle (zero offset removed), wrapped to (-pi, pi].
bool chain_ik(const Chain& chain, const Pose& pose, double& theta_rad);

// All three chains, with status and conditioning.
IkResult inverse_kinematics(const StageModel& model, const Pose& pose);

// Residual of the loop equation (4) of chain i: |C_i - B_i|^2 - b_i^2, mm^2.
std::array<double, 3> loop_residual_mm2(const StageModel& model, const Pose& pose,
                                        const Joints& theta_rad);

struct FkOptions {
  int max_iterations = 50;
  double tolerance_mm = 1e-12;   // step size and |C_i - B_i| - b_i, both below this
};

struct FkResult {
  Pose pose{};
  bool converged = false;
  int iterations = 0;
  double residual_mm = 0;        // max_i | |C_i - B_i| - b_i |
};

// Newton on the three loop equations from `seed`. Converges to the assembly mode whose basin
// holds the seed; `converged` says whether the residual and the step fell below tolerance.
FkResult forward_kinematics(const StageModel& model, const Joints& theta_rad, const Pose& seed,
                            const FkOptions& options = {});

// Every assembly mode (up to six) for the given joint angles, found by Newton from a grid of
// seeds over platform orientation and the direction of the first follower rod, deduplicated.
// Sorted by distance from `near`.
std::vector<Pose> assembly_modes(const StageModel& model, const Joints& theta_rad,
                                 const Pose& near = {});

// D and E of eq. (8), D theta_dot = E X_dot, derived from eq. (4):
//   u, w = C_i - B_i;   D_ii = a_i (w cos theta_i - u sin theta_i);
//   E_i = [u, w, h_i (w cos(beta_i + phi) - u sin(beta_i + phi))].
void velocity_matrices(const StageModel& model, const Pose& pose, const Joints& theta_rad,
                       Eigen::Matrix3d& D, Eigen::Matrix3d& E);

// J = D^-1 E (eq. 9): theta_dot = J X_dot, X = (x_mm, y_mm, phi_rad).
// Requires D invertible (not at a workspace boundary).
Eigen::Matrix3d jacobian(const StageModel& model, const Pose& pose, const Joints& theta_rad);

// Condition number of J diag(1, 1, 1/L), L the characteristic length: sigma_max / sigma_min.
// +infinity at a singularity (D or E rank deficient).
double condition_number(const StageModel& model, const Pose& pose, const Joints& theta_rad);

}  // namespace rrr

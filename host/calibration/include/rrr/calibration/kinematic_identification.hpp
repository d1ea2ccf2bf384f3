// Kinematic self-calibration: the stage identifies its own geometry (the 21 chain parameters of
// a StageModel) and its drives' play (3 more, when the poses were approached from both sides)
// from measured platform poses and the encoder angles at them, by robust nonlinear
// least squares on the loop-closure equations. Pure: numbers in, a model out; never talks to LCM,
// a process or a clock, and never returns a model validate_model() would refuse.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace rrr::calibration {

// Parameters of chain i are k = 8 i + j, j in this order (units as StageModel stores them): the
// seven of the geometry, then the drive's play (Chain::backlash_rad).
inline constexpr int kParamsPerChain = 8;
inline constexpr int kParams = 3 * kParamsPerChain;
enum ChainParam : int { kA = 0, kB, kH, kD, kAlpha, kBeta, kZero, kBacklash };
// "chains[1].d_mm" for k = 10.
std::string parameter_name(int k);
// True for the length parameters (mm), false for the angles (rad).
bool is_length(int k);
std::array<double, kParams> model_parameters(const StageModel& model);
// `base` with its chains' numbers replaced (name, description and elbows kept).
StageModel with_parameters(const StageModel& base, const std::array<double, kParams>& p);

// One identification pose: the platform pose as the vision measured it (stage frame), the
// three encoder angles at it (theta_joint, theta_stage = theta_joint + zero_offset), and the
// direction each drive last moved in to get there: +1, -1, or 0 when not known. The drive rod
// stands at theta_joint - approach * backlash / 2; with no direction known for a joint, its
// play does not enter the residual and is not identified.
struct Observation {
  Pose pose_stage;
  Joints theta_joint_rad{};
  std::array<int, 3> approach{};
};

// 1-sigma measurement noise. The vision measures a pose to about 1 um and 10 urad; a 24-bit
// encoder quantises to 2 pi / 2^24 rad (0.37 urad, sigma of the rounding 0.11 urad).
struct NoiseModel {
  double sigma_xy_mm = 1e-3;
  double sigma_phi_rad = 1e-5;
  double sigma_theta_rad = 1.1e-7;
};

// Loop-closure residual of chain i, mm: |C_i(pose) - B_i(theta_i)| - b_i with
//   A_i = d_i (cos alpha_i, sin alpha_i),  B_i = A_i + a_i (cos(t_i), sin(t_i)),
//   t_i = theta_i + zero_i - approach_i * backlash_i / 2,
//   C_i = (x, y) + h_i (cos(beta_i + phi), sin(beta_i + phi))   (as common/src/kinematics.cpp).
std::array<double, 3> loop_closure_residual_mm(const StageModel& model, const Observation& obs);
// Its 1-sigma under `noise`, propagated through the residual at `model` (first order), mm.
std::array<double, 3> loop_closure_sigma_mm(const StageModel& model, const Observation& obs,
                                            const NoiseModel& noise);

// The identification Jacobian at `model`: 3 rows per observation (the residuals divided by
// their sigma, so dimensionless), kParams columns, by automatic differentiation of the very
// residual the fit minimises. Columns unscaled (per mm and per rad).
Eigen::MatrixXd identification_jacobian(const StageModel& model,
                                        const std::vector<Observation>& observations,
                                        const NoiseModel& noise);

// A direction of parameter space the poses do not determine.
struct Direction {
  double relative_singular_value = 0;       // sigma_k / sigma_max of the column-scaled Jacobian
  std::array<double, kParams> components{};  // unit vector in column-scaled coordinates
  std::string description;                   // its largest components, "0.71 chains[0].d_mm - ..."
};

struct Identifiability {
  // Parameters the observations carry no information on at all (a column of zeros: a drive's
  // play when no pose says which way the drive came). Left out of everything below.
  std::vector<int> not_observed;
  std::vector<double> singular_values;  // of the column-scaled Jacobian without them, descending
  double condition = 0;                 // sigma_max / sigma_min (+inf if rank deficient)
  double log_det = 0;                   // log det of (column-scaled J)^T (column-scaled J)
  std::vector<Direction> unidentifiable;  // relative singular value below the threshold
};

// Columns scaled to unit norm; a column of zeros is not observed (see Identifiability).
Identifiability analyse_identifiability(const Eigen::MatrixXd& jacobian,
                                        double relative_threshold);

enum class RobustLoss { cauchy, huber, none };

struct IdentificationOptions {
  NoiseModel noise;
  RobustLoss loss = RobustLoss::cauchy;
  // Scale of the robust loss on a pose's three standardised residuals together (a chi-square
  // with 3 degrees of freedom for a good pose): a pose whose residuals are c sigma in norm
  // gets weight 1 / (1 + (norm / c)^2) (Cauchy). With c = 5 a typical good pose keeps ~0.9, a
  // pose 10 sigma off 0.2. The fit starts from c = 1e4 (plain least squares from a start model
  // a millimetre off) and divides c by 10 per stage down to this, so a far outlier never sees
  // a scale that would let it steer. When the good poses' residuals are larger than the noise
  // model says, the final scale rises with their robust spread (see loss_scale_sigma in the
  // result), so an optimistic noise model does not turn good poses into outliers.
  double loss_scale_sigma = 5.0;
  // A pose whose final weight is below this is reported as down-weighted (an outlier).
  double down_weight_threshold = 0.5;
  // Directions whose singular value, relative to the largest, is below this are not
  // identifiable by the poses; the parameters most aligned with them are held at the start.
  // An exactly degenerate design (all poses at one point, or at one orientation) is lifted by
  // the measurement noise alone to about sigma / length (1e-3 mm / 100 mm = 1e-5; measured
  // 1e-6 ... 1.5e-5 with the default noise), which is no information; the designs of
  // design_poses() have 5e-3 and above (30 poses), a rotation range of only +-1 deg 3e-3. Scale this with
  // the noise when it is much larger than the default.
  double unidentifiable_threshold = 1e-4;
  int max_iterations_per_stage = 100;
  std::string name;         // name of the result model; "<start name>-identified" if empty
};

struct ParameterEstimate {
  double start = 0;
  double value = 0;
  double sigma = 0;     // 1-sigma from the covariance, scaled by the residual variance; 0 if held
  bool held = false;    // held at its start value (aligned with an unidentifiable direction,
                        // or not observed)
};

struct PoseResidual {
  std::array<double, 3> residual_mm{};  // per chain, at the solution
  double norm_sigma = 0;                // |standardised residuals| of the pose
  double weight = 1;                    // the robust loss's weight at the solution, 0..1
  bool down_weighted = false;
};

struct IdentificationResult {
  bool ok = false;              // solved, and the result passes validate_model
  std::string message;          // why not, when !ok; else a one-line summary
  StageModel model;             // the identified model (the start model when !ok)
  std::array<ParameterEstimate, kParams> parameters{};
  std::vector<PoseResidual> poses;   // one per observation, same order
  Identifiability at_start;
  Identifiability at_solution;
  std::vector<int> held;             // parameters held at their start values (not observed
                                     // ones included)
  int outliers = 0;                  // poses down-weighted
  double residual_rms_mm = 0;        // over the poses not down-weighted
  double sigma_scale = 0;            // sqrt of the reduced chi-square over those poses
  double loss_scale_sigma = 0;       // the robust loss's final scale (options' or raised), sigma
  int iterations = 0;                // Ceres iterations, all stages
  bool fully_identified() const { return at_start.unidentifiable.empty(); }
};

// Fits the chain parameters of `start` (elbows kept) to the observations. Never throws on bad
// data: a result that cannot be trusted comes back with ok = false and the reason.
IdentificationResult identify_kinematics(const StageModel& start,
                                         const std::vector<Observation>& observations,
                                         const IdentificationOptions& options = {});

}  // namespace rrr::calibration

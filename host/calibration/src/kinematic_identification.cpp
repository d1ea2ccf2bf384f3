#include "rrr/calibration/kinematic_identification.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "loop_closure.hpp"

namespace rrr::calibration {
namespace {

constexpr const char* kParamNames[kParamsPerChain] = {"a_mm",      "b_mm",     "h_mm",
                                                      "d_mm",      "alpha_rad", "beta_rad",
                                                      "zero_offset_rad", "backlash_rad"};

bool finite(const Observation& o) {
  return std::isfinite(o.pose_stage.x_mm) && std::isfinite(o.pose_stage.y_mm) &&
         std::isfinite(o.pose_stage.phi_rad) && std::isfinite(o.theta_joint_rad[0]) &&
         std::isfinite(o.theta_joint_rad[1]) && std::isfinite(o.theta_joint_rad[2]);
}

std::vector<std::array<double, 3>> sigmas(const StageModel& model,
                                          const std::vector<Observation>& observations,
                                          const NoiseModel& noise) {
  std::vector<std::array<double, 3>> s;
  s.reserve(observations.size());
  for (const Observation& o : observations) s.push_back(loop_closure_sigma_mm(model, o, noise));
  return s;
}

Eigen::MatrixXd jacobian_with_sigmas(const StageModel& model,
                                     const std::vector<Observation>& observations,
                                     const std::vector<std::array<double, 3>>& sigma_mm) {
  const std::array<double, kParams> p = model_parameters(model);
  const double* blocks[3] = {p.data(), p.data() + kParamsPerChain, p.data() + 2 * kParamsPerChain};
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3 * static_cast<Eigen::Index>(observations.size()), kParams);
  for (size_t n = 0; n < observations.size(); ++n) {
    std::unique_ptr<ceres::CostFunction> cost(detail::LoopClosureCost::create(observations[n], sigma_mm[n]));
    double r[3];
    double jac[3][3 * kParamsPerChain];  // per block, row-major 3 x kParamsPerChain
    double* jacs[3] = {jac[0], jac[1], jac[2]};
    cost->Evaluate(blocks, r, jacs);
    for (int i = 0; i < 3; ++i) {
      for (int b = 0; b < 3; ++b) {
        for (int j = 0; j < kParamsPerChain; ++j) {
          J(3 * static_cast<Eigen::Index>(n) + i, b * kParamsPerChain + j) = jac[b][i * kParamsPerChain + j];
        }
      }
    }
  }
  return J;
}

std::string describe(const Eigen::VectorXd& v) {
  std::vector<int> order(kParams);
  for (int k = 0; k < kParams; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(v(a)) > std::abs(v(b)); });
  std::string s;
  for (int n = 0; n < 4; ++n) {
    const int k = order[n];
    if (std::abs(v(k)) < 0.1) break;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%.2f %s", s.empty() ? "" : (v(k) < 0 ? " - " : " + "),
                  s.empty() ? v(k) : std::abs(v(k)), parameter_name(k).c_str());
    s += buf;
  }
  return s;
}

}  // namespace

std::string parameter_name(int k) {
  return "chains[" + std::to_string(k / kParamsPerChain) + "]." + kParamNames[k % kParamsPerChain];
}

bool is_length(int k) { return k % kParamsPerChain < kAlpha; }

std::array<double, kParams> model_parameters(const StageModel& model) {
  std::array<double, kParams> p{};
  for (int i = 0; i < 3; ++i) {
    const Chain& c = model.chains[i];
    double* q = p.data() + kParamsPerChain * i;
    q[kA] = c.a_mm;
    q[kB] = c.b_mm;
    q[kH] = c.h_mm;
    q[kD] = c.d_mm;
    q[kAlpha] = c.alpha_rad;
    q[kBeta] = c.beta_rad;
    q[kZero] = c.zero_offset_rad;
    q[kBacklash] = c.backlash_rad;
  }
  return p;
}

StageModel with_parameters(const StageModel& base, const std::array<double, kParams>& p) {
  StageModel m = base;
  for (int i = 0; i < 3; ++i) {
    Chain& c = m.chains[i];
    const double* q = p.data() + kParamsPerChain * i;
    c.a_mm = q[kA];
    c.b_mm = q[kB];
    c.h_mm = q[kH];
    c.d_mm = q[kD];
    c.alpha_rad = q[kAlpha];
    c.beta_rad = q[kBeta];
    c.zero_offset_rad = q[kZero];
    c.backlash_rad = q[kBacklash];
  }
  return m;
}

std::array<double, 3> loop_closure_residual_mm(const StageModel& model, const Observation& obs) {
  const std::array<double, kParams> p = model_parameters(model);
  std::array<double, 3> r{};
  for (int i = 0; i < 3; ++i) {
    r[i] = detail::chain_loop_residual(p.data() + kParamsPerChain * i, obs.pose_stage,
                                       obs.theta_joint_rad[i], obs.approach[i]);
  }
  return r;
}

std::array<double, 3> loop_closure_sigma_mm(const StageModel& model, const Observation& obs,
                                            const NoiseModel& noise) {
  std::array<double, 3> s{};
  for (int i = 0; i < 3; ++i) {
    const Chain& c = model.chains[i];
    const double th = obs.theta_joint_rad[i] + c.zero_offset_rad - 0.5 * obs.approach[i] * c.backlash_rad;
    const double bp = c.beta_rad + obs.pose_stage.phi_rad;
    const Eigen::Vector2d B(c.d_mm * std::cos(c.alpha_rad) + c.a_mm * std::cos(th),
                            c.d_mm * std::sin(c.alpha_rad) + c.a_mm * std::sin(th));
    const Eigen::Vector2d C(obs.pose_stage.x_mm + c.h_mm * std::cos(bp),
                            obs.pose_stage.y_mm + c.h_mm * std::sin(bp));
    const Eigen::Vector2d w = C - B;
    const double len = w.norm();
    const Eigen::Vector2d n = len > 0 ? Eigen::Vector2d(w / len) : Eigen::Vector2d(1, 0);
    // d r / d(x, y) = n; d r / d phi = n . dC/dphi; d r / d theta = -n . dB/dtheta.
    const double dphi = n.dot(c.h_mm * Eigen::Vector2d(-std::sin(bp), std::cos(bp)));
    const double dth = -n.dot(c.a_mm * Eigen::Vector2d(-std::sin(th), std::cos(th)));
    const double var = noise.sigma_xy_mm * noise.sigma_xy_mm +
                       std::pow(noise.sigma_phi_rad * dphi, 2) + std::pow(noise.sigma_theta_rad * dth, 2);
    s[i] = std::max(std::sqrt(var), 1e-12);
  }
  return s;
}

Eigen::MatrixXd identification_jacobian(const StageModel& model,
                                        const std::vector<Observation>& observations,
                                        const NoiseModel& noise) {
  return jacobian_with_sigmas(model, observations, sigmas(model, observations, noise));
}

Identifiability analyse_identifiability(const Eigen::MatrixXd& jacobian, double relative_threshold) {
  Identifiability id;
  // Columns with information, each scaled to unit norm; the others are not observed.
  std::vector<Eigen::Index> cols;
  for (Eigen::Index k = 0; k < jacobian.cols(); ++k) {
    if (jacobian.col(k).norm() > 0) {
      cols.push_back(k);
    } else {
      id.not_observed.push_back(static_cast<int>(k));
    }
  }
  const Eigen::Index n = static_cast<Eigen::Index>(cols.size());
  Eigen::MatrixXd Js(jacobian.rows(), n);
  for (Eigen::Index j = 0; j < n; ++j) Js.col(j) = jacobian.col(cols[static_cast<size_t>(j)]).normalized();
  // The full V gives all n right singular vectors even with fewer rows than columns; the
  // singular values missing then are zero.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Js, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  id.singular_values.assign(static_cast<size_t>(n), 0.0);
  for (Eigen::Index k = 0; k < sv.size(); ++k) id.singular_values[static_cast<size_t>(k)] = sv(k);
  const double smax = id.singular_values.empty() ? 0.0 : id.singular_values.front();
  const double smin = id.singular_values.empty() ? 0.0 : id.singular_values.back();
  id.condition = smin > 0 ? smax / smin : std::numeric_limits<double>::infinity();
  id.log_det = 0;
  for (double s : id.singular_values) {
    id.log_det += s > 0 ? 2.0 * std::log(s) : -std::numeric_limits<double>::infinity();
  }
  const Eigen::MatrixXd& V = svd.matrixV();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double rel = smax > 0 ? id.singular_values[static_cast<size_t>(k)] / smax : 0.0;
    if (rel >= relative_threshold) continue;
    Direction d;
    d.relative_singular_value = rel;
    Eigen::VectorXd v = Eigen::VectorXd::Zero(jacobian.cols());
    for (Eigen::Index j = 0; j < n; ++j) v(cols[static_cast<size_t>(j)]) = V(j, k);
    for (Eigen::Index j = 0; j < v.size() && j < kParams; ++j) d.components[static_cast<size_t>(j)] = v(j);
    d.description = describe(v);
    id.unidentifiable.push_back(d);
  }
  return id;
}

namespace {

// Why the input cannot be fitted ("" if it can): a start model validate_model() refuses, no
// observations, a number that is not finite, an approach direction other than -1, 0, +1.
std::string input_problem(const StageModel& start, const std::vector<Observation>& observations) {
  try {
    validate_model(start, "start model");
  } catch (const ModelError& e) {
    return e.what();
  }
  if (observations.empty()) return "no observations";
  for (size_t n = 0; n < observations.size(); ++n) {
    if (!finite(observations[n])) return "observation " + std::to_string(n) + " is not finite";
    for (int a : observations[n].approach) {
      if (a < -1 || a > 1) return "observation " + std::to_string(n) + ": an approach direction is not -1, 0 or +1";
    }
  }
  return "";
}

// The parameters held at the start, sorted: those most aligned with the unidentifiable
// directions (a column-pivoted QR of the null-space basis, transposed, picks as many parameters
// as there are directions, each the one the remaining directions move most, so the free ones
// span the identifiable space), and those not observed at all.
std::vector<int> held_parameters(const Identifiability& at_start) {
  std::vector<int> held;
  const size_t k_null = at_start.unidentifiable.size();
  if (k_null > 0) {
    // A drive's play is held before any geometric parameter it is confounded with (poses all
    // approached from one side make it one with the encoder zero): weighted up, it is picked first.
    Eigen::MatrixXd N(k_null, kParams);
    for (size_t r = 0; r < k_null; ++r) {
      for (int j = 0; j < kParams; ++j) {
        const double w = j % kParamsPerChain == kBacklash ? 4.0 : 1.0;
        N(static_cast<Eigen::Index>(r), j) = w * at_start.unidentifiable[r].components[j];
      }
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(N);
    for (size_t r = 0; r < k_null; ++r) held.push_back(qr.colsPermutation().indices()(static_cast<Eigen::Index>(r)));
    std::sort(held.begin(), held.end());
  }
  held.insert(held.end(), at_start.not_observed.begin(), at_start.not_observed.end());
  std::sort(held.begin(), held.end());
  return held;
}

// The least-squares problem over the loop-closure residuals, the held parameters fixed, and its
// solves at a sequence of loss scales.
class LoopClosureFit {
 public:
  LoopClosureFit(const std::array<double, kParams>& p0, const std::vector<Observation>& observations,
                 const std::vector<std::array<double, 3>>& sigma, const std::vector<int>& held,
                 const IdentificationOptions& options)
      : p(p0), loss_(std::make_unique<ceres::LossFunctionWrapper>(nullptr, ceres::TAKE_OWNERSHIP)),
        problem_(problem_options()), options_(options) {
    for (size_t n = 0; n < observations.size(); ++n) {
      problem_.AddResidualBlock(detail::LoopClosureCost::create(observations[n], sigma[n]), loss_.get(), p.data(),
                                p.data() + kParamsPerChain, p.data() + 2 * kParamsPerChain);
    }
    for (int i = 0; i < 3; ++i) {
      std::vector<int> held_here;
      for (int k : held) {
        if (k / kParamsPerChain == i) held_here.push_back(k % kParamsPerChain);
      }
      double* block = p.data() + kParamsPerChain * i;
      if (static_cast<int>(held_here.size()) == kParamsPerChain) {
        problem_.SetParameterBlockConstant(block);
      } else if (!held_here.empty()) {
        problem_.SetManifold(block, new ceres::SubsetManifold(kParamsPerChain, held_here));
      }
    }
    solver_.linear_solver_type = ceres::DENSE_QR;
    solver_.max_num_iterations = options.max_iterations_per_stage;
    solver_.function_tolerance = 1e-15;
    solver_.gradient_tolerance = 1e-15;
    solver_.parameter_tolerance = 1e-14;
    solver_.logging_type = ceres::SILENT;
    solver_.minimizer_progress_to_stdout = false;
    solver_.num_threads = 1;
  }

  // One solve with the loss at scale c (0: plain least squares); false if the solution is
  // unusable (message says why).
  bool solve_at(double c) {
    if (c == 0.0) {
      loss_->Reset(nullptr, ceres::TAKE_OWNERSHIP);
    } else if (options_.loss == RobustLoss::cauchy) {
      loss_->Reset(new ceres::CauchyLoss(c), ceres::TAKE_OWNERSHIP);
    } else {
      loss_->Reset(new ceres::HuberLoss(c), ceres::TAKE_OWNERSHIP);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(solver_, &problem_, &summary);
    iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable()) message = "solver: " + summary.message;
    return summary.IsSolutionUsable();
  }

  // The loss's weight of a pose whose standardised residual norm squared is s2.
  double weight(double s2) const {
    double rho[3];
    loss_->Evaluate(s2, rho);
    return rho[1];
  }

  // The free parameters' 1-sigma from the covariance (held ones are outside the manifold's
  // tangent space and come back with zero variance), scaled by `scale`; false when the
  // covariance could not be computed.
  bool sigmas_into(std::array<ParameterEstimate, kParams>& parameters, double scale) {
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::DENSE_SVD;
    copt.null_space_rank = -1;  // a direction the held parameters left nearly free gets no
                                // finite variance rather than failing the whole estimate
    ceres::Covariance covariance(copt);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (int i = 0; i < 3; ++i) {
      const double* b = p.data() + kParamsPerChain * i;
      if (!problem_.IsParameterBlockConstant(b)) blocks.emplace_back(b, b);
    }
    if (!covariance.Compute(blocks, &problem_)) return false;
    for (int i = 0; i < 3; ++i) {
      const double* b = p.data() + kParamsPerChain * i;
      if (problem_.IsParameterBlockConstant(b)) continue;
      double cov[kParamsPerChain * kParamsPerChain];
      if (!covariance.GetCovarianceBlock(b, b, cov)) return false;
      for (int j = 0; j < kParamsPerChain; ++j) {
        const int k = kParamsPerChain * i + j;
        if (parameters[k].held) continue;
        parameters[k].sigma = std::sqrt(std::max(0.0, cov[j * kParamsPerChain + j])) * scale;
      }
    }
    return true;
  }

  std::array<double, kParams> p;
  int iterations = 0;
  std::string message;

 private:
  static ceres::Problem::Options problem_options() {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }
  std::unique_ptr<ceres::LossFunctionWrapper> loss_;
  ceres::Problem problem_;
  ceres::Solver::Options solver_;
  const IdentificationOptions& options_;
};

// Stages of decreasing loss scale: plain least squares first (the start model may be a
// millimetre off, so every pose would look like an outlier to the final scale), then the robust
// loss from 1e4 sigma down to the final scale, a decade at a time.
bool solve_in_stages(LoopClosureFit& fit, const IdentificationOptions& options) {
  std::vector<double> scales = {0.0};
  if (options.loss != RobustLoss::none) {
    for (double c = 1e4; c > options.loss_scale_sigma; c /= 10.0) scales.push_back(c);
    scales.push_back(options.loss_scale_sigma);
  }
  for (double c : scales) {
    if (!fit.solve_at(c)) return false;
  }
  return true;
}

// If the noise model is optimistic (the residuals of the good poses are larger than their
// sigmas say), a loss at 5 sigma would down-weight good poses: the scale follows the residuals'
// robust spread (the median of a good pose's chi-square with 3 degrees of freedom is 2.366),
// never below the noise model's, re-solved until it settles (at most 3 times). Returns the final
// scale (0: no robust loss), or a negative number when a solve failed.
double settle_loss_scale(LoopClosureFit& fit, const StageModel& start, const std::vector<Observation>& observations,
                         const std::vector<std::array<double, 3>>& sigma, const IdentificationOptions& options) {
  double c_final = options.loss == RobustLoss::none ? 0.0 : options.loss_scale_sigma;
  for (int pass = 0; pass < 3 && c_final > 0; ++pass) {
    std::vector<double> s2(observations.size());
    const StageModel m = with_parameters(start, fit.p);
    for (size_t n = 0; n < observations.size(); ++n) {
      const auto r = loop_closure_residual_mm(m, observations[n]);
      s2[n] = 0;
      for (int i = 0; i < 3; ++i) s2[n] += std::pow(r[i] / sigma[n][i], 2);
    }
    std::nth_element(s2.begin(), s2.begin() + static_cast<std::ptrdiff_t>(s2.size() / 2), s2.end());
    const double spread = std::sqrt(s2[s2.size() / 2] / 2.366);
    const double c = options.loss_scale_sigma * std::max(1.0, spread);
    if (std::abs(c - c_final) <= 0.05 * c_final) break;
    c_final = c;
    if (!fit.solve_at(c)) return -1;
  }
  return c_final;
}

// Per pose at the fitted model: residuals, standardised norm, the loss's weight; and over the
// poses not down-weighted, the rms residual and the sigma scale (n_free parameters fitted).
void pose_residuals(IdentificationResult& res, const LoopClosureFit& fit, const StageModel& fitted,
                    const std::vector<Observation>& observations, const std::vector<std::array<double, 3>>& sigma,
                    double c_final, int n_free, const IdentificationOptions& options) {
  double sum_sq_mm = 0, sum_sq_std = 0;
  int inliers = 0;
  for (size_t n = 0; n < observations.size(); ++n) {
    PoseResidual pr;
    pr.residual_mm = loop_closure_residual_mm(fitted, observations[n]);
    double s2 = 0, m2 = 0;
    for (int i = 0; i < 3; ++i) {
      s2 += std::pow(pr.residual_mm[i] / sigma[n][i], 2);
      m2 += pr.residual_mm[i] * pr.residual_mm[i];
    }
    pr.norm_sigma = std::sqrt(s2);
    if (c_final > 0) pr.weight = fit.weight(s2);
    pr.down_weighted = pr.weight < options.down_weight_threshold;
    if (pr.down_weighted) {
      ++res.outliers;
    } else {
      ++inliers;
      sum_sq_mm += m2;
      sum_sq_std += s2;
    }
    res.poses.push_back(pr);
  }
  const int dof = 3 * inliers - n_free;
  res.residual_rms_mm = inliers > 0 ? std::sqrt(sum_sq_mm / (3.0 * inliers)) : 0.0;
  res.sigma_scale = dof > 0 ? std::sqrt(sum_sq_std / dof) : std::numeric_limits<double>::quiet_NaN();
}

// The identified model from the fitted parameters: no negative play (an estimate below zero,
// within its sigma of it unless the data are bad, means none measurable), its name and
// description. Returns what was clamped, in words.
std::string name_model(IdentificationResult& res, const StageModel& start, const StageModel& fitted,
                       size_t observations, const IdentificationOptions& options) {
  res.model = fitted;
  std::string clamped;
  for (int i = 0; i < 3; ++i) {
    Chain& c = res.model.chains[i];
    if (c.backlash_rad >= 0) continue;
    char b[160];
    std::snprintf(b, sizeof b, " Chain %d's play came out %.2f +- %.2f urad: none in the model.", i + 1,
                  c.backlash_rad * 1e6, res.parameters[kParamsPerChain * i + kBacklash].sigma * 1e6);
    clamped += b;
    c.backlash_rad = 0;
  }
  res.model.name = options.name.empty() ? start.name + "-identified" : options.name;
  char desc[256];
  std::snprintf(desc, sizeof desc,
                "Identified from %zu poses (%d down-weighted), rms loop residual %.3f um, "
                "%zu parameters held at '%s'.",
                observations, res.outliers, res.residual_rms_mm * 1e3, res.held.size(), start.name.c_str());
  res.model.description = desc;
  return clamped;
}

}  // namespace

IdentificationResult identify_kinematics(const StageModel& start,
                                         const std::vector<Observation>& observations,
                                         const IdentificationOptions& options) {
  IdentificationResult res;
  res.model = start;
  const std::array<double, kParams> p0 = model_parameters(start);
  for (int k = 0; k < kParams; ++k) res.parameters[k].start = res.parameters[k].value = p0[k];
  res.message = input_problem(start, observations);
  if (!res.message.empty()) return res;

  // The weights are the start model's: constant over the fit, so the cost never moves because
  // the sigmas did.
  const std::vector<std::array<double, 3>> sigma = sigmas(start, observations, options.noise);
  res.at_start = analyse_identifiability(jacobian_with_sigmas(start, observations, sigma),
                                         options.unidentifiable_threshold);
  res.held = held_parameters(res.at_start);
  for (int k : res.held) res.parameters[k].held = true;
  const int n_free = kParams - static_cast<int>(res.held.size());

  LoopClosureFit fit(p0, observations, sigma, res.held, options);
  const bool solved = solve_in_stages(fit, options);
  const double c_final = solved ? settle_loss_scale(fit, start, observations, sigma, options) : -1;
  res.iterations = fit.iterations;
  if (c_final < 0) {
    res.message = fit.message;
    return res;
  }
  res.loss_scale_sigma = c_final;

  const StageModel fitted = with_parameters(start, fit.p);
  pose_residuals(res, fit, fitted, observations, sigma, c_final, n_free, options);
  const bool have_covariance = fit.sigmas_into(res.parameters, std::isfinite(res.sigma_scale) ? res.sigma_scale : 1.0);
  for (int k = 0; k < kParams; ++k) res.parameters[k].value = fit.p[k];
  res.at_solution = analyse_identifiability(jacobian_with_sigmas(fitted, observations, sigma),
                                            options.unidentifiable_threshold);
  const std::string clamped = name_model(res, start, fitted, observations.size(), options);
  for (double v : fit.p) {
    if (!std::isfinite(v)) {
      res.message = "solution is not finite";
      res.model = start;
      return res;
    }
  }
  try {
    validate_model(res.model, "identified model");
  } catch (const ModelError& e) {
    res.message = e.what();
    res.model = start;
    return res;
  }
  res.ok = true;
  res.message = std::string(res.model.description) + clamped + (have_covariance ? "" : " No covariance.");
  return res;
}

}  // namespace rrr::calibration

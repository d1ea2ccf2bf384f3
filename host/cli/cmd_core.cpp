// rrr fuzzy, and the fixed-point IK behind rrr ik --fixed: thin shells over target/'s core.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "rrr/core/fuzzy.hpp"
#include "rrr/core/intake.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/convert/convert.hpp"

namespace rrr::cli {
namespace {

// The fuzzy domain of Tables 1 and 2 (Step 2, Fig. 9): the inputs here are in domain units.
constexpr double kDomainMin = -4.0, kDomainMax = 4.0;

double infer(const core::RuleTable& t, double e, double ec) {
  const auto qe = convert::q16_from(e), qec = convert::q16_from(ec);
  if (!qe || !qec) throw UsageError("e and ec must be numbers");
  return core::fuzzy_infer_q16(t, qe->raw(), qec->raw()) / 65536.0;
}

// Why a row e,ec cannot be answered, or empty. An input outside the domain is refused rather
// than clamped: the controller's scaling (eqs. (14), (15)) clamps a measured error, but a row
// given in domain units past [-4, 4] names no point of the tables.
std::string row_problem(const std::vector<std::string>& f, double& e, double& ec) {
  if (f.size() != 2) return "expected two numbers e,ec, got " + std::to_string(f.size()) + " fields";
  const char* names[2] = {"e", "ec"};
  double* v[2] = {&e, &ec};
  for (int i = 0; i < 2; ++i) {
    if (!parse_double(f[i], *v[i])) return std::string(names[i]) + " is not a finite number: '" + f[i] + "'";
    if (*v[i] < kDomainMin || *v[i] > kDomainMax) {
      return std::string(names[i]) + " = " + f[i] + " is outside the fuzzy domain [" + fmt(kDomainMin) + ", " +
             fmt(kDomainMax) + "]";
    }
  }
  return {};
}

struct FuzzyOpts {
  std::string table = "kp";
  std::string in;
  std::string out;
  int grid = 161;
};

void run_fuzzy(const FuzzyOpts& o) {
  if (o.table != "kp" && o.table != "ki") throw UsageError("--table must be kp or ki");
  const core::RuleTable& t = o.table == "kp" ? core::kRulesKp : core::kRulesKi;
  std::ostringstream csv;
  csv << "e,ec,value\n";
  if (!o.out.empty() && o.in.empty()) {
    if (o.grid < 2 || o.grid > 2001) throw UsageError("--grid must be in [2, 2001]");
    for (int i = 0; i < o.grid; ++i) {
      for (int k = 0; k < o.grid; ++k) {
        const double e = -4.0 + 8.0 * i / (o.grid - 1), ec = -4.0 + 8.0 * k / (o.grid - 1);
        csv << fmt(e) << ',' << fmt(ec) << ',' << fmt(infer(t, e, ec)) << '\n';
      }
    }
  } else {
    Input input(o.in);
    std::string line;
    int n = 0, refused = 0;
    bool first = true;
    while (std::getline(input.stream(), line)) {
      ++n;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      if (first && looks_like_header(line)) {
        first = false;
        continue;
      }
      first = false;
      double e = 0, ec = 0;
      const std::string why = row_problem(split_csv(line), e, ec);
      if (!why.empty()) {
        std::cerr << "fuzzy: error: line " << n << ": " << why << "\n";
        ++refused;
        continue;
      }
      csv << fmt(e) << ',' << fmt(ec) << ',' << fmt(infer(t, e, ec)) << '\n';
    }
    if (refused > 0) {
      // The rows answered still go out on stdout; a surface from part of the rows is not drawn.
      if (o.out.empty()) std::cout << csv.str();
      throw UsageError(std::to_string(refused) + " input row" + (refused == 1 ? "" : "s") + " refused");
    }
  }
  if (o.out.empty()) {
    std::cout << csv.str();
    return;
  }
  std::string base = o.out;
  if (base.size() > 4 && base.substr(base.size() - 4) == ".png") base.resize(base.size() - 4);
  const std::string csv_path = base + ".csv";
  write_file_atomic(csv_path, csv.str());
  run_plot_script("plot_fuzzy_surface.py",
                  {"--csv", csv_path, "--out", o.out, "--table", o.table});
  std::cerr << "fuzzy: wrote " << o.out << " and " << csv_path << "\n";
}

}  // namespace

IkResult fixed_point_ik(const StageModel& model, const Pose& pose) {
  IkResult r;
  core::PreparedModel pm;
  const core::ModelStatus ms = core::prepare_model(convert::to_fixed(model), pm);
  if (ms != core::ModelStatus::ok) {
    throw UsageError(std::string("model '") + model.name + "' rejected by the core: " +
                     core::to_string(ms));
  }
  if (!std::isfinite(pose.x_mm) || !std::isfinite(pose.y_mm) || !std::isfinite(pose.phi_rad)) {
    return r;  // unreachable, as the reference says
  }
  const core::IkFx fx = core::inverse_kinematics(pm, convert::to_fixed(pose));
  if (fx.status != core::IkStatus::ok) {
    r.status = IkStatus::unreachable;
    r.chain = fx.chain;
    return r;
  }
  for (unsigned i = 0; i < 3; ++i) {
    r.theta_rad[i] = convert::rad_from_bam(fx.theta[i]);
    // (-pi, pi] like the reference: the bam view is [-pi, pi).
    if (r.theta_rad[i] <= -convert::kPi) r.theta_rad[i] += 2.0 * convert::kPi;
  }
  // Conditioning as the controller computes it, against the controller's own bound: --fixed
  // says "singular" exactly where a move request would be refused for its condition number.
  const core::PoseFx target = convert::to_fixed(pose);
  const int32_t cond = core::condition_milli(pm, target, fx);
  r.condition = cond == INT32_MAX ? std::numeric_limits<double>::infinity() : cond * 1e-3;
  r.status = cond > core::IntakeLimits{}.max_condition_milli ? IkStatus::singular : IkStatus::ok;
  return r;
}

void register_core_commands(CLI::App& app) {
  auto fz = std::make_shared<FuzzyOpts>();
  auto* c = app.add_subcommand(
      "fuzzy",
      "The controller core's fuzzy gain tables (Tables 1, 2): e,ec rows (domain units, [-4, 4]) in, "
      "e,ec,value out; a bad or out-of-domain row is refused (a line on stderr, exit 2); --out draws the "
      "control surface (Figs. 10, 11)");
  c->add_option("--table", fz->table, "kp (dKp, Table 1) or ki (dKi, Table 2)")
      ->capture_default_str();
  c->add_option("--in", fz->in, "Input CSV (default: stdin; with --out and no --in, a grid)");
  c->add_option("--out", fz->out, "Surface picture to write (PNG); the CSV goes beside it");
  c->add_option("--grid", fz->grid, "Points per side of the --out grid")->capture_default_str();
  c->callback([fz] { run_fuzzy(*fz); });
}

}  // namespace rrr::cli

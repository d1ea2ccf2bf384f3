// rrr ik | fk | workspace | points: thin shells over common/'s reference kinematics.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "cli_common.hpp"
#include "commands.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/workspace.hpp"

namespace rrr::cli {
namespace {

std::string ik_status_text(const IkResult& r) {
  switch (r.status) {
    case IkStatus::ok: return "ok";
    case IkStatus::unreachable: return "unreachable: chain " + std::to_string(r.chain);
    case IkStatus::singular: {
      std::string c = std::isinf(r.condition) ? std::string("inf") : fmt(r.condition);
      return "singular: condition " + c + " > " + fmt(kSingularConditionBound);
    }
  }
  return "error";
}

// Reads CSV rows of three numbers; calls `row(values)` for good rows and `bad(fields, why)` for
// the others. Skips blank lines and a first-line header.
template <class Good, class Bad>
void for_each_row(std::istream& in, Good row, Bad bad) {
  std::string line;
  int n = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (first && looks_like_header(line)) {
      first = false;
      continue;
    }
    first = false;
    auto f = split_csv(line);
    double v[3];
    if (f.size() != 3) {
      bad(f, "error: line " + std::to_string(n) + ": expected 3 fields, got " +
                 std::to_string(f.size()));
      continue;
    }
    bool good = true;
    for (int i = 0; i < 3 && good; ++i) {
      if (!parse_double(f[i], v[i])) {
        bad(f, "error: line " + std::to_string(n) + ": field " + std::to_string(i + 1) +
                   " is not a finite number: '" + f[i] + "'");
        good = false;
      }
    }
    if (good) row(v);
  }
}

std::string echo_fields(const std::vector<std::string>& f) {
  std::string s;
  for (int i = 0; i < 3; ++i) {
    if (i) s += ",";
    if (i < static_cast<int>(f.size())) s += csv_field(f[i]);
  }
  return s;
}

struct IkOpts {
  std::string model = "theoretical";
  std::string in;
  bool fixed = false;
};

void run_ik(const IkOpts& o) {
  const StageModel model = load_model(o.model);
  Input input(o.in);
  std::cout << "x_mm,y_mm,phi_rad,theta1_rad,theta2_rad,theta3_rad,status\n";
  for_each_row(
      input.stream(),
      [&](const double* v) {
        const Pose pose{v[0], v[1], v[2]};
        const IkResult r = o.fixed ? fixed_point_ik(model, pose) : inverse_kinematics(model, pose);
        std::cout << fmt(v[0]) << ',' << fmt(v[1]) << ',' << fmt(v[2]) << ',';
        if (r.status == IkStatus::unreachable) {
          std::cout << ",,,";
        } else {
          std::cout << fmt(r.theta_rad[0]) << ',' << fmt(r.theta_rad[1]) << ','
                    << fmt(r.theta_rad[2]) << ',';
        }
        std::cout << csv_field(ik_status_text(r)) << '\n';
      },
      [&](const std::vector<std::string>& f, const std::string& why) {
        std::cout << echo_fields(f) << ",,,," << csv_field(why) << '\n';
      });
}

struct FkOpts {
  std::string model = "theoretical";
  std::string in;
  std::string seed = "0,0,0";
};

void run_fk(const FkOpts& o) {
  const StageModel model = load_model(o.model);
  const auto s = parse_triplet(o.seed, "--seed");
  const Pose seed{s[0], s[1], s[2]};
  Input input(o.in);
  std::cout << "theta1_rad,theta2_rad,theta3_rad,x_mm,y_mm,phi_rad,status\n";
  for_each_row(
      input.stream(),
      [&](const double* v) {
        const Joints th{v[0], v[1], v[2]};
        const FkResult r = forward_kinematics(model, th, seed);
        std::cout << fmt(v[0]) << ',' << fmt(v[1]) << ',' << fmt(v[2]) << ',';
        if (!r.converged) {
          std::cout << ",,," << csv_field("no solution: Newton did not converge from seed (" +
                                          o.seed + "); residual " + fmt(r.residual_mm) + " mm")
                    << '\n';
          return;
        }
        const double k = condition_number(model, r.pose, th);
        std::cout << fmt(r.pose.x_mm) << ',' << fmt(r.pose.y_mm) << ',' << fmt(r.pose.phi_rad)
                  << ','
                  << (k > kSingularConditionBound
                          ? csv_field("singular: condition " + (std::isinf(k) ? "inf" : fmt(k)))
                          : std::string("ok"))
                  << '\n';
      },
      [&](const std::vector<std::string>& f, const std::string& why) {
        std::cout << echo_fields(f) << ",,,," << csv_field(why) << '\n';
      });
}

struct WorkspaceOpts {
  std::string model = "theoretical";
  double phi_rad = 0;
  std::string out;
  double extent_mm = 300;
  double step_mm = 2;
};

void run_workspace(const WorkspaceOpts& o) {
  if (!o.out.empty()) check_output_file("--out", o.out);
  const StageModel model = load_model(o.model);
  if (!(o.step_mm > 0) || !(o.extent_mm > 0) || o.extent_mm / o.step_mm > 2000) {
    throw UsageError("--extent and --step must be positive, at most 2000 steps per half side");
  }
  std::cerr << "workspace: mapping " << model.name << " at phi = " << o.phi_rad << " rad...\n";
  const WorkspaceMap m = map_workspace(model, o.phi_rad, o.extent_mm, o.step_mm);
  const double r_in = inscribed_radius(model, o.phi_rad);
  const ConditioningStats sq = square_conditioning(model, o.phi_rad, kTestSquareSideMm, 1.0);
  int reachable = 0, singular = 0;
  for (IkStatus s : m.status) {
    reachable += s != IkStatus::unreachable;
    singular += s == IkStatus::singular;
  }
  const double cell = o.step_mm * o.step_mm;

  std::ostringstream grid;
  grid << "x_mm,y_mm,status,condition\n";
  for (int iy = 0; iy < m.ny; ++iy) {
    for (int ix = 0; ix < m.nx; ++ix) {
      const std::size_t k = static_cast<std::size_t>(iy) * m.nx + ix;
      const Pose p = m.cell(ix, iy);
      grid << fmt(p.x_mm) << ',' << fmt(p.y_mm) << ',' << to_string(m.status[k]) << ','
           << (std::isinf(m.condition[k]) ? std::string("inf") : fmt(m.condition[k])) << '\n';
    }
  }

  std::cout << "model," << model.name << "\n"
            << "phi_rad," << fmt(o.phi_rad) << "\n"
            << "reachable_area_mm2," << fmt(reachable * cell) << "\n"
            << "singular_area_mm2," << fmt(singular * cell) << "\n"
            << "inscribed_radius_mm," << fmt(r_in) << "\n"
            << "square_side_mm," << fmt(kTestSquareSideMm) << "\n"
            << "square_points," << sq.points << "\n"
            << "square_unreachable," << sq.unreachable << "\n"
            << "square_singular," << sq.singular << "\n"
            << "square_condition_min," << fmt(sq.min_condition) << "\n"
            << "square_condition_mean," << fmt(sq.mean_condition) << "\n"
            << "square_condition_max," << fmt(sq.max_condition) << "\n"
            << "square_condition_max_at_mm," << csv_field(fmt(sq.worst.x_mm) + " " + fmt(sq.worst.y_mm)) << "\n";

  if (!o.out.empty()) {
    std::string base = o.out;
    if (base.size() > 4 && base.substr(base.size() - 4) == ".png") base.resize(base.size() - 4);
    const std::string csv = base + ".csv";
    write_file_atomic(csv, grid.str());
    run_plot_script("plot_workspace.py",
                    {"--grid", csv, "--out", o.out, "--model", model.name, "--phi-rad",
                     fmt(o.phi_rad), "--inscribed-mm", fmt(r_in), "--square-mm",
                     fmt(kTestSquareSideMm), "--singular-bound", fmt(kSingularConditionBound)});
    std::cerr << "workspace: wrote " << o.out << " and " << csv << "\n";
  }
}

void run_points(const std::string& set) {
  std::vector<TestPoint> pts;
  try {
    pts = point_set(set);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  std::cout << "point,x_mm,y_mm,phi_rad\n";
  for (const auto& p : pts) {
    std::cout << p.number << ',' << fmt(p.pose.x_mm) << ',' << fmt(p.pose.y_mm) << ','
              << fmt(p.pose.phi_rad) << '\n';
  }
}

}  // namespace

void register_kinematics_commands(CLI::App& app) {
  auto ik = std::make_shared<IkOpts>();
  auto* c_ik = app.add_subcommand(
      "ik", "Inverse kinematics: x_mm,y_mm,phi_rad rows in, joint angles and status out (CSV)");
  c_ik->add_option("--model", ik->model, "Control model: a shipped name or a YAML file")
      ->capture_default_str();
  c_ik->add_option("--in", ik->in, "Input CSV (default: stdin)");
  c_ik->add_flag("--fixed", ik->fixed, "Use the controller core's fixed-point IK");
  c_ik->callback([ik] { run_ik(*ik); });

  auto fk = std::make_shared<FkOpts>();
  auto* c_fk = app.add_subcommand(
      "fk", "Forward kinematics: theta1_rad,theta2_rad,theta3_rad rows in, pose and status out");
  c_fk->add_option("--model", fk->model, "Control model: a shipped name or a YAML file")
      ->capture_default_str();
  c_fk->add_option("--in", fk->in, "Input CSV (default: stdin)");
  c_fk->add_option("--seed", fk->seed, "x_mm,y_mm,phi_rad near the wanted assembly mode")
      ->capture_default_str();
  c_fk->callback([fk] { run_fk(*fk); });

  auto ws = std::make_shared<WorkspaceOpts>();
  auto* c_ws = app.add_subcommand(
      "workspace", "Reachable region at one orientation, its conditioning and inscribed circle");
  c_ws->add_option("--model", ws->model, "Control model: a shipped name or a YAML file")
      ->capture_default_str();
  c_ws->add_option("--phi", ws->phi_rad, "Platform orientation, rad")->capture_default_str();
  c_ws->add_option("--out", ws->out, "Picture to write (PNG); the grid goes beside it as .csv");
  c_ws->add_option("--extent", ws->extent_mm, "Half side of the mapped square, mm")
      ->capture_default_str();
  c_ws->add_option("--step", ws->step_mm, "Grid pitch, mm")->capture_default_str();
  c_ws->callback([ws] { run_workspace(*ws); });

  auto set = std::make_shared<std::string>("paper");
  auto* c_pts = app.add_subcommand("points", "List a named point set (CSV)");
  c_pts->add_option("--points", *set, "Point set name")->capture_default_str();
  c_pts->callback([set] { run_points(*set); });
}

}  // namespace rrr::cli

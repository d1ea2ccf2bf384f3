#include "rrr/workspace.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace rrr {

WorkspaceMap map_workspace(const StageModel& model, double phi_rad, double half_extent_mm,
                           double step_mm) {
  if (!(step_mm > 0) || !(half_extent_mm > 0)) {
    throw std::invalid_argument("map_workspace: extent and step must be positive");
  }
  WorkspaceMap m;
  m.phi_rad = phi_rad;
  m.step_mm = step_mm;
  m.nx = m.ny = 2 * static_cast<int>(std::floor(half_extent_mm / step_mm)) + 1;
  m.x0_mm = m.y0_mm = -step_mm * (m.nx / 2);
  m.status.resize(static_cast<std::size_t>(m.nx) * m.ny);
  m.condition.resize(m.status.size());
  for (int iy = 0; iy < m.ny; ++iy) {
    for (int ix = 0; ix < m.nx; ++ix) {
      const IkResult r = inverse_kinematics(model, m.cell(ix, iy));
      const std::size_t k = static_cast<std::size_t>(iy) * m.nx + ix;
      m.status[k] = r.status;
      m.condition[k] = r.condition;
    }
  }
  return m;
}

double inscribed_radius(const StageModel& model, double phi_rad, double cx_mm, double cy_mm,
                        int directions, double tolerance_mm) {
  auto reachable = [&](double x, double y) {
    return inverse_kinematics(model, Pose{x, y, phi_rad}).status != IkStatus::unreachable;
  };
  if (!reachable(cx_mm, cy_mm)) return 0.0;
  double reach_max = 0;
  for (const Chain& c : model.chains) reach_max = std::max(reach_max, c.a_mm + c.b_mm + c.d_mm);
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < directions; ++k) {
    const double t = 2.0 * 3.14159265358979323846 * k / directions;
    const double dx = std::cos(t), dy = std::sin(t);
    // March outwards at 1 mm to the first unreachable sample (the region need not be convex
    // along a ray: the small holes at |a - b| from each A_i), then bisect that interval.
    // Only the part of the ray inside the current best radius matters.
    const double limit = std::min(best, 2.0 * reach_max);
    double lo = 0, hi = 0;
    bool found = false;
    for (double s = 1.0; !found; s += 1.0) {
      const double at = std::min(s, limit);
      if (!reachable(cx_mm + at * dx, cy_mm + at * dy)) {
        hi = at;
        found = true;
      } else {
        lo = at;
      }
      if (at >= limit) break;
    }
    if (!found) continue;  // this ray stays reachable out to the current best
    while (hi - lo > tolerance_mm) {
      const double mid = 0.5 * (lo + hi);
      (reachable(cx_mm + mid * dx, cy_mm + mid * dy) ? lo : hi) = mid;
    }
    best = std::min(best, lo);
  }
  return std::isfinite(best) ? best : 0.0;
}

ConditioningStats square_conditioning(const StageModel& model, double phi_rad, double side_mm,
                                      double step_mm) {
  ConditioningStats s;
  const int n = static_cast<int>(std::floor(side_mm / step_mm + 1e-9)) + 1;
  const double x0 = -0.5 * side_mm;
  double sum = 0;
  s.min_condition = std::numeric_limits<double>::infinity();
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) {
      const Pose p{x0 + ix * step_mm, x0 + iy * step_mm, phi_rad};
      const IkResult r = inverse_kinematics(model, p);
      ++s.points;
      if (r.status == IkStatus::unreachable) {
        ++s.unreachable;
        continue;
      }
      (r.status == IkStatus::ok ? s.ok : s.singular) += 1;
      sum += r.condition;
      s.min_condition = std::min(s.min_condition, r.condition);
      if (r.condition > s.max_condition) {
        s.max_condition = r.condition;
        s.worst = p;
      }
    }
  }
  const int reachable = s.ok + s.singular;
  if (reachable == 0) s.min_condition = 0;
  s.mean_condition = reachable > 0 ? sum / reachable : 0;
  return s;
}

std::vector<TestPoint> paper_test_points() {
  std::vector<TestPoint> pts;
  int number = 1;
  for (int row = 0; row < 5; ++row) {
    for (int col = 0; col < 5; ++col) {
      const double x = -60.0 + 30.0 * col, y = 60.0 - 30.0 * row;
      if (x == 0.0 && y == 0.0) continue;
      pts.push_back({number++, Pose{x, y, 0.0}});
    }
  }
  return pts;
}

std::vector<TestPoint> point_set(const std::string& name) {
  if (name == "paper") return paper_test_points();
  throw std::invalid_argument("unknown point set '" + name + "' (known: paper)");
}

}  // namespace rrr

// The stage's workspace at a fixed orientation: where every chain reaches, how well conditioned
// it is, the inscribed circle about home, and the paper's test points.
#pragma once

#include <string>
#include <vector>

#include "rrr/kinematics.hpp"

namespace rrr {

struct WorkspaceMap {
  double phi_rad = 0;
  double x0_mm = 0, y0_mm = 0, step_mm = 1;  // centre of cell (0, 0) and pitch
  int nx = 0, ny = 0;
  std::vector<IkStatus> status;               // row-major, index iy * nx + ix
  std::vector<double> condition;              // 0 where unreachable, +inf where singular
  Pose cell(int ix, int iy) const { return {x0_mm + ix * step_mm, y0_mm + iy * step_mm, phi_rad}; }
};

// IK over a square grid [-half_extent, half_extent]^2 about home.
WorkspaceMap map_workspace(const StageModel& model, double phi_rad, double half_extent_mm,
                           double step_mm);

// Radius of the largest circle about (cx, cy) that is wholly reachable at phi: bisection on
// `directions` rays, each to `tolerance_mm`. For the theoretical stage at phi = 0 this is
// a + b + h - d = 199 mm.
double inscribed_radius(const StageModel& model, double phi_rad, double cx_mm = 0,
                        double cy_mm = 0, int directions = 3600, double tolerance_mm = 1e-6);

struct ConditioningStats {
  int points = 0;
  int ok = 0, singular = 0, unreachable = 0;
  double min_condition = 0, max_condition = 0, mean_condition = 0;  // over reachable points
  Pose worst{};                                                     // where max_condition is
};

// Conditioning over the square of side `side_mm` about home, sampled at `step_mm`.
ConditioningStats square_conditioning(const StageModel& model, double phi_rad,
                                      double side_mm = 150.0, double step_mm = 5.0);

// The side of the paper's test square (section 4.1).
inline constexpr double kTestSquareSideMm = 150.0;

struct TestPoint {
  int number;  // 1..24
  Pose pose;
};

// The paper's 24 test points: the 5 x 5 grid at 30 mm pitch over the test square, home left
// out, phi = 0. Numbered row by row from the top (y = +60), left to right; (30, 60) is point 4
// and (60, -60) is point 24.
std::vector<TestPoint> paper_test_points();

// A point set by name ("paper" is the only one so far). Throws std::invalid_argument.
std::vector<TestPoint> point_set(const std::string& name);

}  // namespace rrr

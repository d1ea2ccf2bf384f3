// Workspace: the inscribed circle of the paper, the map, and the 24 test points.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "rrr/workspace.hpp"

namespace rrr {
namespace {

TEST(Workspace, InscribedCircleOfTheTheoreticalStageIs199mm) {
  const StageModel m = load_model("theoretical");
  const Chain& c = m.chains[0];
  const double paper = c.a_mm + c.b_mm + c.h_mm - c.d_mm;  // 199 mm (section 4.1)
  ASSERT_DOUBLE_EQ(paper, 199.0);
  EXPECT_NEAR(inscribed_radius(m, 0.0), paper, 0.1);
}

TEST(Workspace, InscribedCircleShrinksWithRotation) {
  const StageModel m = load_model("theoretical");
  EXPECT_LT(inscribed_radius(m, 0.1745, 0, 0, 720), inscribed_radius(m, 0.0, 0, 0, 720));
}

TEST(Workspace, MapMarksReachableSingularAndUnreachable) {
  const StageModel m = load_model("theoretical");
  const WorkspaceMap w = map_workspace(m, 0.0, 300.0, 10.0);
  ASSERT_EQ(w.nx, 61);
  ASSERT_EQ(w.status.size(), 61u * 61u);
  int ok = 0, unreach = 0;
  for (int iy = 0; iy < w.ny; ++iy) {
    for (int ix = 0; ix < w.nx; ++ix) {
      const Pose p = w.cell(ix, iy);
      const IkStatus s = w.status[iy * w.nx + ix];
      if (std::hypot(p.x_mm, p.y_mm) < 190.0) {
        EXPECT_NE(s, IkStatus::unreachable) << p.x_mm << " " << p.y_mm;
      }
      ok += s == IkStatus::ok;
      unreach += s == IkStatus::unreachable;
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(unreach, 0);  // the corners of a 600 mm square are outside
  EXPECT_EQ(w.status[0], IkStatus::unreachable);
}

TEST(Workspace, PaperTestPointsAreTheGridWithoutHome) {
  const auto pts = paper_test_points();
  ASSERT_EQ(pts.size(), 24u);
  std::set<std::pair<int, int>> seen;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(pts[i].number, static_cast<int>(i) + 1);
    const int x = static_cast<int>(pts[i].pose.x_mm), y = static_cast<int>(pts[i].pose.y_mm);
    EXPECT_EQ(x % 30, 0);
    EXPECT_EQ(y % 30, 0);
    EXPECT_LE(std::abs(x), 60);
    EXPECT_LE(std::abs(y), 60);
    EXPECT_FALSE(x == 0 && y == 0);
    EXPECT_EQ(pts[i].pose.phi_rad, 0.0);
    seen.insert({x, y});
  }
  EXPECT_EQ(seen.size(), 24u);
  EXPECT_EQ(pts[3].pose.x_mm, 30.0);   // point 4: (30, 60), the paper's Figs. 19-20
  EXPECT_EQ(pts[3].pose.y_mm, 60.0);
  EXPECT_EQ(pts[23].pose.x_mm, 60.0);  // point 24: (60, -60)
  EXPECT_EQ(pts[23].pose.y_mm, -60.0);
  EXPECT_EQ(point_set("paper").size(), 24u);
  EXPECT_THROW(point_set("nope"), std::invalid_argument);
}

}  // namespace
}  // namespace rrr

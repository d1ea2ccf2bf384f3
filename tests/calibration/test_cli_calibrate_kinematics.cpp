// rrr calibrate kinematics --sim: the simulated stage identifies its geometry and the model it
// writes makes the first move to every paper point land within 10 um of the simulator's truth.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "calibration_test_support.hpp"
#include "cli_runner.hpp"
#include "rrr/sim/stage_plant.hpp"
#include "rrr/sim/truth_options.hpp"

namespace rrr::calibration {
namespace {

using rrr::test::run_rrr;

TEST(CliCalibrateKinematics, SimulatedStageFromModifiedModelHitsThePaperPoints) {
  const std::string out = (std::filesystem::temp_directory_path() /
                           ("rrr_ident_" + std::to_string(::getpid()) + ".yaml")).string();
  const std::string res = out + ".residuals.csv";
  const auto r = run_rrr({"calibrate", "kinematics", "--start-model", "modified-1", "--out", out, "--sim",
                          "--residuals", res});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  // The residuals file: one row per pose, the loop residuals at the start model (mm-sized: the
  // modified model is wrong by millimetres) and identified (at the noise, but where the robust
  // loss down-weighted a pose).
  {
    std::ifstream f(res);
    ASSERT_TRUE(f.good()) << res;
    std::string line;
    std::getline(f, line);
    EXPECT_EQ(line.rfind("pose,target_x_mm,", 0), 0u) << line;
    std::vector<double> start_worst;
    int rows = 0, good = 0;
    while (std::getline(f, line)) {
      std::vector<double> v;
      std::stringstream ss(line);
      for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
      ASSERT_EQ(v.size(), 16u) << line;
      ++rows;
      EXPECT_EQ(v[0], rows);
      start_worst.push_back(std::max({std::abs(v[7]), std::abs(v[8]), std::abs(v[9])}));
      if (v[15] == 0) {
        ++good;
        EXPECT_LT(std::max({std::abs(v[10]), std::abs(v[11]), std::abs(v[12])}), 10.0) << line;
      }
    }
    // 30 poses and no second round: every correction ends each drive on the side of its first
    // movement (the unidirectional final approach), and the first movements to the designed
    // poses turn the drives both ways, so the play is identified from these poses alone.
    // (Before that approach, the correction turned drives 2 and 3 the same way at every pose and
    // 12 poses had to be visited again.)
    EXPECT_EQ(rows, 30);
    EXPECT_GE(good, 27);
    std::sort(start_worst.begin(), start_worst.end());
    EXPECT_GT(start_worst[start_worst.size() / 2], 500.0);
  }
  std::filesystem::remove(res);
  int progress = 0, again = 0;
  bool second_round = false;
  for (const std::string& line : rrr::test::lines(r.out)) {
    progress += line.rfind("pose ", 0) == 0 && line.find("/30: target") != std::string::npos &&
                line.find("from 10 frames") != std::string::npos && line.find(", approached ") != std::string::npos;
    again += line.rfind("pose ", 0) == 0 && line.find("/42: target") != std::string::npos;
    second_round |= line.rfind("the play of drive ", 0) == 0 && line.find(" is not identified") != std::string::npos &&
                    line.find("12 poses again") != std::string::npos;
  }
  EXPECT_EQ(progress, 30) << r.out;
  EXPECT_EQ(again, 0) << r.out;
  EXPECT_FALSE(second_round) << r.out;
  // The play identified, against the simulator's (4 urad per drive by default).
  for (const std::string& line : rrr::test::lines(r.out)) {
    if (line.find("].backlash_mrad") == std::string::npos) continue;
    EXPECT_EQ(line.find("held"), std::string::npos) << line;
  }
  const StageModel fitted = load_model(out);
  std::filesystem::remove(out);
  // The simulator's geometry with the default flaws (at time 0, rigid).
  const sim::PlantParams plant = sim::plant_params(sim::StageTruthOptions{});
  const StageModel truth = sim::true_geometry(load_model(plant.nominal_model), plant.flaws);
  const auto before = testing::first_move(load_model("modified-1"), truth);
  const auto after = testing::first_move(fitted, truth);
  std::printf("first move with modified-1: max %.1f um; with the identified model: max %.2f um, median %.2f um\n",
              before.max_um, after.max_um, after.median_um);
  EXPECT_GT(before.max_um, 1000.0);
  EXPECT_LE(after.max_abs_dx_um, 10.0);
  EXPECT_LE(after.max_abs_dy_um, 10.0);
  EXPECT_LE(after.median_um, 3.0);
}

// An LED hidden while the stage holds pose 5 and the plate seen 50 um off at pose 9, both in the
// simulated camera's scene: pose 5's frames are flagged (two markers) and it is left out, named;
// the fit down-weights pose 9, named; the model still puts the first move within 10 um.
TEST(CliCalibrateKinematics, AHiddenMarkerAndAnOutlierAreReportedAndTheResultHolds) {
  const std::string out = (std::filesystem::temp_directory_path() /
                           ("rrr_ident_faults_" + std::to_string(::getpid()) + ".yaml")).string();
  const auto r = run_rrr({"calibrate", "kinematics", "--start-model", "modified-1", "--out", out, "--sim",
                          "--sim-hide-marker", "5:1", "--sim-plate-offset", "9:50"});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  bool left_out = false, down_weighted = false, fit_29 = false;
  int others_down = 0;
  for (const std::string& line : rrr::test::lines(r.out)) {
    left_out |= line.rfind("pose 5/30: ", 0) == 0 && line.find("no measurement") != std::string::npos &&
                line.find("left out") != std::string::npos;
    down_weighted |= line.rfind("  pose 9 down-weighted", 0) == 0;
    if (line.find(" down-weighted: residuals") != std::string::npos && line.rfind("  pose 9 ", 0) != 0) ++others_down;
    fit_29 |= line.rfind("fit: 29 poses", 0) == 0;  // 29 of the 30; the play needs no second round
  }
  EXPECT_TRUE(left_out) << r.out;
  EXPECT_TRUE(down_weighted) << r.out;
  EXPECT_TRUE(fit_29) << r.out;
  EXPECT_LE(others_down, 2) << r.out;  // the loss's stages may take a little weight from a good pose
  const StageModel fitted = load_model(out);
  std::filesystem::remove(out);
  const sim::PlantParams plant = sim::plant_params(sim::StageTruthOptions{});
  const StageModel truth = sim::true_geometry(load_model(plant.nominal_model), plant.flaws);
  const auto after = testing::first_move(fitted, truth);
  std::printf("with a hidden LED at pose 5 and a 50 um outlier at pose 9: first move max %.2f um, median %.2f um\n",
              after.max_um, after.median_um);
  EXPECT_LE(after.max_abs_dx_um, 10.0);
  EXPECT_LE(after.max_abs_dy_um, 10.0);
  EXPECT_LE(after.median_um, 3.0);
}

// Every refusal comes before any traffic: none of these opens LCM (the running-system path is
// system.calibrate_kinematics_live, in its own network namespace).
TEST(CliCalibrateKinematics, RefusesBadOptionsAndTooFewPoses) {
  EXPECT_EQ(run_rrr({"calibrate", "kinematics", "--start-model", "theoretical", "--out", "/dev/null", "--flaw-seed",
                     "3"}).status, 2);  // the simulated stage's truth without --sim
  EXPECT_EQ(run_rrr({"calibrate", "kinematics", "--start-model", "theoretical", "--out", "/dev/null", "--sim",
                     "--send"}).status, 2);
  EXPECT_EQ(run_rrr({"calibrate", "kinematics", "--start-model", "theoretical", "--out", "/dev/null", "--sim",
                     "--poses", "5"}).status, 2);
  for (const char* bad : {"5", "5:4", "0:1", "31:1", "x:1", "5:1x"}) {
    EXPECT_EQ(run_rrr({"calibrate", "kinematics", "--start-model", "theoretical", "--out", "/dev/null", "--sim",
                       "--sim-hide-marker", bad}).status, 2) << bad;
  }
  EXPECT_EQ(run_rrr({"calibrate", "kinematics", "--start-model", "theoretical", "--out", "/dev/null", "--sim",
                     "--sim-plate-offset", "9:5000"}).status, 2);
  EXPECT_EQ(run_rrr({"calibrate", "kinematics", "--start-model", "theoretical", "--out", "/dev/null",
                     "--sim-plate-offset", "9:50"}).status, 2);
}

}  // namespace
}  // namespace rrr::calibration

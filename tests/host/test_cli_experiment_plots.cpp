// `rrr experiment`'s pictures (scripts/plot_experiment.py) for the models a run had: a figure only
// where there are rows, the paper's figure names (and its figures in the summary) only for the
// paper's models, and nothing from matplotlib on stderr.
#include <stdlib.h>

#include <filesystem>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "cli_runner.hpp"

namespace rrr::test {
namespace {

std::set<std::string> pictures(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (e.path().extension() == ".png") names.insert(n);
  }
  return names;
}

// A model file (the paper's modified-2, but given as a file: the run names it by its path) has no
// Fig. 17 or Fig. 18 of the paper: one figure of its own, named after the file, and no empty
// theoretical-model figure.
TEST(CliExperimentPlots, AModelFileGetsItsOwnFigureAndNoEmptyOnes) {
  char tmpl[] = "/tmp/rrr_cli_plots_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string model = std::string(RRR_SOURCE_DIR) + "/common/models/modified-2.yaml";
  const RunResult r =
      run_rrr({"experiment", "--model", model, "--point-ids", "4", "17", "--threads", "2", "--out", dir});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(pictures(dir), (std::set<std::string>{"fig_adjustments_modified-2.png"})) << r.err;
  EXPECT_GT(std::filesystem::file_size(dir + "/fig_adjustments_modified-2.png"), 10000u);
  EXPECT_EQ(r.err.find("Warning"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("No artists"), std::string::npos) << r.err;
  // The summary compares with the paper only for the paper's models: not for a file.
  EXPECT_EQ(r.out.find("Fig. 1"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

// A paper model by name: its Fig. 18 and the trajectory figure of control model 1; no Fig. 17,
// which would have no theoretical-model rows.
TEST(CliExperimentPlots, APapersModelGetsThePapersFiguresThatHaveRows) {
  char tmpl[] = "/tmp/rrr_cli_plots_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const RunResult r = run_rrr({"experiment", "--controller", "fuzzy-pi", "--model", "modified-1", "--point-ids", "4",
                               "--out", dir});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(pictures(dir), (std::set<std::string>{"fig18_modified.png", "fig19_fuzzy_pi_trajectory.png"})) << r.err;
  EXPECT_EQ(r.err.find("Warning"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("< 3 (Fig. 18)"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rrr::test

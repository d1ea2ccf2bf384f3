// `rrr experiment`'s simulation study switches (docs/pi_adjustments.md) reach the x86 controller:
// the positional form of eq. (13), a longer sampling period T and the fuzzy-PI's base Ki0 change the
// adjustments of one run, the defaults do not, and bad values exit 2 naming the option. The
// studies let a loop that does not converge run out its adjustments (--no-progress-limit 0);
// by default it ends early, exit status 14.
#include <stdlib.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "cli_runner.hpp"

namespace rrr::test {
namespace {

struct Row {
  int adjustments = -1;
  int converged = -1;
};

// adjustments (7th column) and converged (13th) of the one run in DIR/results.csv.
Row only_row(const std::string& dir) {
  std::ifstream in(dir + "/results.csv");
  std::string header, row, cell;
  std::getline(in, header);
  std::getline(in, row);
  std::stringstream cells(row);
  Row r;
  for (int k = 1; std::getline(cells, cell, ','); ++k) {
    if (k == 7) r.adjustments = std::stoi(cell);
    if (k == 13) r.converged = std::stoi(cell);
  }
  return r;
}

TEST(CliExperimentCorrectionForm, TheSwitchesReachTheController) {
  char tmpl[] = "/tmp/rrr_cli_form_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  auto run = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"experiment", "--controller", "pi", "--model", "modified-1", "--point-ids", "4",
                                     "--max-adjustments", "8", "--threads", "1", "--no-plots", "--out", dir};
    args.insert(args.end(), extra.begin(), extra.end());
    const bool runs_out = std::find(extra.begin(), extra.end(), "--no-progress-limit") != extra.end();
    const RunResult r = run_rrr(args);
    const Row row = only_row(dir);
    EXPECT_EQ(r.status, row.converged == 1 ? 0 : runs_out ? 4 : 14) << r.err;
    return row;
  };
  const Row deflt = run({});
  const Row incremental = run({"--correction-form", "incremental", "--pi-period-ms", "1"});
  const Row positional = run({"--correction-form", "positional", "--no-progress-limit", "0"});
  const Row positional_early = run({"--correction-form", "positional"});
  const Row period = run({"--pi-period-ms", "33", "--no-progress-limit", "0"});
  std::printf("[ experiment ] PI, modified-1, point 4, adjustments (converged): default %d (%d), incremental "
              "T = 1 ms %d (%d), positional %d (%d), T = 33 ms %d (%d)\n", deflt.adjustments, deflt.converged,
              incremental.adjustments, incremental.converged, positional.adjustments, positional.converged,
              period.adjustments, period.converged);
  EXPECT_EQ(deflt.converged, 1);
  EXPECT_LE(deflt.adjustments, 3);
  // The explicit defaults are the defaults.
  EXPECT_EQ(incremental.adjustments, deflt.adjustments);
  EXPECT_EQ(incremental.converged, deflt.converged);
  // Kp = 1 in the positional form: a pole on the unit circle, never within 10 um in 8 corrections.
  EXPECT_EQ(positional.converged, 0);
  EXPECT_EQ(positional.adjustments, 8);
  // By default that loop ends as soon as three corrections in a row bring no progress.
  EXPECT_EQ(positional_early.converged, 0);
  EXPECT_LT(positional_early.adjustments, 8);
  // Ki T = 0.033: the integral of the first (mm-sized) error drags the pose past the target.
  EXPECT_GT(period.adjustments, deflt.adjustments);
  std::filesystem::remove_all(dir);
}

TEST(CliExperimentCorrectionForm, FuzzyKi0ReachesTheFuzzyPi) {
  char tmpl[] = "/tmp/rrr_cli_form_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  auto run = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"experiment", "--controller", "fuzzy-pi", "--model", "modified-1",
                                     "--point-ids", "4", "--max-adjustments", "8", "--threads", "1",
                                     "--no-plots", "--pi-period-ms", "33", "--no-progress-limit", "0", "--out", dir};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run_rrr(args);
    const Row row = only_row(dir);
    EXPECT_EQ(r.status, row.converged == 1 ? 0 : 4) << r.err;
    return row;
  };
  const Row deflt = run({});
  const Row explicit0 = run({"--fuzzy-ki0", "0"});
  const Row ki1 = run({"--fuzzy-ki0", "1"});
  std::printf("[ experiment ] fuzzy-PI, T = 33 ms, modified-1, point 4, adjustments (converged): Ki0 default %d (%d), "
              "0: %d (%d), 1: %d (%d)\n", deflt.adjustments, deflt.converged, explicit0.adjustments,
              explicit0.converged, ki1.adjustments, ki1.converged);
  EXPECT_EQ(deflt.converged, 1);
  EXPECT_LE(deflt.adjustments, 3);
  EXPECT_EQ(explicit0.adjustments, deflt.adjustments);
  // Ki0 = 1 gives the fuzzy-PI the PI's slow integral mode (Ki T = 0.033): not within 10 um in 8.
  EXPECT_EQ(ki1.converged, 0);
  EXPECT_EQ(ki1.adjustments, 8);
  std::filesystem::remove_all(dir);
}

TEST(CliExperimentCorrectionForm, BadValuesExitTwoNamingTheOption) {
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--correction-form", "absolute"},
                                              {"--pi-period-ms", "-5"},
                                              {"--fuzzy-ki0", "7"},
                                              {"--pi-period-ms", "33", "--firmware", "/nonexistent.elf"}}) {
    std::vector<std::string> args = {"experiment", "--out", "/nonexistent/never-written"};
    args.insert(args.end(), bad.begin(), bad.end());
    const RunResult r = run_rrr(args);
    EXPECT_EQ(r.status, 2) << bad[0] << ": " << r.err;
    EXPECT_NE(r.err.find(bad[0]), std::string::npos) << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  }
}

}  // namespace
}  // namespace rrr::test

// `rrr move --sim` as a user runs it: the bounds of a request are the controller's, a request it
// refuses ends in one line naming the bound and exit status 3, a move that does not converge in
// the status of its reason (host/cli/exit_codes.hpp), a bad argument in status 2; `rrr experiment`
// exits with the status of its first run that did not converge.
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_runner.hpp"

namespace rrr::test {
namespace {

std::string last_line(const std::string& text) {
  const auto l = lines(text);
  return l.empty() ? "" : l.back();
}

TEST(CliMove, AnUnreachableTargetIsRefusedByTheControllerWithTheChain) {
  const RunResult r = run_rrr({"move", "400", "0", "0", "--sim"});
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_EQ(last_line(r.err),
            "rrr: error: request refused by the controller (target or correction unreachable): reach limit, chain 1");
  EXPECT_NE(r.out.find("result,refused\nreason,target or correction unreachable\nrefused_limit,reach\n"
                       "refused_chain,1\n"), std::string::npos) << r.out;
  // Its own refusal and nothing else: no value (a reach has none), no adjustments, no errors, no
  // progress line.
  EXPECT_EQ(r.out.find("refused_value"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("adjustments,"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("error"), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find("adjustment"), std::string::npos) << r.err;
}

TEST(CliMove, ABoundOnTheRequestIsTheControllersAndNamesTheValue) {
  const RunResult r = run_rrr({"move", "0", "0", "0", "--sim", "--max-adjustments", "500"});
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_EQ(last_line(r.err), "rrr: error: request refused by the controller: adjustments limit, value 500");
}

TEST(CliMove, ANaNTargetIsNotSent) {
  const RunResult r = run_rrr({"move", "nan", "0", "0", "--sim"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(last_line(r.err), "rrr: error: target x is not a number");
}

TEST(CliMove, AMoveThatConvergesExitsZero) {
  const RunResult r = run_rrr({"move", "30", "60", "0", "--sim", "--model", "modified-1"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("result,converged\n"), std::string::npos) << r.out;
  // The model it used, and that the controller keeps it.
  EXPECT_NE(r.out.find("\nmodel,modified-1 (model_id "), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("with control model 'modified-1', which the controller keeps for the moves after this one"),
            std::string::npos) << r.err;
  const RunResult own = run_rrr({"move", "30", "60", "0", "--sim"});
  EXPECT_EQ(own.status, 0) << own.err;
  EXPECT_NE(own.out.find("\nmodel,the controller's (model_id 0, its built-in one)\n"), std::string::npos) << own.out;
}

TEST(CliMove, ZeroAdjustmentsAndATimeOutOfZeroAreUsageErrors) {
  const RunResult adj = run_rrr({"move", "30", "60", "0", "--sim", "--max-adjustments", "0"});
  EXPECT_EQ(adj.status, 2) << adj.err;
  EXPECT_EQ(last_line(adj.err), "rrr: error: max adjustments 0: at least 1 (0 would be the controller's default)");
  const RunResult t = run_rrr({"move", "30", "60", "0", "--sim", "--timeout", "0"});
  EXPECT_EQ(t.status, 2) << t.err;
  EXPECT_NE(last_line(t.err).find("'0' is not a positive number of seconds (0 is not 'no limit')"), std::string::npos)
      << t.err;
  const RunResult ex = run_rrr({"experiment", "--max-adjustments", "0", "--no-plots", "--out", "/nonexistent/x"});
  EXPECT_EQ(ex.status, 2) << ex.err;
}

// Nothing on the bus (memq:// is this process's own): known in 2 s, not at the 60 s time-out.
TEST(CliMove, NoControllerIsKnownInTwoSecondsAndSaysWhere) {
  const RunResult r = run_rrr({"move", "30", "60", "0", "--lcm-url", "memq://"});
  EXPECT_EQ(r.status, 11) << r.err;
  EXPECT_EQ(last_line(r.err), "rrr: error: no controller status on memq:// within 2 s (is rrr-controller running?)");
  const RunResult stop = run_rrr({"stop", "--lcm-url", "memq://", "--timeout", "0.5"});
  EXPECT_EQ(stop.status, 11) << stop.err;
  EXPECT_EQ(last_line(stop.err),
            "rrr: error: no controller status on memq:// within 0.5 s (is rrr-controller running?)");
}

// The PI controller with the modified model needs a dozen corrections or more (docs/experiment.md);
// one is not enough.
TEST(CliMove, NotConvergedAfterTheMaximumAdjustmentsExitsFour) {
  const RunResult r = run_rrr({"move", "30", "60", "0", "--sim", "--model", "modified-1", "--controller", "pi",
                               "--max-adjustments", "1"});
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_EQ(last_line(r.err).rfind("rrr: error: move not converged: maximum adjustments reached (reason 2) after 1 "
                                   "adjustments", 0), 0u) << r.err;
  EXPECT_NE(r.out.find("result,not converged\n"), std::string::npos) << r.out;
}

// The experiment records every run, then exits with the status of the first that did not
// converge and names each such run; with the default bound on adjustments, 0.
TEST(CliExperiment, ExitsWithTheFirstNotConvergedRunsStatusAndNamesEachRun) {
  char tmpl[] = "/tmp/rrr_cli_experiment_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::vector<std::string> run = {"experiment", "--controller", "fuzzy-pi", "--model", "modified-1",
                                        "--point-ids", "4,17", "--no-plots", "--out", dir};
  std::vector<std::string> one = run;
  one.insert(one.end(), {"--max-adjustments", "1"});
  const RunResult r = run_rrr(one);
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_NE(r.err.find("experiment: not converged: fuzzy-pi modified-1 point 4: maximum adjustments reached "
                       "(exit status 4)\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("experiment: not converged: fuzzy-pi modified-1 point 17: maximum adjustments reached "
                       "(exit status 4)\n"), std::string::npos) << r.err;
  EXPECT_EQ(last_line(r.err), "rrr: error: 2 of 2 runs did not converge (first: fuzzy-pi modified-1 point 4: "
                              "maximum adjustments reached); the results are recorded");
  std::ifstream results(dir + "/results.csv");
  std::string line;
  int rows = 0;
  while (std::getline(results, line)) ++rows;
  EXPECT_EQ(rows, 3) << "header and two runs in " << dir << "/results.csv";
  const RunResult ok = run_rrr(run);
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_EQ(ok.err.find("not converged"), std::string::npos) << ok.err;
  std::filesystem::remove_all(dir);
}

TEST(CliMove, ABadArgumentExitsTwoNotCLI11sOwnCode) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"move", "1", "2"},
                                               {"move", "1", "2", "x", "--sim"},
                                               {"move", "1", "2", "3", "--bogus"},
                                               {"move", "1", "2", "3", "--timeout", "soon"}}) {
    const RunResult r = run_rrr(args);
    EXPECT_EQ(r.status, 2) << args.back() << ": " << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  }
  EXPECT_EQ(run_rrr({"move", "--help"}).status, 0);
}

}  // namespace
}  // namespace rrr::test

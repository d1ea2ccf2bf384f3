// The exit status table of `rrr move` (host/cli/exit_codes.hpp): one code per reason, none the
// shell or CLI11 means otherwise, every controller reason mapped, and the table in
// docs/command-line.md the same as the one in the code.
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "exit_codes.hpp"

namespace rrr::cli {
namespace {

using S = rrr_msgs::controller_status_t;

TEST(ExitCodes, OneCodeAndOneNamePerRowAndNoneTheShellReserves) {
  std::set<int> codes;
  std::set<std::string> names;
  for (const auto& row : kExitCodes) {
    const int c = code_of(row.code);
    EXPECT_TRUE(codes.insert(c).second) << "code " << c << " twice";
    EXPECT_TRUE(names.insert(row.name).second) << "name " << row.name << " twice";
    // 126-127: the shell's "cannot execute" and "not found"; above 128: killed by a signal.
    // 130 is the one exception, SIGINT's by the shell's convention.
    EXPECT_TRUE(c <= 125 || row.code == ExitCode::interrupted) << c;
  }
  EXPECT_EQ(codes.size(), 20u);  // 0-16, 20-21 (rrr drives check), 130
  EXPECT_EQ(code_of(ExitCode::converged), 0);
  EXPECT_EQ(code_of(ExitCode::usage), 2);
}

TEST(ExitCodes, EveryControllerReasonButConvergedIsNonZeroAndAnUnknownOneHasItsOwnCode) {
  EXPECT_EQ(exit_for_reason(S::REASON_CONVERGED), ExitCode::converged);
  const struct { int8_t reason; ExitCode code; } expected[] = {
      {S::REASON_MAX_ADJUSTMENTS, ExitCode::max_adjustments},
      {S::REASON_UNREACHABLE, ExitCode::unreachable},
      {S::REASON_SINGULAR, ExitCode::unreachable},
      {S::REASON_PROFILE_REFUSED, ExitCode::unreachable},
      {S::REASON_MEASUREMENT_STALE, ExitCode::measurements_lost},
      {S::REASON_NO_POSE, ExitCode::measurements_lost},
      {S::REASON_IMPLAUSIBLE_ERROR, ExitCode::measurements_lost},
      {S::REASON_FEEDBACK_LOST, ExitCode::feedback_lost},
      {S::REASON_FOLLOWING_ERROR, ExitCode::drive_fault},
      {S::REASON_SETTLE_TIMEOUT, ExitCode::drive_fault},
      {S::REASON_ABORTED, ExitCode::stopped},
      {S::REASON_BAD_REQUEST, ExitCode::refused},
      {S::REASON_INVALID_PARAMS, ExitCode::controller_fault},
      {S::REASON_NO_MODEL, ExitCode::controller_fault},
      {S::REASON_CONTROLLER_STALLED, ExitCode::controller_fault},
      {S::REASON_NO_PROGRESS, ExitCode::no_progress},
  };
  for (const auto& e : expected) {
    EXPECT_EQ(exit_for_reason(e.reason), e.code) << "reason " << int(e.reason);
  }
  // Every code from REASON_CONVERGED up to the highest the message defines is covered above.
  EXPECT_EQ(std::size(expected) + 1, static_cast<size_t>(S::REASON_NO_PROGRESS));
  EXPECT_EQ(exit_for_reason(S::REASON_NONE), ExitCode::unknown_reason);
  EXPECT_EQ(exit_for_reason(99), ExitCode::unknown_reason);
}

// The "Exit status" table of docs/command-line.md lists every row as "| N | `name` | ...", in
// this order.
TEST(ExitCodes, TheDocumentedTableIsTheCodesTable) {
  const std::string page = std::string(RRR_SOURCE_DIR) + "/docs/command-line.md";
  std::ifstream in(page);
  ASSERT_TRUE(in) << "cannot read " << page;
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| ", 0) == 0 && line.find(" | `") != std::string::npos) {
      const auto bar = line.find(" | `");
      const std::string first = line.substr(2, bar - 2);
      if (!first.empty() && first.find_first_not_of("0123456789") == std::string::npos) rows.push_back(line);
    }
  }
  ASSERT_EQ(rows.size(), std::size(kExitCodes)) << "rows like '| 3 | `refused` | ...' in " << page;
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string prefix =
        "| " + std::to_string(code_of(kExitCodes[k].code)) + " | `" + kExitCodes[k].name + "` |";
    EXPECT_EQ(rows[k].rfind(prefix, 0), 0u)
        << page << " row " << k << ": " << rows[k] << "\nexpected " << prefix;
  }
}

}  // namespace
}  // namespace rrr::cli

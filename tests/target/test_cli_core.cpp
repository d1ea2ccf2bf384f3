// `rrr fuzzy` and `rrr ik --fixed`: the real binary, run as a user would.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <sys/stat.h>

#include "cli_runner.hpp"

namespace {

using rrr::test::lines;
using rrr::test::run_rrr;
using rrr::test::RunResult;

std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.push_back("");
  return f;
}

TEST(CliFuzzy, TablesAsCsv) {
  const RunResult r = run_rrr({"fuzzy", "--table", "kp"}, "e,ec\n-4,-4\n1,0\n4,4\n0,0\n");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const auto L = lines(r.out);
  ASSERT_EQ(L.size(), 5u) << r.out;
  EXPECT_EQ(L[0], "e,ec,value");
  EXPECT_EQ(L[1], "-4,-4,4");   // Table 1: (NB, NB) = PB
  EXPECT_EQ(L[2], "1,0,-1");    // tie of Z and NS: mean of 0 and -2
  EXPECT_EQ(L[3], "4,4,-4");    // (PB, PB) = NB
  EXPECT_EQ(L[4], "0,0,0");
  const RunResult k = run_rrr({"fuzzy", "--table", "ki"}, "-4,4\n4,4\n");
  ASSERT_EQ(k.status, 0) << k.err;
  EXPECT_EQ(lines(k.out)[1], "-4,4,0");  // the corrected "M" cell (docs/errata.md)
  EXPECT_EQ(lines(k.out)[2], "4,4,4");
}

TEST(CliFuzzy, BadInputIsAUsageError) {
  EXPECT_EQ(run_rrr({"fuzzy", "--table", "kd"}, "0,0\n").status, 2);
  const RunResult r = run_rrr({"fuzzy"}, "0,0\n1,x\n");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("line 2"), std::string::npos) << r.err;
}

// Every bad row is named on stderr with what is wrong; the good rows are still answered; the run
// ends non-zero. Inputs past the domain [-4, 4] are refused, not clamped in silence.
TEST(CliFuzzy, EachBadRowIsNamedAndTheGoodOnesAnswered) {
  const RunResult r = run_rrr({"fuzzy", "--table", "kp"}, "e,ec\n-4,-4\n1,x\n-9,9\n0,4.5\n1,2,3\n4,4\n");
  EXPECT_EQ(r.status, 2) << r.err;
  const auto L = lines(r.out);
  ASSERT_EQ(L.size(), 3u) << r.out;
  EXPECT_EQ(L[1], "-4,-4,4");
  EXPECT_EQ(L[2], "4,4,-4");
  const auto E = lines(r.err);
  ASSERT_EQ(E.size(), 5u) << r.err;
  EXPECT_EQ(E[0], "fuzzy: error: line 3: ec is not a finite number: 'x'");
  EXPECT_EQ(E[1], "fuzzy: error: line 4: e = -9 is outside the fuzzy domain [-4, 4]");
  EXPECT_EQ(E[2], "fuzzy: error: line 5: ec = 4.5 is outside the fuzzy domain [-4, 4]");
  EXPECT_EQ(E[3], "fuzzy: error: line 6: expected two numbers e,ec, got 3 fields");
  EXPECT_EQ(E[4], "rrr: error: 4 input rows refused");
  // One bad row alone: its line, and no output but the header.
  const RunResult one = run_rrr({"fuzzy"}, "5,0\n");
  EXPECT_EQ(one.status, 2);
  EXPECT_EQ(lines(one.out).size(), 1u) << one.out;
  EXPECT_NE(one.err.find("fuzzy: error: line 1: e = 5 is outside the fuzzy domain [-4, 4]"), std::string::npos)
      << one.err;
}

TEST(CliFuzzy, DrawsTheSurface) {
  const std::string png = "/tmp/rrr_test_fuzzy_surface.png";
  std::remove(png.c_str());
  const RunResult r = run_rrr({"fuzzy", "--table", "ki", "--grid", "41", "--out", png});
  ASSERT_EQ(r.status, 0) << r.err;
  struct stat st{};
  ASSERT_EQ(stat(png.c_str(), &st), 0);
  EXPECT_GT(st.st_size, 20000);
  std::remove(png.c_str());
  std::remove("/tmp/rrr_test_fuzzy_surface.csv");
}

TEST(CliIkFixed, AgreesWithTheReferenceWithinACount) {
  const std::string in = "x_mm,y_mm,phi_rad\n30,60,0\n-60,-60,0.1\n75,-75,-0.17\n400,0,0\n172.3389,99.4999,0\n";
  for (const char* model : {"theoretical", "modified-4"}) {
    const RunResult d = run_rrr({"ik", "--model", model}, in);
    const RunResult f = run_rrr({"ik", "--fixed", "--model", model}, in);
    ASSERT_EQ(d.status, 0) << d.err;
    ASSERT_EQ(f.status, 0) << f.err;
    const auto Ld = lines(d.out), Lf = lines(f.out);
    ASSERT_EQ(Ld.size(), Lf.size());
    EXPECT_EQ(Ld[0], Lf[0]);
    for (size_t i = 1; i < Ld.size(); ++i) {
      const auto a = fields(Ld[i]), b = fields(Lf[i]);
      ASSERT_EQ(a.size(), 7u) << Ld[i];
      ASSERT_EQ(b.size(), 7u) << Lf[i];
      EXPECT_EQ(a[6].substr(0, 8), b[6].substr(0, 8)) << "row " << i;  // ok / singular / unreachable
      if (a[3].empty()) {
        EXPECT_TRUE(b[3].empty());
        continue;
      }
      // Near a singularity the IK itself is ill-conditioned: the one-count bound is for the
      // well-conditioned workspace (test_ik.cpp, ConditioningBoundsTheError).
      if (a[6] != "ok") continue;
      for (int j = 3; j < 6; ++j) {
        const double counts = std::abs(std::stod(a[static_cast<size_t>(j)]) - std::stod(b[static_cast<size_t>(j)])) *
                              16777216.0 / (2.0 * 3.14159265358979323846);
        EXPECT_LE(counts, 1.0) << model << " row " << i << " joint " << j - 2;
      }
    }
  }
}

}  // namespace

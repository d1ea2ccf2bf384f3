// `rrr ik`, `rrr fk`, `rrr workspace`, `rrr points` as a user runs them: CSV with a header,
// every row answered, bad rows and bad arguments reported without stopping the run.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>

#include "cli_runner.hpp"

namespace rrr::test {
namespace {

std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  bool q = false;
  for (char c : line) {
    if (c == '"') q = !q;
    else if (c == ',' && !q) {
      f.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

TEST(CliIk, AnswersEveryRowAndGoesOnAfterBadOnes) {
  const RunResult r = run_rrr({"ik", "--model", "theoretical"},
                              "x_mm,y_mm,phi_rad\n"
                              "30,60,0\n"
                              "400,0,0\n"
                              "1,2\n"
                              "a,2,3\n"
                              "\n"
                              "0,0,nan\n"
                              "172.3389,99.4999,0\n"
                              "-60,-60,0.1\n");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto L = lines(r.out);
  ASSERT_EQ(L.size(), 8u) << r.out;
  EXPECT_EQ(L[0], "x_mm,y_mm,phi_rad,theta1_rad,theta2_rad,theta3_rad,status");
  auto f = fields(L[1]);
  ASSERT_EQ(f.size(), 7u);
  EXPECT_EQ(f[6], "ok");
  for (int i = 3; i < 6; ++i) EXPECT_TRUE(std::isfinite(std::stod(f[i])));
  EXPECT_EQ(fields(L[2])[6], "unreachable: chain 1");
  EXPECT_EQ(fields(L[2])[3], "");
  EXPECT_NE(fields(L[3])[6].find("error: line 4: expected 3 fields, got 2"), std::string::npos);
  EXPECT_NE(fields(L[4])[6].find("error: line 5: field 1"), std::string::npos);
  EXPECT_NE(fields(L[5])[6].find("error: line 7: field 3"), std::string::npos) << L[5];
  EXPECT_NE(fields(L[6])[6].find("singular"), std::string::npos) << L[6];
  EXPECT_EQ(fields(L[7])[6], "ok");
  // Every computed angle is a finite number (the NaN on line 7 is only echoed back).
  for (int row : {1, 6, 7}) {
    const auto g = fields(L[row]);
    for (int i = 0; i < 6; ++i) EXPECT_TRUE(std::isfinite(std::stod(g[i]))) << L[row];
  }
}

TEST(CliIk, HeaderIsOptionalAndInputFileWorks) {
  char path[] = "/tmp/rrr_ik_in_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string text = "10,20,0.05\n-10,5,-0.1\n";
  ASSERT_EQ(write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  close(fd);
  const RunResult r = run_rrr({"ik", "--in", path});
  std::remove(path);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(lines(r.out).size(), 3u);
}

TEST(CliFk, InvertsIkAndReportsNoSolution) {
  const RunResult ik = run_rrr({"ik"}, "30,60,0.02\n");
  const auto f = fields(lines(ik.out).at(1));
  const std::string th = f[3] + "," + f[4] + "," + f[5] + "\n";
  const RunResult fk = run_rrr({"fk"}, "theta1_rad,theta2_rad,theta3_rad\n" + th + "3.665,-0.5236,1.5708\n1,2\n");
  ASSERT_EQ(fk.status, 0) << fk.err;
  const auto L = lines(fk.out);
  ASSERT_EQ(L.size(), 4u) << fk.out;
  EXPECT_EQ(L[0], "theta1_rad,theta2_rad,theta3_rad,x_mm,y_mm,phi_rad,status");
  const auto g = fields(L[1]);
  EXPECT_NEAR(std::stod(g[3]), 30.0, 1e-9);
  EXPECT_NEAR(std::stod(g[4]), 60.0, 1e-9);
  EXPECT_NEAR(std::stod(g[5]), 0.02, 1e-12);
  EXPECT_EQ(g[6], "ok");
  EXPECT_NE(fields(L[2])[6].find("no solution"), std::string::npos) << L[2];
  EXPECT_NE(fields(L[3])[6].find("error:"), std::string::npos);
}

TEST(CliFk, SeedPicksTheAssemblyMode) {
  const RunResult ik = run_rrr({"ik"}, "0,0,0\n");
  const auto f = fields(lines(ik.out).at(1));
  const std::string th = f[3] + "," + f[4] + "," + f[5] + "\n";
  const RunResult home = run_rrr({"fk", "--seed", "0,0,0"}, th);
  EXPECT_NEAR(std::stod(fields(lines(home.out).at(1))[3]), 0.0, 1e-9);
  const RunResult bad = run_rrr({"fk", "--seed", "0,0"}, th);
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(lines(bad.err).size(), 1u) << bad.err;
  EXPECT_NE(bad.err.find("--seed"), std::string::npos);
}

TEST(CliErrors, BadArgumentsGetOneLineAndNonZeroExit) {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"ik", "--model", "no-such-model"},
           {"ik", "--bogus"},
           {"frobnicate"},
           {"ik", "--in", "/nonexistent/file.csv"},
           {"workspace", "--step", "-1"},
           {"points", "--points", "nope"},
       }) {
    const RunResult r = run_rrr(args);
    EXPECT_NE(r.status, 0) << args[0];
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("rrr: error: ", 0), 0u) << r.err;
  }
}

// An output that cannot be written is refused before the work, with what is wrong: the folder
// does not exist (workspace: a second of mapping; calibrate kinematics: minutes of stage motion
// when live, so it must say so at once).
TEST(CliErrors, AnOutputInAMissingFolderIsRefusedBeforeTheWork) {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"workspace", "--out", "/nonexistent-folder/ws.png"},
           {"calibrate", "kinematics", "--sim", "--start-model", "theoretical", "--out",
            "/nonexistent-folder/model.yaml"},
       }) {
    const auto t0 = std::chrono::steady_clock::now();
    const RunResult r = run_rrr(args);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status, 2) << args[0] << ": " << r.err;
    EXPECT_NE(r.err.find("the folder '/nonexistent-folder' does not exist"), std::string::npos) << r.err;
    EXPECT_LT(s, 5.0) << args[0] << " did its work before refusing the output";
  }
}

TEST(CliErrors, BadModelFileNamesFileAndField) {
  char path[] = "/tmp/rrr_model_XXXXXX";
  const int fd = mkstemp(path);
  const std::string text =
      "name: x\nchains:\n"
      "  - {a_mm: 245, b_mm: 242, h_mm: 112, d_mm: 400, alpha_deg: 210, beta_deg: 210, zero_offset_deg: 0, elbow: 1}\n"
      "  - {a_mm: 245, b_mm: -242, h_mm: 112, d_mm: 400, alpha_deg: 330, beta_deg: 330, zero_offset_deg: 0, elbow: 1}\n"
      "  - {a_mm: 245, b_mm: 242, h_mm: 112, d_mm: 400, alpha_deg: 90, beta_deg: 90, zero_offset_deg: 0, elbow: 1}\n";
  ASSERT_EQ(write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  close(fd);
  const RunResult r = run_rrr({"ik", "--model", path}, "0,0,0\n");
  std::remove(path);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("chains[2].b_mm"), std::string::npos) << r.err;
}

TEST(CliHelp, EverySubcommandHasHelp) {
  for (const char* c : {"ik", "fk", "workspace", "points"}) {
    const RunResult r = run_rrr({c, "--help"});
    EXPECT_EQ(r.status, 0) << c;
    EXPECT_NE(r.out.find("--"), std::string::npos) << c;
  }
}

TEST(CliPoints, ListsThe24PaperPoints) {
  const RunResult r = run_rrr({"points"});
  const auto L = lines(r.out);
  ASSERT_EQ(L.size(), 25u);
  EXPECT_EQ(L[0], "point,x_mm,y_mm,phi_rad");
  EXPECT_EQ(L[4], "4,30,60,0");
  EXPECT_EQ(L[24], "24,60,-60,0");
}

TEST(CliWorkspace, PrintsFiguresAndDrawsThePicture) {
  char dir_t[] = "/tmp/rrr_ws_XXXXXX";
  const std::string dir = mkdtemp(dir_t);
  const std::string png = dir + "/ws.png";
  const RunResult r = run_rrr({"workspace", "--model", "theoretical", "--phi", "0", "--step", "5",
                               "--out", png});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("inscribed_radius_mm,199\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("square_unreachable,0\n"), std::string::npos) << r.out;
  std::ifstream f(png, std::ios::binary);
  char sig[8] = {};
  f.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  std::ifstream csv(dir + "/ws.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "x_mm,y_mm,status,condition");
  std::remove(png.c_str());
  std::remove((dir + "/ws.csv").c_str());
  rmdir(dir.c_str());
}

}  // namespace
}  // namespace rrr::test

// The view's rules for who may do what, as pure functions (host/view/requests.hpp).
#include <gtest/gtest.h>

#include "rrr/view/requests.hpp"

namespace rrr::view {
namespace {

TEST(ViewListen, TakesIpv4AndLocalhostWithAPort) {
  EXPECT_EQ(parse_listen("127.0.0.1:8080")->port, 8080);
  EXPECT_EQ(parse_listen("localhost:0")->address, "127.0.0.1");
  EXPECT_EQ(parse_listen("0.0.0.0:80")->address, "0.0.0.0");
  for (const char* bad : {"8080", "127.0.0.1", "127.0.0.1:", "127.0.0.1:70000", "256.0.0.1:80", "evil.example:80",
                          "1.2.3:80", "127.0.0.1:80x"}) {
    EXPECT_FALSE(parse_listen(bad)) << bad;
  }
}

TEST(ViewHost, OnlyTheListenAddressOrLocalhostWithThePort) {
  EXPECT_TRUE(host_allowed("127.0.0.1:8080", "127.0.0.1", 8080));
  EXPECT_TRUE(host_allowed("localhost:8080", "127.0.0.1", 8080));
  EXPECT_FALSE(host_allowed("localhost:8081", "127.0.0.1", 8080));
  EXPECT_FALSE(host_allowed("rebound.example:8080", "127.0.0.1", 8080));  // DNS rebinding
  EXPECT_FALSE(host_allowed("", "127.0.0.1", 8080));
  EXPECT_FALSE(host_allowed("127.0.0.1", "127.0.0.1", 8080));
  EXPECT_TRUE(host_allowed("192.168.1.20:8080", "192.168.1.20", 8080));
  EXPECT_FALSE(host_allowed("localhost:8080", "192.168.1.20", 8080));
  EXPECT_TRUE(host_allowed("10.1.2.3:8080", "0.0.0.0", 8080));  // any literal address on 0.0.0.0
  EXPECT_FALSE(host_allowed("stage.lab:8080", "0.0.0.0", 8080));
}

TEST(ViewOrigin, AbsentOrExactlyThisServer) {
  EXPECT_TRUE(origin_allowed("", "127.0.0.1:8080"));
  EXPECT_TRUE(origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed("http://evil.example", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed("null", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8081", "127.0.0.1:8080"));
}

TEST(ViewToken, BearerAndExactMatchOnly) {
  EXPECT_EQ(bearer_token("Bearer abc"), "abc");
  EXPECT_EQ(bearer_token("Basic abc"), "");
  EXPECT_EQ(bearer_token("Bearer "), "");
  const std::string t = new_token();
  EXPECT_EQ(t.size(), 32u);
  EXPECT_NE(t, new_token());
  EXPECT_TRUE(token_matches(t, t));
  EXPECT_FALSE(token_matches(t.substr(0, 31), t));
  EXPECT_FALSE(token_matches(t + "0", t));
  EXPECT_FALSE(token_matches("", t));
  EXPECT_FALSE(token_matches("", ""));
}

TEST(ViewMoveForm, ReadsAJobInWireUnits) {
  MoveForm f;
  ASSERT_FALSE(parse_move_form({{"x_mm", "30"}, {"y_mm", "-60.5"}, {"phi_rad", "0.01"}, {"controller", "pi"},
                                {"model", "modified-1"}, {"tolerance_um", "5"}, {"max_adjustments", "7"},
                                {"token", "x"}},
                               f));
  EXPECT_DOUBLE_EQ(f.job.target.x_mm, 30);
  EXPECT_DOUBLE_EQ(f.job.target.y_mm, -60.5);
  EXPECT_DOUBLE_EQ(f.job.target.phi_rad, 0.01);
  EXPECT_EQ(f.job.controller, 1);
  EXPECT_DOUBLE_EQ(f.job.tolerance_xy_mm, 0.005);
  EXPECT_EQ(f.job.max_adjustments, 7);
  ASSERT_TRUE(f.job.model);
  EXPECT_EQ(f.model_name, "modified-1");
  ASSERT_FALSE(parse_move_form({{"x_mm", "1"}, {"y_mm", "2"}, {"model", "controller"}}, f));
  EXPECT_FALSE(f.job.model);
  EXPECT_EQ(f.job.max_adjustments, 50);
}

TEST(ViewMoveForm, RefusesWhatTheWireShouldNotCarry) {
  const std::vector<std::pair<FormFields, std::string>> bad = {
      {{{"y_mm", "1"}}, "'x_mm' is missing"},
      {{{"x_mm", "1e400"}, {"y_mm", "1"}}, "not a number"},
      {{{"x_mm", "inf"}, {"y_mm", "1"}}, "not a number"},
      {{{"x_mm", "1 "}, {"y_mm", "1"}}, "not a number"},
      {{{"x_mm", "501"}, {"y_mm", "1"}}, "outside [-500, 500]"},
      {{{"x_mm", "1"}, {"y_mm", "1"}, {"phi_rad", "4"}}, "'phi_rad'"},
      {{{"x_mm", "1"}, {"y_mm", "1"}, {"tolerance_um", "0"}}, "outside (0, 1000]"},
      {{{"x_mm", "1"}, {"y_mm", "1"}, {"max_adjustments", "0"}}, "'max_adjustments'"},
      {{{"x_mm", "1"}, {"y_mm", "1"}, {"max_adjustments", "2.5"}}, "whole number"},
      {{{"x_mm", "1"}, {"y_mm", "1"}, {"controller", "pid"}}, "neither fuzzy-pi nor pi"},
      {{{"x_mm", "1"}, {"y_mm", "1"}, {"model", "/etc/passwd"}}, "not a built-in model"},
      {{{"x_mm", "1"}, {"y_mm", "1"}, {"speed", "9"}}, "unknown field 'speed'"},
      {{{"x_mm", "1"}, {"x_mm", "2"}, {"y_mm", "1"}}, "given twice"},
  };
  for (const auto& [fields, words] : bad) {
    MoveForm f;
    const auto e = parse_move_form(fields, f);
    ASSERT_TRUE(e) << words;
    EXPECT_NE(e->what.find(words), std::string::npos) << e->what;
  }
}

}  // namespace
}  // namespace rrr::view

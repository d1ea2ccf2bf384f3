// The view's snapshot: the correction trace of a move (Fig. 19's points) and the JSON the page reads.
#include <gtest/gtest.h>

#include "rrr/view/snapshot.hpp"

namespace rrr::view {
namespace {

using S = rrr_msgs::controller_status_t;

S status(int32_t request, int8_t state, int16_t adjustments, int32_t ex_nm) {
  S s{};
  s.request_id = request;
  s.state = state;
  s.adjustments = adjustments;
  s.error_x_nm = ex_nm;
  return s;
}

TEST(ViewTrace, OnePointPerEvaluationOfTheServedMove) {
  ViewState v;
  int64_t t = 0;
  for (const S& s : {status(7, S::STATE_MOVING, 0, 0), status(7, S::STATE_MEASURING, 0, 0),
                     status(7, S::STATE_MOVING, 1, 250000), status(7, S::STATE_SETTLING, 1, 250000),
                     status(7, S::STATE_MEASURING, 1, 250000), status(7, S::STATE_CONVERGED, 1, 4000)}) {
    take_status(v, s, t += 20000);
  }
  ASSERT_EQ(v.trace.size(), 2u);
  EXPECT_EQ(v.trace[0].adjustments, 0);  // the first move's error
  EXPECT_EQ(v.trace[1].adjustments, 1);
  EXPECT_DOUBLE_EQ(v.trace[0].error_x_um, 250);
  EXPECT_DOUBLE_EQ(v.trace[1].error_x_um, 4);
  take_status(v, status(8, S::STATE_MOVING, 0, 4000), t += 20000);  // another request: a new trace
  EXPECT_TRUE(v.trace.empty());
  EXPECT_EQ(v.trace_request_id, 8);
}

TEST(ViewSnapshot, AgesProcessesAndEscapedText) {
  ViewState v;
  rrr_msgs::process_info_t p{};
  p.name = "rrr-vision";
  p.pid = 42;
  p.hostname = "lab\"pc";
  v.processes["rrr-vision"] = {p, 1000000};
  rrr_msgs::vision_status_t vs{};
  vs.connected = 0;
  vs.state = "lost: cable";
  v.vision = Heard<rrr_msgs::vision_status_t>{vs, 1500000};
  const std::string j = snapshot_json(v, ServerFacts{}, 3000000);
  EXPECT_NE(j.find("\"name\":\"rrr-vision\",\"age_ms\":2000"), std::string::npos) << j;
  EXPECT_NE(j.find("\"hostname\":\"lab\\\"pc\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"state\":\"camera lost\",\"reason\":\"lost: cable\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"preview\":null"), std::string::npos) << j;
}

}  // namespace
}  // namespace rrr::view

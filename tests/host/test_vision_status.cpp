// The vision service's status (vision_status_t on RRR_VISION_STATUS): the frame source's camera
// counters, the poses it published, and the camera's loss and return said at once, not at the
// next period. The source here is scripted: the Aravis source's own counters are tested in
// tests/aravis against the fake cameras.
#include <gtest/gtest.h>

#include <deque>
#include <memory>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/vision_service/vision_node.hpp"

namespace {

using rrr::vision::Frame;
using rrr::vision::FrameSource;
using rrr::vision::SourceStatus;

// One frame of the simulated scene at home, again and again, while `connected`, none while lost; counters set by
// the test.
class ScriptedCamera : public FrameSource {
 public:
  explicit ScriptedCamera(const rrr::vision::RenderConfig& cfg)
      : home_(rrr::vision::render_frame(cfg, rrr::Pose{0, 0, 0}, 7)) {}
  bool next(Frame& out) override {
    if (!status_.connected) return false;
    out = Frame{};
    out.image = home_;
    out.index = n_++;
    out.name = "scripted";
    out.capture_wall_us = capture_us;
    ++status_.frames_completed;
    return true;
  }
  std::optional<SourceStatus> status() const override { return status_; }
  SourceStatus status_{};
  std::int64_t capture_us = 1'000'000;

 private:
  cv::Mat home_;
  std::int64_t n_ = 0;
};

struct Received {
  std::vector<rrr_msgs::vision_status_t> status;
  std::vector<rrr_msgs::pose_measurement_t> poses;
  void on_status(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::vision_status_t* m) {
    status.push_back(*m);
  }
  void on_pose(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::pose_measurement_t* m) {
    poses.push_back(*m);
  }
};

TEST(VisionStatus, CountsFramesAndSaysAtOnceWhenTheCameraIsLostAndBack) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Received rx;
  lcm.subscribe(rrr::channels::kVisionStatus, &Received::on_status, &rx);
  lcm.subscribe(rrr::channels::kPose, &Received::on_pose, &rx);

  auto p = rrr::vision_service::default_sim_params();
  p.source_name = "scripted";
  auto cam = std::make_unique<ScriptedCamera>(p.camera.scene);
  ScriptedCamera* c = cam.get();
  c->status_.state = "streaming";
  rrr::vision_service::VisionNode node(lcm, p, std::move(cam));
  auto drain = [&] {
    while (lcm.handleTimeout(0) > 0) {
    }
  };

  // Three frames, 10 ms apart: one status at the start, three poses stamped with the source's
  // capture stamp (not the tick's).
  for (int k = 0; k < 3; ++k) node.tick(k * 10'000);
  drain();
  ASSERT_EQ(rx.poses.size(), 3u);
  EXPECT_EQ(rx.poses[0].utime, c->capture_us);
  EXPECT_EQ(rx.poses[0].status, rrr_msgs::pose_measurement_t::STATUS_OK);
  ASSERT_EQ(rx.status.size(), 1u);
  EXPECT_EQ(rx.status[0].source, "scripted");
  EXPECT_EQ(rx.status[0].connected, 1);
  EXPECT_EQ(rx.status[0].has_camera_counters, 1);

  // Lost at 40 ms: said at that tick (the period is 500 ms), and no pose while lost.
  c->status_.connected = false;
  c->status_.state = "lost: control lost";
  c->status_.frames_incomplete = 5;
  c->status_.missing_packets = 17;
  for (int k = 4; k < 30; ++k) node.tick(k * 10'000);
  drain();
  EXPECT_EQ(rx.poses.size(), 3u);
  ASSERT_EQ(rx.status.size(), 2u);
  EXPECT_EQ(rx.status[1].utime, 40'000);
  EXPECT_EQ(rx.status[1].connected, 0);
  EXPECT_EQ(rx.status[1].state, "lost: control lost");
  EXPECT_EQ(rx.status[1].frames_incomplete, 5);
  EXPECT_EQ(rx.status[1].missing_packets, 17);
  EXPECT_EQ(rx.status[1].frames_measured, 3);
  EXPECT_EQ(rx.status[1].poses_ok, 3);

  // Back at 300 ms: said at once, reconnect counted, poses resume.
  c->status_.connected = true;
  c->status_.state = "streaming";
  c->status_.reconnects = 1;
  node.tick(300'000);
  drain();
  ASSERT_EQ(rx.status.size(), 3u);
  EXPECT_EQ(rx.status[2].utime, 300'000);
  EXPECT_EQ(rx.status[2].connected, 1);
  EXPECT_EQ(rx.status[2].reconnects, 1);
  EXPECT_EQ(rx.poses.size(), 4u);

  // Then on the period only.
  for (int k = 31; k <= 90; ++k) node.tick(k * 10'000);
  drain();
  EXPECT_EQ(rx.status.size(), 4u);  // at 800 ms
  EXPECT_EQ(rx.status.back().utime, 800'000);
  EXPECT_GT(rx.status.back().seq, rx.status[2].seq);
}

// Sources that keep no counters (files, video, the synthetic camera) say so, and are connected.
TEST(VisionStatus, ASourceWithoutCountersSaysSo) {
  lcm::LCM lcm("memq://");
  Received rx;
  lcm.subscribe(rrr::channels::kVisionStatus, &Received::on_status, &rx);
  auto p = rrr::vision_service::default_sim_params();
  auto src = std::make_unique<rrr::vision::SyntheticSource>(
      p.camera.scene, [](std::int64_t) { return rrr::Pose{0, 0, 0}; }, 1, 2);
  rrr::vision_service::VisionNode node(lcm, p, std::move(src));
  node.tick(0);
  while (lcm.handleTimeout(0) > 0) {
  }
  ASSERT_EQ(rx.status.size(), 1u);
  EXPECT_EQ(rx.status[0].has_camera_counters, 0);
  EXPECT_EQ(rx.status[0].connected, 1);
  EXPECT_EQ(rx.status[0].frames_completed, 0);
}

}  // namespace

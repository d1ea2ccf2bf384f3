// The vision service's running gain estimate (online_gain.hpp) in vision_status_t: it replaces
// a missing gain once usable, says when it disagrees with the camera file's, and restarts when
// the camera's gain setting changes. The source renders only windows about the markers of a
// still platform (after one whole first frame), so a hundred frames take a second.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/vision_service/vision_node.hpp"

namespace {

using rrr::vision::Frame;
using rrr::vision::FrameSource;
using rrr::vision::RenderConfig;

// A still platform at one pose; its sensor's gain can be changed between frames, as a camera's
// gain setting, and every frame says it (Frame::camera_gain).
class StillCamera : public FrameSource {
 public:
  explicit StillCamera(const RenderConfig& cfg) : cfg_(cfg) {
    frame_ = rrr::vision::render_frame(cfg_, pose_, 1);
    for (const auto& p : rrr::vision::marker_image_truth(cfg_, pose_))
      rois_.emplace_back(int(p.x()) - 40, int(p.y()) - 40, 81, 81);
  }
  bool next(Frame& out) override {
    for (const auto& r : rois_) rrr::vision::render_frame(cfg_, pose_, seed_, r).copyTo(frame_(r));
    out = Frame{};
    out.image = frame_;
    out.index = std::int64_t(seed_++);
    out.name = "still";
    out.camera_gain = cfg_.sensor.gain_e_per_dn;
    return true;
  }
  void set_gain_e_per_dn(double g) { cfg_.sensor.gain_e_per_dn = g; }

 private:
  RenderConfig cfg_;
  rrr::Pose pose_{12, -7, 0.03};
  cv::Mat frame_;
  std::vector<cv::Rect> rois_;
  std::uint64_t seed_ = 100;
};

struct Service {
  lcm::LCM lcm{"memq://"};
  std::vector<rrr_msgs::vision_status_t> status;
  StillCamera* cam = nullptr;
  std::unique_ptr<rrr::vision_service::VisionNode> node;
  std::int64_t t_us = 0;
  explicit Service(double starting_gain) {
    lcm.subscribe(rrr::channels::kVisionStatus, &Service::on_status, this);
    auto p = rrr::vision_service::default_sim_params();
    p.source_name = "still";
    p.model.config.detector.gain_e_per_dn = starting_gain;  // rrr-vision: the camera file's
    auto c = std::make_unique<StillCamera>(p.camera.scene);
    cam = c.get();
    node = std::make_unique<rrr::vision_service::VisionNode>(lcm, p, std::move(c));
  }
  void on_status(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::vision_status_t* m) {
    status.push_back(*m);
  }
  void frames(int n) {  // 20 ms apart: a status every 25 frames
    for (int k = 0; k < n; ++k, t_us += 20'000) node->tick(t_us);
    while (lcm.handleTimeout(0) > 0) {
    }
  }
};

double true_gain() { return rrr::vision_service::default_sim_params().camera.scene.sensor.gain_e_per_dn; }

TEST(VisionGain, NoGainGivenTheEstimateIsUsedOnceUsable) {
  Service s(0);
  s.frames(1);
  EXPECT_EQ(s.node->status().gain_source, "estimating");
  EXPECT_EQ(s.node->status().gain_e_per_dn, 0);
  s.frames(59);
  const auto& st = s.node->status();
  EXPECT_EQ(st.gain_source, "measured");
  // Within 3 of its own sigmas (8 bits after 60 frames: about 3.5 %).
  EXPECT_NEAR(st.gain_e_per_dn / true_gain(), 1.0, 3 * st.gain_estimate_rel_sigma);
  EXPECT_EQ(st.gain_e_per_dn, st.gain_estimate_e_per_dn);
  EXPECT_LT(st.gain_estimate_rel_sigma, 0.05);
  EXPECT_EQ(st.gain_estimate_frames, 60);
  // And it goes out on the bus.
  ASSERT_FALSE(s.status.empty());
  EXPECT_EQ(s.status.back().gain_source, "measured");
  EXPECT_GT(s.status.back().gain_estimate_frames, 0);
  std::printf("no gain given: %s %.3f e-/DN (+-%.2f %%) after %lld frames, renderer %.1f\n", st.gain_source.c_str(),
              st.gain_e_per_dn, 100 * st.gain_estimate_rel_sigma, static_cast<long long>(st.gain_estimate_frames),
              true_gain());
}

TEST(VisionGain, AFileGainIsTheStartAndAgreesWithTheEstimate) {
  Service s(true_gain());
  s.frames(1);
  EXPECT_EQ(s.node->status().gain_source, "file");
  EXPECT_EQ(s.node->status().gain_e_per_dn, true_gain());
  s.frames(59);
  EXPECT_EQ(s.node->status().gain_source, "measured");
  EXPECT_EQ(s.node->status().gain_file_e_per_dn, true_gain());
}

TEST(VisionGain, AFileGainFarFromTheEstimateIsReported) {
  Service s(1.3 * true_gain());
  s.frames(60);
  const auto& st = s.node->status();
  EXPECT_EQ(st.gain_source, "disagrees with file");
  EXPECT_EQ(st.gain_e_per_dn, st.gain_estimate_e_per_dn);  // the estimate is what is used
  EXPECT_NEAR(st.gain_e_per_dn / true_gain(), 1.0, 3 * st.gain_estimate_rel_sigma);
  EXPECT_EQ(st.gain_file_e_per_dn, 1.3 * true_gain());
}

TEST(VisionGain, AChangeOfTheCamerasGainRestartsTheEstimate) {
  Service s(0);
  s.frames(60);
  ASSERT_EQ(s.node->status().gain_source, "measured");
  s.cam->set_gain_e_per_dn(0.5 * true_gain());
  s.frames(1);
  EXPECT_EQ(s.node->status().gain_restarts, 1);
  EXPECT_EQ(s.node->status().gain_source, "estimating");
  EXPECT_EQ(s.node->status().gain_estimate_frames, 1);
  EXPECT_EQ(s.node->status().gain_e_per_dn, 0);
  s.frames(59);
  EXPECT_EQ(s.node->status().gain_source, "measured");
  EXPECT_NEAR(s.node->status().gain_e_per_dn / (0.5 * true_gain()), 1.0, 3 * s.node->status().gain_estimate_rel_sigma);
}

}  // namespace

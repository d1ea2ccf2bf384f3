// The vision preview (vision_preview_t on RRR_VISION_PREVIEW): at the rate asked for in lockstep,
// its images decode to the sizes it states, the crops hold the markers, a saturated LED is said,
// a 12-bit sensor's crops are 16-bit, 0 Hz sends none and a rate outside 0..30 Hz is refused.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rrr/vision/renderer.hpp"
#include "rrr/vision_service/preview.hpp"
#include "rrr/vision_service/vision_node.hpp"

namespace {

using rrr::vision::Frame;
using rrr::vision_service::VisionNode;
using rrr::vision_service::VisionNodeParams;
using rrr_msgs::vision_preview_t;

// One rendered frame of the scene, delivered at every tick.
class StillCamera : public rrr::vision::FrameSource {
 public:
  explicit StillCamera(const rrr::vision::RenderConfig& cfg)
      : image_(rrr::vision::render_frame(cfg, rrr::Pose{4.0, -3.0, 0.02}, 11)),
        bits_(cfg.sensor.bit_depth > 8 ? cfg.sensor.bit_depth : 0) {}
  bool next(Frame& out) override {
    out = Frame{};
    out.image = image_;
    out.index = n_++;
    out.sensor_bits = bits_;
    return true;
  }

 private:
  cv::Mat image_;
  int bits_;
  std::int64_t n_ = 0;
};

struct Received {
  std::vector<vision_preview_t> previews;
  std::vector<rrr_msgs::pose_measurement_t> poses;
  void on_preview(const lcm::ReceiveBuffer*, const std::string&, const vision_preview_t* m) {
    previews.push_back(*m);
  }
  void on_pose(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::pose_measurement_t* m) {
    poses.push_back(*m);
  }
};

// Ticks every 10 ms for duration_us of lockstep (no wall clock) and returns what was published.
Received run(VisionNodeParams p, int64_t duration_us) {
  lcm::LCM lcm("memq://");
  EXPECT_TRUE(lcm.good());
  Received rx;
  lcm.subscribe(rrr::channels::kVisionPreview, &Received::on_preview, &rx);
  lcm.subscribe(rrr::channels::kPose, &Received::on_pose, &rx);
  auto cam = std::make_unique<StillCamera>(p.camera.scene);
  {
    VisionNode node(lcm, p, std::move(cam));
    for (int64_t t = 0; t < duration_us; t += 10'000) {
      node.tick(t);
      while (lcm.handleTimeout(0) > 0) {
      }
    }
  }
  return rx;
}

VisionNodeParams params(double preview_hz) {
  VisionNodeParams p = rrr::vision_service::default_sim_params();
  p.preview_hz = preview_hz;
  p.status_channel.clear();
  return p;
}

cv::Mat decode(const std::vector<uint8_t>& bytes) {
  return cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<uint8_t*>(bytes.data())),
                      cv::IMREAD_UNCHANGED);
}

// Every marker found, its crop decoded to the size stated and holding its centroid.
void expect_markers_and_crops(const vision_preview_t& v, int crop_depth) {
  ASSERT_GE(v.n_markers, 3);
  for (int k = 0; k < 3; ++k) {
    const auto& mk = v.markers[k];
    SCOPED_TRACE(k);
    EXPECT_EQ(mk.id, k);
    ASSERT_EQ(mk.found, 1);
    EXPECT_GT(mk.sigma_px, 0);
    EXPECT_GT(mk.blob_width_px, 2);
    EXPECT_GT(mk.peak_dn, 0);
    EXPECT_LE(mk.peak_dn, v.full_scale_dn);
    EXPECT_GE(mk.crop_width, 32);
    EXPECT_GE(mk.cx_px, mk.crop_x);
    EXPECT_LT(mk.cx_px, mk.crop_x + mk.crop_width);
    EXPECT_GE(mk.cy_px, mk.crop_y);
    EXPECT_LT(mk.cy_px, mk.crop_y + mk.crop_height);
    const cv::Mat crop = decode(mk.png);
    ASSERT_FALSE(crop.empty());
    EXPECT_EQ(crop.cols, mk.crop_width);
    EXPECT_EQ(crop.rows, mk.crop_height);
    EXPECT_EQ(crop.depth(), crop_depth);
    // The brightest pixel of the crop is the blob's peak: the crop is about the marker.
    double peak = 0;
    cv::minMaxLoc(crop, nullptr, &peak);
    EXPECT_EQ(static_cast<int>(peak), mk.peak_dn);
  }
}

TEST(VisionPreview, ArrivesAtTheRateWithAFrameAndCropsThatDecode) {
  const Received rx = run(params(4), 2'000'000);
  // 4 Hz over 2 s of 10 ms frames: the frames at 0, 250, ..., 1750 ms, each out at the next tick.
  ASSERT_EQ(rx.previews.size(), 8u);
  ASSERT_EQ(rx.poses.size(), 200u);
  for (size_t i = 0; i < rx.previews.size(); ++i) {
    const vision_preview_t& v = rx.previews[i];
    SCOPED_TRACE(i);
    EXPECT_EQ(v.frame_seq, 1 + 25 * static_cast<int64_t>(i));  // seq of the frame's pose
    EXPECT_EQ(v.utime, rx.poses[static_cast<size_t>(v.frame_seq - 1)].utime);
    EXPECT_EQ(v.pose_status, rrr_msgs::pose_measurement_t::STATUS_OK);
    EXPECT_EQ(v.encode_us, 0);  // lockstep: nothing in the message from the wall clock
  }
  const vision_preview_t& v = rx.previews.back();
  EXPECT_EQ(v.source, "synthetic");
  EXPECT_EQ(v.frame_width, 2048);
  EXPECT_EQ(v.frame_height, 2048);
  EXPECT_EQ(v.sensor_bits, 8);
  EXPECT_EQ(v.full_scale_dn, 255);
  EXPECT_EQ(v.reduction, 4);
  const cv::Mat jpeg = decode(v.jpeg);
  ASSERT_FALSE(jpeg.empty());
  EXPECT_EQ(jpeg.cols, 512);
  EXPECT_EQ(jpeg.rows, 512);
  EXPECT_EQ(jpeg.type(), CV_8UC1);
  EXPECT_EQ(v.n_markers, 3);  // no stray in this scene
  expect_markers_and_crops(v, CV_8U);
  for (const auto& mk : v.markers) EXPECT_EQ(mk.saturated, 0);
}

TEST(VisionPreview, ASaturatedLedIsFlagged) {
  VisionNodeParams p = params(4);
  p.camera.scene.scene.led_flux_e = 3e6;  // ten times the default: the spots' centres at full scale
  const Received rx = run(p, 300'000);
  ASSERT_FALSE(rx.previews.empty());
  const vision_preview_t& v = rx.previews.front();
  ASSERT_GE(v.n_markers, 1);
  int saturated = 0;
  for (const auto& mk : v.markers) {
    if (mk.saturated != 1) continue;
    ++saturated;
    EXPECT_EQ(mk.peak_dn, v.full_scale_dn);
  }
  EXPECT_GE(saturated, 3);
}

TEST(VisionPreview, TwelveBitCropsAreSixteenBitAndTheFrameIsScaledToEight) {
  VisionNodeParams p = params(4);
  p.camera.scene.sensor.bit_depth = 12;
  p.camera.scene.sensor.gain_e_per_dn = 2.5;  // full well near the 12-bit full scale
  p.model.config.detector.gain_e_per_dn = 2.5;
  const Received rx = run(p, 300'000);
  ASSERT_FALSE(rx.previews.empty());
  const vision_preview_t& v = rx.previews.front();
  EXPECT_EQ(v.sensor_bits, 12);
  EXPECT_EQ(v.full_scale_dn, 4095);
  const cv::Mat jpeg = decode(v.jpeg);
  ASSERT_FALSE(jpeg.empty());
  EXPECT_EQ(jpeg.type(), CV_8UC1);
  EXPECT_EQ(jpeg.cols, 512);
  // Scaled by full scale: the LEDs (about 70 % of full well) bright, the background (about 43 of
  // 4095 DN) near 3 of 255, not clipped to 255 nor left at 43.
  double brightest = 0;
  cv::minMaxLoc(jpeg, nullptr, &brightest);
  EXPECT_GT(brightest, 100);
  EXPECT_LT(cv::mean(jpeg)[0], 15);
  expect_markers_and_crops(v, CV_16U);
}

TEST(VisionPreview, ZeroHertzSendsNone) {
  const Received rx = run(params(0), 1'000'000);
  EXPECT_EQ(rx.poses.size(), 100u);
  EXPECT_TRUE(rx.previews.empty());
}

TEST(VisionPreview, ARateOutsideZeroToThirtyHertzIsRefused) {
  lcm::LCM lcm("memq://");
  for (double hz : {-1.0, 30.5, 1000.0}) {
    auto p = params(hz);
    EXPECT_THROW(VisionNode(lcm, p, std::make_unique<StillCamera>(p.camera.scene)), std::invalid_argument) << hz;
  }
}

// The encoder holds its one buffer from submit() to take(): a preview offered meanwhile has no
// room and is dropped (VisionNode counts it), never waited for.
TEST(VisionPreview, TheEncoderGivesNoBufferWhileItHoldsOne) {
  rrr::vision_service::PreviewEncoder enc("test", true);
  rrr::vision_service::PreviewSnapshot* s = enc.slot();
  ASSERT_NE(s, nullptr);
  const cv::Mat frame(64, 64, CV_8UC1, cv::Scalar(40));
  rrr::vision_service::take_snapshot(frame, 0, rrr::vision::Measurement{}, rrr::vision::Detection{}, 5, 6, 0, *s);
  enc.submit();
  EXPECT_EQ(enc.slot(), nullptr);
  EXPECT_TRUE(enc.pending());
  vision_preview_t msg;
  ASSERT_TRUE(enc.take(msg, true));
  EXPECT_EQ(msg.frame_seq, 6);
  EXPECT_EQ(msg.n_markers, 0);
  EXPECT_EQ(decode(msg.jpeg).cols, 64);
  EXPECT_NE(enc.slot(), nullptr);
  EXPECT_FALSE(enc.pending());
}

}  // namespace

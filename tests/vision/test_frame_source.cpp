// Frame sources: image files of each supported format and depth, refused files with reasons,
// the synthetic source.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "rrr/vision/frame_source.hpp"
#include "rrr/vision/pose.hpp"

namespace rrr::vision {
namespace {

class FrameFiles : public ::testing::Test {
 protected:
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "rrr_test_frame_source";
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::string path(const std::string& name) { return (dir / name).string(); }
};

TEST_F(FrameFiles, PngTiffBmpIn8And16BitRoundTrip) {
  const RenderConfig cfg = default_render_config();
  const cv::Rect roi(0, 0, 2048, 2048);
  cv::Mat f8 = render_frame(cfg, {5, 5, 0}, 1);
  RenderConfig c16 = cfg;
  c16.sensor.bit_depth = 16;
  c16.sensor.gain_e_per_dn = c16.sensor.full_well_e / 60000;
  cv::Mat f16 = render_frame(c16, {5, 5, 0}, 1);
  const std::vector<std::pair<std::string, cv::Mat*>> cases = {
      {"a.png", &f8}, {"a.tif", &f8}, {"a.bmp", &f8}, {"b.png", &f16}, {"b.tif", &f16}};
  VisionModel model{true_camera_calibration(cfg), true_stage_calibration(cfg), MeasureConfig{}};
  for (const auto& [name, img] : cases) {
    ASSERT_TRUE(cv::imwrite(path(name), *img)) << name;
    const Frame fr = load_frame_file(path(name), 2048, 2048);
    ASSERT_EQ(fr.reason, "") << name;
    EXPECT_EQ(fr.image.depth(), img->depth()) << name;
    EXPECT_EQ(cv::norm(fr.image, *img, cv::NORM_INF), 0.0) << name;
    MeasureState st;
    EXPECT_EQ(measure_frame(fr.image, model, st).status_text(), "ok") << name;
  }
}

TEST_F(FrameFiles, UnusableFilesComeWithTheirReason) {
  { std::ofstream(path("text.png")) << "not an image"; }
  cv::imwrite(path("small.png"), cv::Mat(100, 200, CV_8U, cv::Scalar(0)));
  cv::imwrite(path("colour.png"), cv::Mat(2048, 2048, CV_8UC3, cv::Scalar(0, 0, 0)));
  EXPECT_EQ(load_frame_file(path("text.png"), 2048, 2048).reason, "not a readable image");
  EXPECT_EQ(load_frame_file(path("none.png"), 2048, 2048).reason, "no such file");
  EXPECT_EQ(load_frame_file(path("small.png"), 2048, 2048).reason, "image is 200x100, expected 2048x2048");
  EXPECT_EQ(load_frame_file(path("colour.png"), 2048, 2048).reason, "not a mono image (3 channels)");
  // The file source goes on past a bad file.
  ImageFileSource src({path("text.png"), path("small.png")}, 2048, 2048);
  Frame f;
  int n = 0;
  while (src.next(f)) {
    EXPECT_FALSE(f.reason.empty());
    ++n;
  }
  EXPECT_EQ(n, 2);
}

TEST(SyntheticSource, RendersTheGivenPosesWithConsecutiveSeeds) {
  const RenderConfig cfg = default_render_config();
  SyntheticSource src(cfg, [](std::int64_t k) { return Pose{double(k), 0, 0}; }, 10, 2);
  Frame a, b, c;
  ASSERT_TRUE(src.next(a));
  ASSERT_TRUE(src.next(b));
  EXPECT_FALSE(src.next(c));
  EXPECT_EQ(cv::norm(a.image, render_frame(cfg, {0, 0, 0}, 10), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(b.image, render_frame(cfg, {1, 0, 0}, 11), cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace rrr::vision

namespace rrr::vision {
namespace {

// A video file through cv::VideoCapture: frames come out mono 8-bit of the written size. The
// codec is lossy, so only the pose is compared, not the pixels.
TEST(VideoSource, ReadsAVideoFileAsMonoFrames) {
  const auto path = (std::filesystem::temp_directory_path() / "rrr_test_video.avi").string();
  const RenderConfig cfg = default_render_config();
  {
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(2048, 2048), false);
    if (!w.isOpened()) GTEST_SKIP() << "no MJPG writer in this OpenCV build";
    for (int k = 0; k < 3; ++k) w.write(render_frame(cfg, {5.0 * k, 0, 0}, std::uint64_t(k)));
  }
  VideoSource src(path, 2048, 2048);
  ASSERT_TRUE(src.is_open());
  VisionModel model{true_camera_calibration(cfg), true_stage_calibration(cfg), MeasureConfig{}};
  Frame f;
  int n = 0;
  MeasureState st;
  while (src.next(f)) {
    ASSERT_EQ(f.reason, "") << f.name;
    EXPECT_EQ(f.image.type(), CV_8UC1);
    const Measurement m = measure_frame(f.image, model, st);
    ASSERT_EQ(m.status_text(), "ok") << f.name;
    EXPECT_NEAR(m.X_stage_platform.x_mm, 5.0 * n, 0.01);  // JPEG artefacts: a few um
    ++n;
  }
  EXPECT_EQ(n, 3);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rrr::vision

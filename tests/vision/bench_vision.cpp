// Per-frame cost of the measurement on 2048 x 2048 frames of the default synthetic scene, in one
// run beside its baseline: whole-frame measurement, tracking mode, and the textbook OpenCV
// pipeline (cv::threshold, cv::connectedComponentsWithStats, intensity moments per blob) on
// the same frames with the same threshold; and the vision preview's costs: the copy the measuring
// thread makes for it, its encoding (off that thread), and the vision service's tick with the
// preview at 0, 4 and 30 Hz (the measuring thread's time per frame, which must not grow). Run with
//   rrr_bench_vision --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <memory>
#include <thread>
#include <unistd.h>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <lcm/lcm-cpp.hpp>

#include "independent_frames.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "rrr/vision_service/preview.hpp"
#include "rrr/vision_service/vision_node.hpp"

namespace {

using namespace rrr::vision;

constexpr rrr::Pose kStill{23.0, -41.0, 0.07};

// The service's scene: the project's renderer, for the preview and tick benchmarks.
struct Scene {
  RenderConfig cfg = default_render_config();
  VisionModel model;
  std::vector<cv::Mat> frames;
  Scene() {
    model.camera = true_camera_calibration(cfg);
    model.stage = true_stage_calibration(cfg);
    model.config.detector.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
    // A static platform seen with independent noise, as the servo loop sees it between moves.
    for (std::uint64_t k = 0; k < 4; ++k) frames.push_back(render_frame(cfg, kStill, 300 + k));
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

// The measured scene: frames from independent_frames.hpp (not the project's renderer), 8- or
// 16-bit, the LEDs where the project's camera sees them at the still pose.
struct IndependentScene {
  VisionModel model;
  std::vector<cv::Mat> frames;
  explicit IndependentScene(int bits) {
    RenderConfig cfg = default_render_config();
    cfg.sensor.bit_depth = bits;
    const testing::IndependentSensor sensor = testing::at_bit_depth(testing::IndependentSensor{}, bits);
    model.camera = true_camera_calibration(cfg);
    model.stage = true_stage_calibration(cfg);
    model.config.detector.gain_e_per_dn = sensor.gain_e_per_dn;
    model.config.detector.sensor_bits = bits;
    const auto centres = marker_image_truth(cfg, kStill);
    for (std::uint64_t k = 0; k < 4; ++k)
      frames.push_back(testing::independent_frame(sensor, centres, model.camera.image_width, model.camera.image_height, 900 + k));
  }
};

const IndependentScene& independent(int bits) {
  static const IndependentScene s8(8), s16(16);
  return bits == 8 ? s8 : s16;
}

// range(0): bits; range(1): 1 vector scan (Highway, the default), 0 the scalar one.
void BM_WholeFrameMeasurement(benchmark::State& state) {
  const IndependentScene& s = independent(static_cast<int>(state.range(0)));
  VisionModel model = s.model;
  model.config.detector.vector_scan = state.range(1) != 0;
  MeasureState ms;
  size_t k = 0;
  for (auto _ : state) {
    const Measurement m = measure_frame(s.frames[k++ % s.frames.size()], model, ms, false);
    if (m.status != MeasureStatus::ok) state.SkipWithError("measurement failed");
    benchmark::DoNotOptimize(m.X_stage_platform);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(s.frames[0].total() * s.frames[0].elemSize()));
}
BENCHMARK(BM_WholeFrameMeasurement)->ArgsProduct({{8, 16}, {1, 0}})->Unit(benchmark::kMicrosecond);

void BM_TrackingMeasurement(benchmark::State& state) {
  const IndependentScene& s = independent(static_cast<int>(state.range(0)));
  VisionModel model = s.model;
  model.config.detector.vector_scan = state.range(1) != 0;
  MeasureState ms;
  measure_frame(s.frames[0], model, ms, true);
  size_t k = 1;
  for (auto _ : state) {
    const Measurement m = measure_frame(s.frames[k++ % s.frames.size()], model, ms, true);
    if (m.status != MeasureStatus::ok || !m.tracked) state.SkipWithError("tracking failed");
    benchmark::DoNotOptimize(m.X_stage_platform);
  }
}
BENCHMARK(BM_TrackingMeasurement)->ArgsProduct({{8, 16}, {1, 0}})->Unit(benchmark::kMicrosecond);

// The baseline: what the paper's pipeline looks like written with OpenCV's building blocks.
template <typename T>
int opencv_pipeline(const cv::Mat& f, double thr, double bg, cv::Mat& bin, cv::Mat& labels, cv::Mat& stats,
                    cv::Mat& centroids, double& sum_u) {
  cv::threshold(f, bin, thr, 255, cv::THRESH_BINARY);
  if (bin.depth() != CV_8U) bin.convertTo(bin, CV_8U);
  const int n = cv::connectedComponentsWithStats(bin, labels, stats, centroids, 8, CV_32S);
  int found = 0;
  for (int c = 1; c < n; ++c) {
    const int area = stats.at<int>(c, cv::CC_STAT_AREA);
    if (area < 12 || area > 2500) continue;
    const int x0 = stats.at<int>(c, cv::CC_STAT_LEFT), y0 = stats.at<int>(c, cv::CC_STAT_TOP);
    const int w = stats.at<int>(c, cv::CC_STAT_WIDTH), h = stats.at<int>(c, cv::CC_STAT_HEIGHT);
    double m0 = 0, mu = 0, mv = 0;
    for (int y = y0; y < y0 + h; ++y) {
      const int* lab = labels.ptr<int>(y);
      const T* px = f.ptr<T>(y);
      for (int x = x0; x < x0 + w; ++x)
        if (lab[x] == c) {
          const double v = px[x] - bg;
          m0 += v;
          mu += v * x;
          mv += v * y;
        }
    }
    sum_u += mu / m0 + mv / m0;
    ++found;
  }
  return found;
}

void BM_OpenCvBaseline(benchmark::State& state) {
  const IndependentScene& s = independent(static_cast<int>(state.range(0)));
  MeasureState ms;
  const double thr = measure_frame(s.frames[0], s.model, ms, false).threshold_dn;
  const double bg = ms.background_dn;
  cv::Mat bin, labels, stats, centroids;
  size_t k = 0;
  for (auto _ : state) {
    const cv::Mat& f = s.frames[k++ % s.frames.size()];
    double sum_u = 0;
    const int found = f.depth() == CV_8U ? opencv_pipeline<std::uint8_t>(f, thr, bg, bin, labels, stats, centroids, sum_u)
                                         : opencv_pipeline<std::uint16_t>(f, thr, bg, bin, labels, stats, centroids, sum_u);
    if (found != 3) state.SkipWithError("baseline did not find three blobs");
    benchmark::DoNotOptimize(sum_u);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(s.frames[0].total() * s.frames[0].elemSize()));
}
BENCHMARK(BM_OpenCvBaseline)->Arg(8)->Arg(16)->Unit(benchmark::kMicrosecond);

// The floor: one read of every range(1)-th row of the frame (sum of its pixels, vectorised by
// the compiler): 4 is the coarse scan's stride, 1 the whole frame.
template <typename T>
std::uint64_t sum_rows(const cv::Mat& f, int stride) {
  std::uint64_t acc = 0;
  for (int y = 0; y < f.rows; y += stride) {
    const T* p = f.ptr<T>(y);
    std::uint32_t r = 0;
    for (int x = 0; x < f.cols; ++x) r += p[x];
    acc += r;
  }
  return acc;
}

void BM_ReadRows(benchmark::State& state) {
  const IndependentScene& s = independent(static_cast<int>(state.range(0)));
  const int stride = static_cast<int>(state.range(1));
  size_t k = 0;
  for (auto _ : state) {
    const cv::Mat& f = s.frames[k++ % s.frames.size()];
    benchmark::DoNotOptimize(f.depth() == CV_8U ? sum_rows<std::uint8_t>(f, stride) : sum_rows<std::uint16_t>(f, stride));
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(s.frames[0].total() * s.frames[0].elemSize()) / stride);
}
BENCHMARK(BM_ReadRows)->ArgsProduct({{8, 16}, {1, 4}})->Unit(benchmark::kMicrosecond);

// The preview's copy on the measuring thread (every 4th row, three crops), once per preview.
void BM_PreviewSnapshot(benchmark::State& state) {
  const Scene& s = scene();
  MeasureState ms;
  const Measurement m = measure_frame(s.frames[0], s.model, ms, false);
  rrr::vision_service::PreviewSnapshot snap;
  for (auto _ : state) {
    rrr::vision_service::take_snapshot(s.frames[0], 0, m, ms.detection, 1, 1, 0, snap);
    benchmark::DoNotOptimize(snap.rows.data);
  }
}
BENCHMARK(BM_PreviewSnapshot)->Unit(benchmark::kMicrosecond);

// Its encoding on the encoder thread: 512 x 512 JPEG, three PNG crops.
void BM_PreviewEncode(benchmark::State& state) {
  const Scene& s = scene();
  MeasureState ms;
  const Measurement m = measure_frame(s.frames[0], s.model, ms, false);
  rrr::vision_service::PreviewSnapshot snap;
  rrr::vision_service::take_snapshot(s.frames[0], 0, m, ms.detection, 1, 1, 0, snap);
  rrr_msgs::vision_preview_t msg;
  for (auto _ : state) {
    rrr::vision_service::encode_preview(snap, "synthetic", msg);
    benchmark::DoNotOptimize(msg.jpeg.data());
  }
  state.counters["jpeg_bytes"] = static_cast<double>(msg.jpeg_size);
  state.counters["message_bytes"] = static_cast<double>(msg.getEncodedSize());
}
BENCHMARK(BM_PreviewEncode)->Unit(benchmark::kMicrosecond);

// One frame after another, as fast as the source gives them.
class BenchCamera : public FrameSource {
 public:
  bool next(Frame& out) override {
    out = Frame{};
    out.image = scene().frames[n_++ % scene().frames.size()];
    return true;
  }

 private:
  size_t n_ = 0;
};

// The poses' processing_us (frame delivered to pose published, the service's pose latency).
struct PoseLatencies {
  std::vector<double> us;
  void on_pose(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::pose_measurement_t* m) {
    us.push_back(static_cast<double>(m->processing_us));
  }
  double quantile(double q) {
    if (us.empty()) return 0;
    std::sort(us.begin(), us.end());
    return us[static_cast<size_t>(q * static_cast<double>(us.size() - 1))];
  }
};

// The vision service's tick (tracking measurement, pose out, then the preview's copy at its rate)
// in real-time mode, frames 10 ms apart on the node's clock, the preview at range(0) Hz encoded
// meanwhile on its thread. range(1) 1: paced, the frames also 10 ms apart in real time (a 100 fps
// camera; the wait is not timed), so the encoder runs at the preview rate; 0: back to back, the
// encoder then busy all the time beside the measuring thread (its worst case).
void BM_VisionTickWithPreview(benchmark::State& state) {
  const Scene& s = scene();
  lcm::LCM lcm("memq://");
  PoseLatencies lat;
  lcm.subscribe(rrr::channels::kPose, &PoseLatencies::on_pose, &lat);
  auto p = rrr::vision_service::default_sim_params();
  p.model = s.model;
  p.wall_clock_us = [] {
    using namespace std::chrono;
    return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
  };
  p.status_channel.clear();
  p.preview_hz = static_cast<double>(state.range(0));
  const bool paced = state.range(1) != 0;
  rrr::vision_service::VisionNode node(lcm, p, std::make_unique<BenchCamera>());
  int64_t t_us = 0;
  for (auto _ : state) {
    node.tick(t_us += 10'000);
    if (paced) {
      state.PauseTiming();
      while (lcm.handleTimeout(0) > 0) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      state.ResumeTiming();
    } else {
      while (lcm.handleTimeout(0) > 0) {
      }
    }
  }
  if (node.last().status != MeasureStatus::ok) state.SkipWithError("measurement failed");
  state.counters["previews"] = static_cast<double>(node.previews_sent());
  state.counters["dropped"] = static_cast<double>(node.previews_dropped());
  state.counters["pose_us_median"] = lat.quantile(0.5);
  state.counters["pose_us_p99"] = lat.quantile(0.99);
}
BENCHMARK(BM_VisionTickWithPreview)
    ->ArgsProduct({{0, 4, 30}, {1}})
    ->Iterations(300)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_VisionTickWithPreview)->ArgsProduct({{0, 4, 30}, {0}})->Unit(benchmark::kMicrosecond);

// The console's lines, then the ratios of the medians (or of the single runs without
// repetitions): the OpenCV pipeline over the whole-frame measurement, per bit depth, and the
// measurement's own figures against the targets.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  // Colours only on a terminal (a reporter of one's own does not read --benchmark_color).
  RatioReporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_ColorTabular : OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (r.run_type == Run::RT_Iteration && r.repetitions > 1) continue;
      if (r.run_type == Run::RT_Aggregate && !median) continue;
      us_[r.run_name.str()] = r.GetAdjustedRealTime();  // microseconds: every benchmark's unit
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    for (const char* bits : {"8", "16"}) {
      const double whole = find("BM_WholeFrameMeasurement/" + std::string(bits) + "/1");
      const double whole_scalar = find("BM_WholeFrameMeasurement/" + std::string(bits) + "/0");
      const double track = find("BM_TrackingMeasurement/" + std::string(bits) + "/1");
      const double cv = find("BM_OpenCvBaseline/" + std::string(bits));
      if (whole > 0 && cv > 0)
        std::printf("%s-bit: whole frame %.1f us (target <= 150), tracking %.2f us (target <= 15), OpenCV %.0f us: "
                    "OpenCV / whole frame = %.1f x (target >= 40)",
                    bits, whole, track, cv, cv / whole);
      if (whole > 0 && whole_scalar > 0) std::printf(", scalar / vector = %.2f x", whole_scalar / whole);
      if (whole > 0 && cv > 0) std::printf("\n");
    }
  }

 private:
  double find(const std::string& name) const {
    const auto it = us_.find(name);
    return it == us_.end() ? 0 : it->second;
  }
  std::map<std::string, double> us_;
};

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core, for the baseline as for ours
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}

// Per-frame cost of the measurement on 2048 x 2048 frames of the default synthetic scene, in one
// run beside its baseline: whole-frame measurement, tracking mode, and the textbook OpenCV
// pipeline (cv::threshold, cv::connectedComponentsWithStats, intensity moments per blob) on
// the same frames with the same threshold. Run with
//   rrr_bench_vision --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"

namespace {

using namespace rrr::vision;

struct Scene {
  RenderConfig cfg = default_render_config();
  VisionModel model;
  std::vector<cv::Mat> frames;
  Scene() {
    model.camera = true_camera_calibration(cfg);
    model.stage = true_stage_calibration(cfg);
    model.config.detector.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
    // A static platform seen with independent noise, as the servo loop sees it between moves.
    for (std::uint64_t k = 0; k < 4; ++k) frames.push_back(render_frame(cfg, {23.0, -41.0, 0.07}, 300 + k));
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

void BM_WholeFrameMeasurement(benchmark::State& state) {
  const Scene& s = scene();
  MeasureState ms;
  size_t k = 0;
  for (auto _ : state) {
    const Measurement m = measure_frame(s.frames[k++ % s.frames.size()], s.model, ms, false);
    if (m.status != MeasureStatus::ok) state.SkipWithError("measurement failed");
    benchmark::DoNotOptimize(m.X_stage_platform);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * 2048 * 2048);
}
BENCHMARK(BM_WholeFrameMeasurement)->Unit(benchmark::kMicrosecond);

void BM_TrackingMeasurement(benchmark::State& state) {
  const Scene& s = scene();
  MeasureState ms;
  measure_frame(s.frames[0], s.model, ms, true);
  size_t k = 1;
  for (auto _ : state) {
    const Measurement m = measure_frame(s.frames[k++ % s.frames.size()], s.model, ms, true);
    if (m.status != MeasureStatus::ok || !m.tracked) state.SkipWithError("tracking failed");
    benchmark::DoNotOptimize(m.X_stage_platform);
  }
}
BENCHMARK(BM_TrackingMeasurement)->Unit(benchmark::kMicrosecond);

// The baseline: what the paper's pipeline looks like written with OpenCV's building blocks.
void BM_OpenCvBaseline(benchmark::State& state) {
  const Scene& s = scene();
  MeasureState ms;
  const double thr = measure_frame(s.frames[0], s.model, ms, false).threshold_dn;
  const double bg = ms.background_dn;
  cv::Mat bin, labels, stats, centroids;
  size_t k = 0;
  for (auto _ : state) {
    const cv::Mat& f = s.frames[k++ % s.frames.size()];
    cv::threshold(f, bin, thr, 255, cv::THRESH_BINARY);
    const int n = cv::connectedComponentsWithStats(bin, labels, stats, centroids, 8, CV_32S);
    int found = 0;
    double sum_u = 0;
    for (int c = 1; c < n; ++c) {
      const int area = stats.at<int>(c, cv::CC_STAT_AREA);
      if (area < 12 || area > 2500) continue;
      const int x0 = stats.at<int>(c, cv::CC_STAT_LEFT), y0 = stats.at<int>(c, cv::CC_STAT_TOP);
      const int w = stats.at<int>(c, cv::CC_STAT_WIDTH), h = stats.at<int>(c, cv::CC_STAT_HEIGHT);
      double m0 = 0, mu = 0, mv = 0;
      for (int y = y0; y < y0 + h; ++y) {
        const int* lab = labels.ptr<int>(y);
        const std::uint8_t* px = f.ptr<std::uint8_t>(y);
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
    if (found != 3) state.SkipWithError("baseline did not find three blobs");
    benchmark::DoNotOptimize(sum_u);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * 2048 * 2048);
}
BENCHMARK(BM_OpenCvBaseline)->Unit(benchmark::kMicrosecond);

// The floor: one read of the frame (sum of all pixels, vectorised).
void BM_ReadFrameOnce(benchmark::State& state) {
  const Scene& s = scene();
  size_t k = 0;
  for (auto _ : state) {
    const cv::Mat& f = s.frames[k++ % s.frames.size()];
    std::uint64_t acc = 0;
    for (int y = 0; y < f.rows; ++y) {
      const std::uint8_t* p = f.ptr<std::uint8_t>(y);
      std::uint32_t r = 0;
      for (int x = 0; x < f.cols; ++x) r += p[x];
      acc += r;
    }
    benchmark::DoNotOptimize(acc);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * 2048 * 2048);
}
BENCHMARK(BM_ReadFrameOnce)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core, for the baseline as for ours
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

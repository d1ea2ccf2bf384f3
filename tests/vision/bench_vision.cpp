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
#include <memory>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <lcm/lcm-cpp.hpp>

#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "rrr/vision_service/preview.hpp"
#include "rrr/vision_service/vision_node.hpp"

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

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core, for the baseline as for ours
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

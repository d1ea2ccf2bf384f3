// From a camera buffer's arrival to the pose message, through AravisSource, on Aravis'
// in-process Fake camera at 2048 x 2048 (Mono8 and Mono16, 30 and 100 fps), beside the
// measurement alone on the same frames in the same run. The fake's fill callback copies a
// pre-rendered LED-plate frame (memcpy), so rendering does not count. Reported per frame:
//   arrival_to_pose: from the buffer's stamp (the fake stamps the host's real-time clock when
//                    it starts filling; a GigE stream stamps the leader's receipt) to the
//                    message published (LCM, memq://, as the service publishes it), median and
//                    p99, us
//   filled_to_pose:  from the end of the fake's fill (its memcpy done, the buffer about to be
//                    handed to the stream) to the message published: Aravis' hand-over, the pop
//                    and the measurement, median and p99, us
//   pop_to_pose:     from next() returning (the pop) to the message published, median and p99, us
//   cpu_process / cpu_thread: CPU time per frame of the whole process (Aravis' threads and the
//                    fill's memcpy included) and of the calling thread alone, us
// Run with  rrr_bench_aravis --benchmark_counters_tabular=true
// GigEVision and USB3Vision are disabled: nothing here touches a network.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <vector>

#include <arv.h>
#include <benchmark/benchmark.h>
#include <lcm/lcm-cpp.hpp>

#include "led_plate.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/vision/aravis_source.hpp"
#include "rrr/vision_service/vision_node.hpp"

namespace {

// Where the poses go, as the service publishes them (in-process: no network).
lcm::LCM& bus() {
  static lcm::LCM lcm("memq://");
  return lcm;
}

using namespace rrr::vision;

test::LedPlate& plate(int bits) {
  static test::LedPlate p8(8, 4), p16(16, 4);
  return bits == 16 ? p16 : p8;
}

double cpu_us(clockid_t c) {
  timespec t{};
  clock_gettime(c, &t);
  return double(t.tv_sec) * 1e6 + double(t.tv_nsec) * 1e-3;
}
double steady_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void report(benchmark::State& state, const char* name, std::vector<double>& v) {
  if (v.empty()) return;
  std::sort(v.begin(), v.end());
  state.counters[std::string(name) + "_med_us"] = v[v.size() / 2];
  state.counters[std::string(name) + "_p99_us"] = v[std::min(v.size() - 1, size_t(double(v.size()) * 0.99))];
}

// range(0): bits (8, 16); range(1): frames per second.
void BM_AravisArrivalToPose(benchmark::State& state) {
  arv_disable_interface("GigEVision");
  arv_disable_interface("USB3Vision");
  arv_enable_interface("Fake");
  const int bits = int(state.range(0));
  test::LedPlate& p = plate(bits);
  AcquisitionSettings s;
  s.pixel_format = bits == 16 ? "Mono16" : "Mono8";
  s.roi = SensorRoi{0, 0, 2048, 2048};
  s.frame_rate_hz = double(state.range(1));
  AravisSource src("Fake_1", s, test::in_process_fill(p));
  Frame f;
  MeasureState ms;
  for (int k = 0; k < 5; ++k)  // warm up: first whole-frame find, then tracking
    if (src.next(f)) measure_frame(f.image, p.model, ms, true);
  std::vector<double> arrival, filled, pop;
  arrival.reserve(size_t(state.max_iterations));
  filled.reserve(size_t(state.max_iterations));
  pop.reserve(size_t(state.max_iterations));
  std::int64_t seq = 0;
  const double cpu_p0 = cpu_us(CLOCK_PROCESS_CPUTIME_ID), cpu_t0 = cpu_us(CLOCK_THREAD_CPUTIME_ID);
  const auto before = *src.status();
  for (auto _ : state) {
    if (!src.next(f)) {
      state.SkipWithError("no frame");
      break;
    }
    const double t_pop = steady_us();
    const std::int64_t filled_us = p.filled_wall_us.load();  // this frame's: the consumer keeps up
    const Measurement m = measure_frame(f.image, p.model, ms, true);
    const std::int64_t now_us = rrr::runtime::wall_clock_us();
    const auto msg = rrr::vision_service::to_message(m, *f.capture_wall_us, ++seq, now_us - *f.capture_wall_us);
    bus().publish(rrr::channels::kPose, &msg);
    const double t_done = steady_us();
    if (m.status != MeasureStatus::ok) state.SkipWithError("measurement failed");
    const std::int64_t done_us = rrr::runtime::wall_clock_us();
    arrival.push_back(double(done_us - *f.capture_wall_us));
    filled.push_back(double(done_us - filled_us));
    pop.push_back(t_done - t_pop);
  }
  const double n = double(state.iterations());
  state.counters["cpu_process_us"] = (cpu_us(CLOCK_PROCESS_CPUTIME_ID) - cpu_p0) / n;
  state.counters["cpu_thread_us"] = (cpu_us(CLOCK_THREAD_CPUTIME_ID) - cpu_t0) / n;
  const auto after = *src.status();
  state.counters["underruns"] = double(after.underruns - before.underruns);
  state.counters["incomplete"] = double(after.frames_incomplete - before.frames_incomplete);
  report(state, "arrival_to_pose", arrival);
  report(state, "filled_to_pose", filled);
  report(state, "pop_to_pose", pop);
}
BENCHMARK(BM_AravisArrivalToPose)
    ->Args({8, 30})->Args({8, 100})->Args({16, 30})->Args({16, 100})
    ->Iterations(200)->UseRealTime()->Unit(benchmark::kMillisecond);

// The source alone: CPU of the calling thread per frame for next() and nothing else (the
// blocking wait and its wake-up included), beside what the measurement adds.
void BM_AravisNextOnly(benchmark::State& state) {
  arv_disable_interface("GigEVision");
  arv_disable_interface("USB3Vision");
  arv_enable_interface("Fake");
  test::LedPlate& p = plate(8);
  AcquisitionSettings s;
  s.pixel_format = "Mono8";
  s.roi = SensorRoi{0, 0, 2048, 2048};
  s.frame_rate_hz = double(state.range(0));
  AravisSource src("Fake_1", s, test::in_process_fill(p));
  Frame f;
  for (int k = 0; k < 3; ++k) src.next(f);
  const double cpu_p0 = cpu_us(CLOCK_PROCESS_CPUTIME_ID), cpu_t0 = cpu_us(CLOCK_THREAD_CPUTIME_ID);
  for (auto _ : state) {
    if (!src.next(f)) {
      state.SkipWithError("no frame");
      break;
    }
    benchmark::DoNotOptimize(f.image.data);
  }
  const double n = double(state.iterations());
  state.counters["cpu_process_us"] = (cpu_us(CLOCK_PROCESS_CPUTIME_ID) - cpu_p0) / n;
  state.counters["cpu_thread_us"] = (cpu_us(CLOCK_THREAD_CPUTIME_ID) - cpu_t0) / n;
}
BENCHMARK(BM_AravisNextOnly)->Arg(30)->Arg(100)->Iterations(200)->UseRealTime()->Unit(benchmark::kMillisecond);

// The baseline: the same frames measured (tracking, as the service runs) and the message built,
// with no camera in between.
void BM_MeasureAlone(benchmark::State& state) {
  const int bits = int(state.range(0));
  test::LedPlate& p = plate(bits);
  MeasureState ms;
  for (int k = 0; k < 5; ++k) measure_frame(p.frames[size_t(k) % p.frames.size()], p.model, ms, true);
  std::vector<double> t;
  t.reserve(size_t(state.max_iterations));
  std::int64_t seq = 0;
  size_t k = 0;
  const double cpu_t0 = cpu_us(CLOCK_THREAD_CPUTIME_ID);
  for (auto _ : state) {
    const double t0 = steady_us();
    const Measurement m = measure_frame(p.frames[k++ % p.frames.size()], p.model, ms, true);
    const std::int64_t now_us = rrr::runtime::wall_clock_us();
    const auto msg = rrr::vision_service::to_message(m, now_us, ++seq, 0);
    bus().publish(rrr::channels::kPose, &msg);
    t.push_back(steady_us() - t0);
    if (m.status != MeasureStatus::ok) state.SkipWithError("measurement failed");
  }
  state.counters["cpu_thread_us"] = (cpu_us(CLOCK_THREAD_CPUTIME_ID) - cpu_t0) / double(state.iterations());
  report(state, "measure", t);
}
BENCHMARK(BM_MeasureAlone)->Arg(8)->Arg(16)->Iterations(200)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

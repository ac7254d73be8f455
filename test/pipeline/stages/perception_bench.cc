// One benchmark per perception stage and one for the whole chain, on a synthetic HDL-64E-sized scan (64 x 2048,
// road with kerbs and a box, vehicle frame; the mount stage also in the sensor frame, where it estimates and levels).
// Real figures: run by hand on a Release build, e.g. `perception_bench --benchmark_repetitions=3`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <string_view>
#include <vector>

#include "pipeline/stages/deskew.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/stages/synthetic_scene.h"

namespace drivable::pipeline {
namespace {

struct Setup {
  test::SceneParams params;
  std::vector<float> elevations = test::hdl64_like_elevations();
  config::Config config;
  drivers::ImageGeometry geometry;
  std::unique_ptr<test::SceneFrame> scene = std::make_unique<test::SceneFrame>();
  StageList stages;

  explicit Setup(bool vehicle_frame) {
    params.vehicle_frame = vehicle_frame;
    config = test::make_test_config(params);
    geometry = test::make_test_geometry(elevations, params.cols);
    test::make_scene_frame(config, params, elevations, *scene);
    stages = make_perception_stages(config, geometry);
    run_stages(stages, scene->frame);  // every buffer holds a realistic input for the next stage
  }
};

Setup& vehicle_setup() {
  static Setup s(true);
  return s;
}

Stage& stage_named(StageList& stages, std::string_view name) {
  for (auto& st : stages)
    if (st->name() == name) return *st;
  std::abort();  // a stage this benchmark names is not in the chain
}

void run_stage(benchmark::State& state, std::string_view name) {
  Setup& s = vehicle_setup();
  Stage& stage = stage_named(s.stages, name);
  for (auto _ : state) {
    stage.process(s.scene->frame);
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::string(stage.name()));
}

void BM_Mount(benchmark::State& st) { run_stage(st, "mount"); }
void BM_Elevation(benchmark::State& st) { run_stage(st, "elevation"); }
void BM_Ground(benchmark::State& st) { run_stage(st, "ground"); }
void BM_Road(benchmark::State& st) { run_stage(st, "road"); }
void BM_Reachable(benchmark::State& st) { run_stage(st, "reachable"); }
void BM_Fusion(benchmark::State& st) { run_stage(st, "fusion"); }
void BM_Grid(benchmark::State& st) { run_stage(st, "grid"); }

// Motion compensation of the whole scan (the synthetic frame has no poses, so the chain's deskew stage is idle):
// a vehicle at 10 m/s yawing 0.3 rad/s over the 0.1 s rotation; the image is restored outside the timing.
void BM_Deskew(benchmark::State& state) {
  Setup& s = vehicle_setup();
  const drivers::RangeImage pristine = s.scene->frame.scan.image;
  drivers::RangeImage image = pristine;
  MotionSamples motion;
  std::vector<ColumnMotion> columns(static_cast<std::size_t>(image.cols));
  sample_motion(
      [](int64_t t) {
        const double sec = static_cast<double>(t) * 1e-9;
        return EgoPose{t, 10.0 * sec, 0.0, 0.0, 0.0, 0.0, 0.3 * sec, true};
      },
      0, 100'000'000, motion);
  for (auto _ : state) {
    deskew_image(motion, motion.pose[0], 0, image, columns);
    benchmark::ClobberMemory();
    state.PauseTiming();
    std::copy(pristine.x.begin(), pristine.x.end(), image.x.begin());
    std::copy(pristine.y.begin(), pristine.y.end(), image.y.begin());
    std::copy(pristine.z.begin(), pristine.z.end(), image.z.begin());
    state.ResumeTiming();
  }
}

void BM_MountEstimateAndLevel(benchmark::State& state) {
  static Setup s(false);
  Stage& stage = stage_named(s.stages, "mount");
  for (auto _ : state) {
    stage.process(s.scene->frame);
    benchmark::ClobberMemory();
  }
}

// The whole chain; also reports the 99th percentile of the per-scan time (milliseconds).
void BM_WholeChain(benchmark::State& state) {
  Setup& s = vehicle_setup();
  std::vector<double> times;
  times.reserve(100000);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    run_stages(s.stages, s.scene->frame);
    benchmark::ClobberMemory();
    if (times.size() < times.capacity()) {
      times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    state.counters["p50_ms"] = times[times.size() / 2];
    state.counters["p99_ms"] = times[std::min(times.size() - 1, times.size() * 99 / 100)];
  }
}

BENCHMARK(BM_Deskew)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Mount)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MountEstimateAndLevel)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Elevation)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Ground)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Road)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Reachable)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Fusion)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Grid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WholeChain)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace drivable::pipeline

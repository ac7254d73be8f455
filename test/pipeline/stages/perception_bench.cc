// One benchmark per perception stage and one for the whole chain, on a synthetic HDL-64E-sized scan (64 x 2048,
// road with kerbs and a box, vehicle frame; the mount stage also in the sensor frame, where it estimates and levels),
// and the same on simulated rotations of a real scene (BM_Sim*: urban-curbs, HDL-64E S2, rendered in-process as
// `drivable-sim` renders it, with the poses of `drivable-eval --sim`, so the deskew stage moves the scan). The
// simulated frames are much heavier than the synthetic scan: walls, cars, poles and kerbs in every direction.
// Real figures: run by hand on a Release build, e.g. `perception_bench --benchmark_repetitions=3`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <string_view>
#include <vector>

#include "pipeline/stages/deskew.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/stages/sim_scan_sequence.h"
#include "test/pipeline/stages/synthetic_scene.h"
#include "test/support/iteration_times.h"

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

// One stage on a frame whose every buffer holds that stage's input (the chain ran on it once).
void run_stage_on(benchmark::State& state, StageList& stages, Frame& frame, std::string_view name) {
  Stage& stage = stage_named(stages, name);
  for (auto _ : state) {
    stage.process(frame);
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::string(stage.name()));
}

void run_stage(benchmark::State& state, std::string_view name) {
  Setup& s = vehicle_setup();
  run_stage_on(state, s.stages, s.scene->frame, name);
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
  test::IterationTimes times;
  for (auto _ : state) {
    times.time([&] {
      run_stages(s.stages, s.scene->frame);
      benchmark::ClobberMemory();
    });
  }
  times.report(state);
}

// ---- simulated urban-curbs rotations (HDL-64E S2, vehicle frame, moving vehicle)

struct SimSetup {
  static constexpr int kRotations = 3;  // as the callgrind runs of docs/perception.md (drivable-eval --sim D3)
  test::SimScanSequence seq = test::render_scan_sequence("urban-curbs", "hdl64e-s2", kRotations);
  StageList stages = make_perception_stages(seq.config, seq.geometry);
  std::unique_ptr<Frame> frame = std::make_unique<Frame>();
  std::vector<std::size_t> scored;  // indices of whole rotations in seq.scans
  std::size_t last = 0;             // the rotation the per-stage benchmarks run on

  SimSetup() {
    frame->allocate(seq.config, seq.geometry.rows, seq.geometry.cols, 1);
    for (std::size_t k = 0; k < seq.scans.size(); ++k)
      if (seq.scans[k].scored) scored.push_back(k);
    if (scored.empty()) std::abort();  // the render produced no whole rotation
    last = scored.back();
    // The chain over every scan up to the last whole rotation, in order: the stages' state (fusion history, caches)
    // and every buffer of the frame are then those of a running drive.
    for (std::size_t k = 0; k <= last; ++k) {
      seq.load(k, *frame);
      run_stages(stages, *frame);
    }
  }
};

SimSetup& sim_setup() {
  static SimSetup s;
  return s;
}

void run_sim_stage(benchmark::State& state, std::string_view name) {
  SimSetup& s = sim_setup();
  run_stage_on(state, s.stages, *s.frame, name);
}

void BM_SimMount(benchmark::State& st) { run_sim_stage(st, "mount"); }
void BM_SimElevation(benchmark::State& st) { run_sim_stage(st, "elevation"); }
void BM_SimGround(benchmark::State& st) { run_sim_stage(st, "ground"); }
void BM_SimRoad(benchmark::State& st) { run_sim_stage(st, "road"); }
void BM_SimReachable(benchmark::State& st) { run_sim_stage(st, "reachable"); }
// The fusion moves the last drivable area by the ego motion since the previous call: the frame's pose alternates
// between those of the last two rotations, so every call moves it by one rotation's drive (as in the chain).
void BM_SimFusion(benchmark::State& state) {
  SimSetup& s = sim_setup();
  Stage& stage = stage_named(s.stages, "fusion");
  const EgoPose poses[2] = {s.seq.scans[s.scored[s.scored.size() > 1 ? s.scored.size() - 2 : 0]].pose,
                            s.seq.scans[s.last].pose};
  std::size_t k = 0;
  for (auto _ : state) {
    s.frame->pose = poses[k ^= 1];
    stage.process(*s.frame);
    benchmark::ClobberMemory();
  }
  s.frame->pose = poses[1];
}
void BM_SimGrid(benchmark::State& st) { run_sim_stage(st, "grid"); }

// The deskew stage moves the scan in place: the rotation as decoded is restored outside the timing.
void BM_SimDeskew(benchmark::State& state) {
  SimSetup& s = sim_setup();
  Stage& stage = stage_named(s.stages, "deskew");
  for (auto _ : state) {
    state.PauseTiming();
    s.seq.load(s.last, *s.frame);
    state.ResumeTiming();
    stage.process(*s.frame);
    benchmark::ClobberMemory();
  }
}

// The whole chain over the simulated rotations in turn (each loaded outside the timing); p50 / p99 per rotation, ms.
void BM_SimWholeChain(benchmark::State& state) {
  SimSetup& s = sim_setup();
  test::IterationTimes times;
  std::size_t next = 0;
  const auto load_next = [&] {
    s.seq.load(s.scored[next], *s.frame);
    next = (next + 1) % s.scored.size();
  };
  for (auto _ : state) {
    times.time_after(state, load_next, [&] {
      run_stages(s.stages, *s.frame);
      benchmark::ClobberMemory();
    });
  }
  times.report(state);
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
BENCHMARK(BM_SimDeskew)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimMount)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimElevation)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimGround)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimRoad)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimReachable)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimFusion)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimGrid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimWholeChain)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace drivable::pipeline

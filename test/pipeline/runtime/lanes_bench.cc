// The perception chain on one lane vs two (stage_lanes.h: reachable beside road on a second thread), and the cost of
// one hand-off to the lane. On the synthetic HDL-64E-sized scan of test/pipeline/stages/synthetic_scene.h and on
// simulated urban-curbs HDL-64E S2 rotations rendered in-process (test/pipeline/stages/sim_scan_sequence.h).
// Argument 1 = one lane (the stages in order), 2 = two lanes. Real figures: by hand on a Release build, e.g.
// `lanes_bench --benchmark_repetitions=3`; the two lanes need the second core free.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <vector>

#include "pipeline/runtime/stage_lanes.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/stages/sim_scan_sequence.h"
#include "test/pipeline/stages/synthetic_scene.h"
#include "test/support/iteration_times.h"

namespace drivable::pipeline::runtime {
namespace {

void empty_task(void* context) noexcept { benchmark::DoNotOptimize(context); }

// Post an empty task and wait for it: the lane sleeps on its doorbell between tasks, so this is a futex wake of the
// lane plus the poster's spin (or sleep) until the lane reports back.
void BM_LaneHandOff(benchmark::State& state) {
  Lane lane;
  int x = 0;
  for (auto _ : state) {
    lane.post(LaneTask{&empty_task, &x});
    lane.wait();
  }
}

struct SyntheticSetup {
  test::SceneParams params;
  std::vector<float> elevations = test::hdl64_like_elevations();
  config::Config config = test::make_test_config(params);
  drivers::ImageGeometry geometry = test::make_test_geometry(elevations, params.cols);
  std::unique_ptr<test::SceneFrame> scene = std::make_unique<test::SceneFrame>();
  StageList stages;
  SyntheticSetup() {
    test::make_scene_frame(config, params, elevations, *scene);
    stages = make_perception_stages(config, geometry);
    run_stages(stages, scene->frame);
  }
};

void BM_SyntheticChain(benchmark::State& state) {
  static SyntheticSetup s;
  std::unique_ptr<Lane> lane = state.range(0) >= 2 ? std::make_unique<Lane>() : nullptr;
  LaneRunner runner(s.stages, lane.get(), {s.geometry.rows, s.geometry.cols});
  test::IterationTimes times;  // p50 / p99 per scan, ms
  for (auto _ : state) {
    times.time([&] {
      runner.run(s.scene->frame, {});
      benchmark::ClobberMemory();
    });
  }
  times.report(state);
  state.SetLabel(runner.forks() ? "two lanes" : "one lane");
}

struct SimSetup {
  test::SimScanSequence seq = test::render_scan_sequence("urban-curbs", "hdl64e-s2", 3);
  StageList stages = make_perception_stages(seq.config, seq.geometry);
  std::unique_ptr<Frame> frame = std::make_unique<Frame>();
  std::vector<std::size_t> scored;  // whole rotations
  SimSetup() {
    frame->allocate(seq.config, seq.geometry.rows, seq.geometry.cols, 1);
    for (std::size_t k = 0; k < seq.scans.size(); ++k) {
      if (seq.scans[k].scored) scored.push_back(k);
      seq.load(k, *frame);
      run_stages(stages, *frame);  // the stages' state is that of a running drive
    }
    if (scored.empty()) std::abort();  // the render produced no whole rotation
  }
};

// The whole chain over the simulated rotations in turn, each loaded outside the timing.
void BM_SimChain(benchmark::State& state) {
  static SimSetup s;
  std::unique_ptr<Lane> lane = state.range(0) >= 2 ? std::make_unique<Lane>() : nullptr;
  LaneRunner runner(s.stages, lane.get(), {s.seq.geometry.rows, s.seq.geometry.cols});
  test::IterationTimes times;
  std::size_t next = 0;
  const auto load_next = [&] {
    s.seq.load(s.scored[next], *s.frame);
    next = (next + 1) % s.scored.size();
  };
  for (auto _ : state) {
    times.time_after(state, load_next, [&] {
      runner.run(*s.frame, {});
      benchmark::ClobberMemory();
    });
  }
  times.report(state);
  state.SetLabel(runner.forks() ? "two lanes" : "one lane");
}

BENCHMARK(BM_LaneHandOff);
BENCHMARK(BM_SyntheticChain)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimChain)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace drivable::pipeline::runtime

// E20's vegetation marking (mark_vegetation, pipeline/stages/vegetation.h) on simulated rotations, as the ground
// stage runs it: urban-curbs (streets, kerbs, a few hot stretches: what most of a drive costs) and hill-down (grass
// verges: many hot stretches), HDL-64E S2, rendered in-process as `drivable-sim` renders them. Each frame holds the
// buffers of the whole chain run over the rotations up to the last whole one; the marks are cleared after each call
// (as the ground stage clears the last scan's). Real figures: run by hand on a Release build, e.g.
// `vegetation_bench --benchmark_repetitions=3`.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/stages/perception.h"
#include "pipeline/stages/vegetation.h"
#include "test/pipeline/stages/sim_scan_sequence.h"

namespace drivable::pipeline {
namespace {

struct VegetationSetup {
  test::SimScanSequence seq;
  StageList stages;
  std::unique_ptr<Frame> frame = std::make_unique<Frame>();
  GridShape grid;
  VegetationScratch scratch;
  std::vector<uint8_t> cells;

  explicit VegetationSetup(const std::string& scene)
      : seq(test::render_scan_sequence(scene, "hdl64e-s2", 3)),
        stages(make_perception_stages(seq.config, seq.geometry)),
        grid(GridShape::from(seq.config.grid)),
        scratch(seq.geometry.cols, grid.cells()),
        cells(grid.cells(), 0) {
    frame->allocate(seq.config, seq.geometry.rows, seq.geometry.cols, 1);
    std::size_t last = seq.scans.size();
    for (std::size_t k = 0; k < seq.scans.size(); ++k)
      if (seq.scans[k].scored) last = k;
    if (last == seq.scans.size()) std::abort();  // the render produced no whole rotation
    for (std::size_t k = 0; k <= last; ++k) {
      seq.load(k, *frame);
      run_stages(stages, *frame);
    }
  }
};

void run_mark_vegetation(benchmark::State& state, VegetationSetup& s) {
  const auto& b = s.frame->perception;
  const PointsView points = perception_points(*s.frame);
  const std::size_t pixels = static_cast<std::size_t>(b.image_rows) * static_cast<std::size_t>(b.image_cols);
  const auto pixel_cell = std::span<const int32_t>(b.pixel_cell).first(pixels);
  const VegetationParams params;
  std::size_t short_cells = 0;
  for (auto _ : state) {
    short_cells = mark_vegetation(points, pixel_cell, b.image_rows, b.image_cols, s.grid,
                                  static_cast<float>(b.sensor_height_m), b.cell_points, params, s.scratch, s.cells);
    for (const int32_t c : s.scratch.cells()) s.cells[static_cast<std::size_t>(c)] = 0;
    benchmark::ClobberMemory();
  }
  state.counters["short_cells"] = static_cast<double>(short_cells);
  state.counters["vegetation_cells"] = static_cast<double>(s.scratch.cells().size());
}

void BM_SimMarkVegetationUrbanCurbs(benchmark::State& state) {
  static VegetationSetup s("urban-curbs");
  run_mark_vegetation(state, s);
}

void BM_SimMarkVegetationHillDown(benchmark::State& state) {
  static VegetationSetup s("hill-down");
  run_mark_vegetation(state, s);
}

BENCHMARK(BM_SimMarkVegetationUrbanCurbs)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SimMarkVegetationHillDown)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace drivable::pipeline

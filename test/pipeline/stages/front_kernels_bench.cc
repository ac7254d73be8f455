// The front stages' kernels (front_simd.h) side by side, baseline (SSE2) against AVX2, on the synthetic HDL-64E-sized
// scan (64 x 2048, vehicle frame) of synthetic_scene.h: deskew with the skewed copy, the plane-fit candidates, the
// tilt vote, the levelling and the elevation projection. Argument 0 = kBaseline, 1 = kAvx2 (skipped without AVX2).
// Real figures: run by hand on a Release build, e.g. `front_kernels_bench --benchmark_repetitions=3`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "pipeline/stages/deskew.h"
#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/mount_estimator.h"
#include "test/pipeline/stages/synthetic_scene.h"

namespace drivable::pipeline {
namespace {

struct Scan {
  test::SceneParams params;
  std::vector<float> elevations = test::hdl64_like_elevations();
  config::Config config;
  std::unique_ptr<test::SceneFrame> scene = std::make_unique<test::SceneFrame>();

  Scan() {
    config = test::make_test_config(params);
    test::make_scene_frame(config, params, elevations, *scene);
  }
  [[nodiscard]] PointsView points() const {
    const auto& im = scene->frame.scan.image;
    const auto n = static_cast<std::size_t>(im.pixels_per_layer());
    return PointsView{std::span(im.x).first(n), std::span(im.y).first(n), std::span(im.z).first(n),
                      std::span(im.range_m).first(n)};
  }
};

Scan& scan() {
  static Scan s;
  return s;
}

bool pick(benchmark::State& state, FrontSimd& simd) {
  simd = state.range(0) == 1 ? FrontSimd::kAvx2 : FrontSimd::kBaseline;
  if (simd == FrontSimd::kAvx2 && !front_avx2_available()) {
    state.SkipWithError("no AVX2 on this processor");
    return false;
  }
  return true;
}

void BM_FrontDeskew(benchmark::State& state) {
  FrontSimd simd;
  if (!pick(state, simd)) return;
  const drivers::RangeImage& pristine = scan().scene->frame.scan.image;
  drivers::RangeImage image = pristine;
  const auto cols = static_cast<std::size_t>(image.cols);
  const auto n = static_cast<std::size_t>(image.pixels_per_layer());
  std::vector<ColumnMotion> columns(cols);
  std::vector<float> by_element(12 * cols), sx(n), sy(n), sz(n);
  MotionSamples motion;
  sample_motion(
      [](int64_t t) {
        const double sec = static_cast<double>(t) * 1e-9;
        return EgoPose{t, 10.0 * sec, 0.0, 0.0, 0.0, 0.0, 0.3 * sec, true};
      },
      0, 100'000'000, motion);
  for (auto _ : state) {
    deskew_image(motion, motion.pose[0], 0, image, columns, by_element, SkewedCopy{sx, sy, sz}, simd);
    benchmark::ClobberMemory();
    state.PauseTiming();
    std::copy(pristine.x.begin(), pristine.x.end(), image.x.begin());
    std::copy(pristine.y.begin(), pristine.y.end(), image.y.begin());
    std::copy(pristine.z.begin(), pristine.z.end(), image.z.begin());
    state.ResumeTiming();
  }
}

void BM_FrontPlaneFit(benchmark::State& state) {
  FrontSimd simd;
  if (!pick(state, simd)) return;
  std::array<int32_t, kPlaneBins> bins{};
  for (auto _ : state) benchmark::DoNotOptimize(fit_ground_plane(scan().points(), PlaneFitParams{}, bins, simd));
}

void BM_FrontVote(benchmark::State& state) {
  FrontSimd simd;
  if (!pick(state, simd)) return;
  std::array<int32_t, kPlaneBins> bins{};
  (void)fit_ground_plane(scan().points(), PlaneFitParams{}, bins, simd);
  for (auto _ : state) benchmark::DoNotOptimize(vote_ground_plane(scan().points(), bins, 16.0f, simd));
}

void BM_FrontLevel(benchmark::State& state) {
  FrontSimd simd;
  if (!pick(state, simd)) return;
  const PointsView p = scan().points();
  std::vector<float> x(p.size()), y(p.size()), z(p.size());
  const std::array<float, 9> m{0.99f, 0.0f, 0.14f, 0.0f, 1.0f, 0.0f, -0.14f, 0.0f, 0.99f};
  for (auto _ : state) {
    level_points(p, m, 1.7f, x, y, z, simd);
    benchmark::ClobberMemory();
  }
}

void BM_FrontProject(benchmark::State& state) {
  FrontSimd simd;
  if (!pick(state, simd)) return;
  const PointsView p = scan().points();
  const GridShape grid = GridShape::from(scan().config.grid);
  std::vector<float> min_z(grid.cells(), std::numeric_limits<float>::infinity());
  std::vector<float> max_z(grid.cells(), -std::numeric_limits<float>::infinity());
  std::vector<uint16_t> count(grid.cells(), 0);
  std::vector<int32_t> pixel_cell(p.size());
  CellBox box = CellBox::whole(grid);
  for (auto _ : state) {
    CellBox occupied;
    const CellStats stats{min_z, max_z, count};
    benchmark::DoNotOptimize(project_points_box(p, grid, pixel_cell, stats, box, occupied, simd));
    box = occupied;
  }
}

BENCHMARK(BM_FrontDeskew)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrontPlaneFit)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrontVote)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrontLevel)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrontProject)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace drivable::pipeline

// Speed of the grid stream on the 500 x 750, 20 cm road scene: encoding (classes only and with both layers) and
// receiving (reassembly + CRC + decode). Bytes per frame are reported as counters.
#include <benchmark/benchmark.h>

#include "pipeline/output/grid_encoder.h"
#include "pipeline/output/grid_receiver.h"
#include "test/pipeline/output/road_scene.h"

namespace drivable::pipeline::output {
namespace {

struct Scene {
  config::GridConfig config;
  OutputGrid grid;
  Scene() {
    grid.allocate(config);
    test::make_road_scene(grid, 1);
  }
};

GridEncoderOptions options(bool layers) {
  GridEncoderOptions o;
  o.height_layer = layers;
  o.confidence_layer = layers;
  return o;
}

void encode(benchmark::State& state, bool layers) {
  Scene s;
  GridEncoder enc(s.config, options(layers));
  GridFrameMeta meta;
  for (auto _ : state) {
    ++meta.sequence;
    benchmark::DoNotOptimize(enc.encode(s.grid, meta));
  }
  state.counters["bytes_per_frame"] = static_cast<double>(enc.datagram_bytes_total());
  state.counters["datagrams"] = static_cast<double>(enc.datagram_count());
}

void BM_EncodeClasses(benchmark::State& state) { encode(state, false); }
void BM_EncodeWithLayers(benchmark::State& state) { encode(state, true); }

void BM_Receive(benchmark::State& state) {
  Scene s;
  GridEncoder enc(s.config, options(state.range(0) != 0));
  GridReceiver rx;
  GridFrameMeta meta;
  for (auto _ : state) {
    state.PauseTiming();
    ++meta.sequence;
    (void)enc.encode(s.grid, meta);
    state.ResumeTiming();
    for (std::size_t i = 0; i < enc.datagram_count(); ++i) benchmark::DoNotOptimize(rx.accept(enc.datagram(i)));
  }
  state.counters["frames"] = static_cast<double>(rx.counters().frames);
}

BENCHMARK(BM_EncodeClasses)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EncodeWithLayers)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Receive)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace drivable::pipeline::output

// Decode + assembly cost per point for every Leishen model: one pre-encoded rotation (600 rpm, single return,
// 98 % of the records a return) replayed through the decoder into the real ScanAssembler. "s_per_point" is the figure
// (the aim: at most 10 ns per point on one core). "decode_only" feeds a sink that does nothing.
#include <benchmark/benchmark.h>

#include <string>

#include "drivers/leishen/leishen.h"
#include "drivers/leishen/leishen_core.h"
#include "test/drivers/robosense/decoder_test_support.h"

namespace drivable::drivers {
namespace {

// Hands the same frames round and round; nothing is copied or allocated while running.
class RecyclingSink final : public ScanSink {
 public:
  explicit RecyclingSink(const ImageGeometry& g) {
    for (Scan& s : frames_) s.image.allocate(g.rows, g.cols, g.layers);
  }
  Scan* acquire() noexcept override { return &frames_[next_++ % frames_.size()]; }
  void publish(Scan& scan) noexcept override { scan.image.clear(); }

 private:
  std::array<Scan, 3> frames_;
  std::size_t next_ = 0;
};

struct NullSink {
  float sum = 0.0f;
  void begin_group(float, int64_t) noexcept {}
  void add(const Return& r) noexcept { sum += r.x; }
  void end_packet(int64_t) noexcept {}
};

std::vector<EncodedPacket> one_rotation(const SensorModel& m) {
  test_support::Scene s;
  s.lasers = m.lasers;
  s.period_us = m.group_period_us;
  s.step_deg = 360.0 * 10.0 * m.group_period_us * 1e-6;
  s.groups = static_cast<int>(360.0 / s.step_deg);
  s.max_range_m = m.max_range_m;
  auto encoder = make_leishen_encoder(m, m.nominal, false);
  return s.encode(*encoder, false, false);
}

const SensorModel& model_named(const std::string& id) {
  for (const SensorModel* m : leishen_models()) {
    if (m->id == id) return *m;
  }
  std::abort();
}

void decode_and_assemble(benchmark::State& state, const std::string& id) {
  const SensorModel& m = model_named(id);
  const auto packets = one_rotation(m);
  auto decoder = make_leishen_decoder(m, m.nominal, {});
  const ImageGeometry g = make_geometry(m.nominal, m.columns_at(600.0), 1);
  RecyclingSink sink(g);
  AssemblerOptions ao;
  ao.groups_per_packet = m.groups_per_packet;
  ScanAssembler assembler(g, ao, sink);
  int64_t t = 0;
  uint64_t before = decoder->counters().points;
  for (auto _ : state) {
    for (const auto& p : packets) {
      t += 600'000;
      benchmark::DoNotOptimize(decoder->decode(p.payload, t, assembler));
    }
  }
  const auto points = static_cast<double>(decoder->counters().points - before);
  state.counters["s_per_point"] = benchmark::Counter(points, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["points_per_rotation"] = points / static_cast<double>(state.iterations());
}

void decode_only(benchmark::State& state, const std::string& id) {
  const SensorModel& m = model_named(id);
  const auto packets = one_rotation(m);
  LeishenCore core(m, m.nominal, {});
  NullSink sink;
  int64_t t = 0;
  for (auto _ : state) {
    for (const auto& p : packets) {
      t += 600'000;
      benchmark::DoNotOptimize(core.decode(p.payload, t, sink));
    }
  }
  benchmark::DoNotOptimize(sink.sum);
  const auto points = static_cast<double>(core.counters().points);
  state.counters["s_per_point"] = benchmark::Counter(points, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

BENCHMARK_CAPTURE(decode_and_assemble, c16_v3, std::string("c16-v3"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c16_v4, std::string("c16-v4"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c32_v3, std::string("c32-v3"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c32_v4, std::string("c32-v4"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c32w, std::string("c32w"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_only, c32_v4, std::string("c32-v4"))->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace drivable::drivers

// Decode + assembly per Velodyne model: one rotation of encoder-made packets (single and dual return) through
// the family decoder into a ScanAssembler. items_per_second counts points written into the range image;
// ns per point = 1e9 / items_per_second. The aim: at most 10 ns per point on one core.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "drivers/common/scan_assembler.h"
#include "drivers/registry/registry.h"
#include "test/support/group_returns.h"
#include "test/support/scan_frame_pool.h"

namespace drivable::drivers {
namespace {

class RecyclingSink final : public test::PooledScanSink {
 public:
  using PooledScanSink::PooledScanSink;
  void publish(Scan& s) noexcept override { release(s); }
};

// Two rotations at 600 rpm; 90 % of the lasers return, ranges 2..60 m.
std::vector<EncodedPacket> rotation_packets(const SensorModel& m, bool dual) {
  auto enc = make_encoder(m, m.nominal, dual);
  std::vector<EncodedPacket> out;
  std::vector<float> r(static_cast<std::size_t>(m.lasers)), r2(r.size());
  std::vector<uint8_t> in(r.size(), 60);
  const double step = m.group_period_us * 360.0 / 100000.0;
  const int groups = static_cast<int>(2.0 * 360.0 / step);
  for (int g = 0; g < groups; ++g) {
    for (std::size_t l = 0; l < r.size(); ++l) {
      r[l] = (g + static_cast<int>(l)) % 10 == 0 ? 0.0f : 2.0f + static_cast<float>((g * 7 + static_cast<int>(l) * 13) % 580) * 0.1f;
      r2[l] = l % 4 == 0 ? r[l] + 1.5f : r[l];
    }
    const int64_t time_ns = 1'000'000'000'000LL + static_cast<int64_t>(g * m.group_period_us * 1000.0);
    enc->add_group(test::group_returns(static_cast<float>(std::fmod(g * step, 360.0)), time_ns, {r, in}, {r2, in}, dual),
                   out);
  }
  return out;
}

void decode_and_assemble(benchmark::State& state, const char* id, bool dual) {
  const SensorModel& m = *find_model(id);
  const std::vector<EncodedPacket> packets = rotation_packets(m, dual);
  DecoderOptions opt;
  opt.dual_layers = dual;
  auto decoder = make_decoder(m, m.nominal, opt);
  const ImageGeometry g = make_geometry(m.nominal, m.columns_at(600.0), dual ? 2 : 1);
  RecyclingSink sink(g, 3);
  ScanAssembler assembler(g, {}, sink);
  // Packet times keep increasing over the iterations, as in a live stream.
  const int64_t span = packets.back().time_ns - packets.front().time_ns + 1'000'000;
  int64_t shift = 0;
  for (auto _ : state) {
    for (const EncodedPacket& p : packets) {
      benchmark::DoNotOptimize(decoder->decode(p.payload, p.time_ns + shift, assembler));
    }
    shift += span;
  }
  state.SetItemsProcessed(static_cast<int64_t>(decoder->counters().points));
  state.counters["ns_per_point"] = benchmark::Counter(
      static_cast<double>(decoder->counters().points), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

#define DRIVABLE_VELODYNE_BENCH(name, id)                                                           \
  void BM_##name##_single(benchmark::State& s) { decode_and_assemble(s, id, false); }               \
  void BM_##name##_dual(benchmark::State& s) { decode_and_assemble(s, id, true); }                  \
  BENCHMARK(BM_##name##_single)->Unit(benchmark::kMillisecond);                                     \
  BENCHMARK(BM_##name##_dual)->Unit(benchmark::kMillisecond)

DRIVABLE_VELODYNE_BENCH(vlp16, "vlp16");
DRIVABLE_VELODYNE_BENCH(vlp32c, "vlp32c");
DRIVABLE_VELODYNE_BENCH(hdl32e, "hdl32e");
DRIVABLE_VELODYNE_BENCH(hdl64e_s3, "hdl64e-s3");
DRIVABLE_VELODYNE_BENCH(vls128, "vls128");

void BM_hdl64e_s2_single(benchmark::State& s) { decode_and_assemble(s, "hdl64e-s2", false); }
BENCHMARK(BM_hdl64e_s2_single)->Unit(benchmark::kMillisecond);
void BM_vlp16_hires_single(benchmark::State& s) { decode_and_assemble(s, "vlp16-hires", false); }
BENCHMARK(BM_vlp16_hires_single)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace drivable::drivers

// Decode benchmarks shared by the RoboSense and Leishen families (test/drivers/<family>/*_decode_bench.cc): one
// pre-encoded rotation (600 rpm, single return) replayed through a decoder into the real ScanAssembler, or
// through the bare family loop into a sink that does nothing. "s_per_point" is the figure. Header-only.
#pragma once

#include <benchmark/benchmark.h>

#include <array>
#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "drivers/common/decoder.h"
#include "drivers/common/encoder.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/common/sensor_model.h"
#include "test/drivers/robosense/decoder_test_support.h"

namespace drivable::drivers::test_support {

// What a family hands the shared benchmarks.
struct FamilyBench {
  std::span<const SensorModel* const> models;
  std::unique_ptr<PacketEncoder> (*make_encoder)(const SensorModel&, const Calibration&, bool dual);
  std::unique_ptr<Decoder> (*make_decoder)(const SensorModel&, const Calibration&, const DecoderOptions&);
  int64_t packet_spacing_ns;  // host time between replayed packets
};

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

inline std::vector<EncodedPacket> one_rotation(const FamilyBench& family, const SensorModel& m) {
  Scene s;
  s.lasers = m.lasers;
  s.period_us = m.group_period_us;
  s.step_deg = 360.0 * 10.0 * m.group_period_us * 1e-6;
  s.groups = static_cast<int>(360.0 / s.step_deg);
  s.max_range_m = m.max_range_m;
  auto encoder = family.make_encoder(m, m.nominal, false);
  return s.encode(*encoder, false, false);
}

inline const SensorModel& model_named(const FamilyBench& family, const std::string& id) {
  for (const SensorModel* m : family.models) {
    if (m->id == id) return *m;
  }
  std::abort();
}

inline void bench_decode_and_assemble(benchmark::State& state, const FamilyBench& family, const std::string& id) {
  const SensorModel& m = model_named(family, id);
  const auto packets = one_rotation(family, m);
  auto decoder = family.make_decoder(m, m.nominal, {});
  const ImageGeometry g = make_geometry(m.nominal, m.columns_at(600.0), 1);
  RecyclingSink sink(g);
  AssemblerOptions ao;
  ao.groups_per_packet = m.groups_per_packet;
  ScanAssembler assembler(g, ao, sink);
  int64_t t = 0;
  uint64_t before = decoder->counters().points;
  for (auto _ : state) {
    for (const auto& p : packets) {
      t += family.packet_spacing_ns;
      benchmark::DoNotOptimize(decoder->decode(p.payload, t, assembler));
    }
  }
  const auto points = static_cast<double>(decoder->counters().points - before);
  state.counters["s_per_point"] = benchmark::Counter(points, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["points_per_rotation"] = points / static_cast<double>(state.iterations());
}

// Core: the family loop (RoboSenseCore, LeishenCore), constructed from (model, calibration, options).
template <class Core>
void bench_decode_only(benchmark::State& state, const FamilyBench& family, const std::string& id) {
  const SensorModel& m = model_named(family, id);
  const auto packets = one_rotation(family, m);
  Core core(m, m.nominal, {});
  NullSink sink;
  int64_t t = 0;
  for (auto _ : state) {
    for (const auto& p : packets) {
      t += family.packet_spacing_ns;
      benchmark::DoNotOptimize(core.decode(p.payload, t, sink));
    }
  }
  benchmark::DoNotOptimize(sink.sum);
  const auto points = static_cast<double>(core.counters().points);
  state.counters["s_per_point"] = benchmark::Counter(points, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace drivable::drivers::test_support

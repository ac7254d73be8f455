// Decode + assembly cost per point for every RoboSense model: one pre-encoded rotation (600 rpm, single return,
// 98 % of the records a return) replayed through the decoder into the real ScanAssembler. "s_per_point" is the figure
// (the aim: at most 10 ns per point on one core). "decode_only" feeds a sink that does nothing.
// The benchmark bodies are test/drivers/common/family_bench_support.h's.
#include <benchmark/benchmark.h>

#include <string>

#include "drivers/robosense/robosense.h"
#include "drivers/robosense/robosense_core.h"
#include "test/drivers/common/family_bench_support.h"

namespace drivable::drivers {
namespace {

const test_support::FamilyBench& family() {
  static const test_support::FamilyBench f{robosense_models(), make_robosense_encoder, make_robosense_decoder, 666'000};
  return f;
}

void decode_and_assemble(benchmark::State& state, const std::string& id) {
  test_support::bench_decode_and_assemble(state, family(), id);
}

void decode_only(benchmark::State& state, const std::string& id) {
  test_support::bench_decode_only<RoboSenseCore>(state, family(), id);
}

BENCHMARK_CAPTURE(decode_and_assemble, rs16, std::string("rs16"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, rs32, std::string("rs32"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, rs_helios, std::string("rs-helios"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, rs_helios_16p, std::string("rs-helios-16p"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, rs_ruby, std::string("rs-ruby"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, rs_bpearl, std::string("rs-bpearl"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_only, rs_helios, std::string("rs-helios"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_only, rs_ruby, std::string("rs-ruby"))->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace drivable::drivers

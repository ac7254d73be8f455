// Decode + assembly cost per point for every Leishen model: one pre-encoded rotation (600 rpm, single return,
// 98 % of the records a return) replayed through the decoder into the real ScanAssembler. "s_per_point" is the figure
// (the aim: at most 10 ns per point on one core). "decode_only" feeds a sink that does nothing.
// The benchmark bodies are test/drivers/common/family_bench_support.h's.
#include <benchmark/benchmark.h>

#include <string>

#include "drivers/leishen/leishen.h"
#include "drivers/leishen/leishen_core.h"
#include "test/drivers/common/family_bench_support.h"

namespace drivable::drivers {
namespace {

const test_support::FamilyBench& family() {
  static const test_support::FamilyBench f{leishen_models(), make_leishen_encoder, make_leishen_decoder, 600'000};
  return f;
}

void decode_and_assemble(benchmark::State& state, const std::string& id) {
  test_support::bench_decode_and_assemble(state, family(), id);
}

void decode_only(benchmark::State& state, const std::string& id) {
  test_support::bench_decode_only<LeishenCore>(state, family(), id);
}

BENCHMARK_CAPTURE(decode_and_assemble, c16_v3, std::string("c16-v3"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c16_v4, std::string("c16-v4"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c32_v3, std::string("c32-v3"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c32_v4, std::string("c32-v4"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_and_assemble, c32w, std::string("c32w"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(decode_only, c32_v4, std::string("c32-v4"))->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace drivable::drivers

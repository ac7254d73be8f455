#include "pipeline/stages/front_simd.h"

namespace drivable::pipeline {
namespace {

#if defined(DRIVABLE_FRONT_AVX2)
bool detect_avx2() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}
#else
bool detect_avx2() noexcept { return false; }
#endif

// Resolved once at load time, so the hot path reads a constant (no lazy-init guard).
const bool kAvx2 = detect_avx2();

}  // namespace

bool front_avx2_available() noexcept { return kAvx2; }

FrontSimd front_simd_best() noexcept { return kAvx2 ? FrontSimd::kAvx2 : FrontSimd::kBaseline; }

}  // namespace drivable::pipeline

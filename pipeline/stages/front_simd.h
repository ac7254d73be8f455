// Which vector kernels the per-point front stages (deskew, mount, elevation) use. SSE2 is the x86-64 baseline; the
// AVX2 kernels are compiled with __attribute__((target("avx2"))) and only run where the processor has AVX2. Both
// do per lane the operations of the scalar code in the same order (no FMA), so every kernel gives the same bits.
#pragma once

#include <cstdint>

// Defined where the AVX2 kernels are compiled in (x86-64 with GCC or Clang); the .cc files then include
// <immintrin.h> and mark the kernels __attribute__((target("avx2"))).
#if defined(__x86_64__) && defined(__SSE2__) && (defined(__GNUC__) || defined(__clang__))
#define DRIVABLE_FRONT_AVX2 1
#endif

namespace drivable::pipeline {

enum class FrontSimd : uint8_t {
  kBaseline = 0,  // SSE2 on x86-64, scalar elsewhere
  kAvx2 = 1,      // where front_avx2_available(); elsewhere the kernels run kBaseline instead
};

// True when this build has the AVX2 kernels and the processor runs them (checked once at load time).
[[nodiscard]] bool front_avx2_available() noexcept;

// kAvx2 when available, else kBaseline: what the stages use.
[[nodiscard]] FrontSimd front_simd_best() noexcept;

}  // namespace drivable::pipeline

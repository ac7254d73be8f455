// front_simd.h: the stages' kernel choice follows the processor.
#include <gtest/gtest.h>

#include "pipeline/stages/front_simd.h"

namespace drivable::pipeline {
namespace {

TEST(FrontSimd, BestKernelIsAvx2ExactlyWhereTheProcessorHasIt) {
#if defined(DRIVABLE_FRONT_AVX2)
  __builtin_cpu_init();
  EXPECT_EQ(front_avx2_available(), __builtin_cpu_supports("avx2") != 0);
#else
  EXPECT_FALSE(front_avx2_available());
#endif
  EXPECT_EQ(front_simd_best(), front_avx2_available() ? FrontSimd::kAvx2 : FrontSimd::kBaseline);
}

}  // namespace
}  // namespace drivable::pipeline

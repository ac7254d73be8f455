#include "pipeline/stages/road_kernels_ground.h"

#include <bit>
#include <cmath>
#include <cstring>

#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/road_candidates.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__SSE2__) && (defined(__GNUC__) || defined(__clang__))
#define DRIVABLE_ROAD_GROUND_AVX2 1
#include <immintrin.h>
#endif

namespace drivable::pipeline {
namespace {

constexpr auto kObstacleLabel = static_cast<uint8_t>(PointLabel::kObstacle);
constexpr auto kGroundLabel = static_cast<uint8_t>(PointLabel::kGround);
constexpr float kReach2 = kEq8ReachM * kEq8ReachM;  // squared, as the one-pixel test compares it

// The eight labels at `label` as one word (byte lane = pixel lane).
uint64_t label_word(const uint8_t* label) noexcept {
  uint64_t w = 0;
  std::memcpy(&w, label, sizeof w);
  return w;
}

// Bit lane set where byte lane of `w` equals `value` (eight lanes).
unsigned byte_lanes_equal(uint64_t w, uint8_t value) noexcept {
#if defined(__SSE2__)
  const __m128i v = _mm_cvtsi64_si128(static_cast<long long>(w));
  return static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_set1_epi8(static_cast<char>(value))))) & 0xffu;
#else
  unsigned bits = 0;
  for (unsigned lane = 0; lane < 8; ++lane) bits |= (((w >> (8 * lane)) & 0xffu) == value ? 1u : 0u) << lane;
  return bits;
#endif
}

// Which lanes of which neighbour groups need measuring: obstacle labels (Eq. 8) of the left, right, up and down
// neighbours, ground labels (slope) of up and down.
struct GroupMasks {
  unsigned left = 0, right = 0, up = 0, down = 0, up_ground = 0, down_ground = 0;
};

GroupMasks group_masks(const GroundTestRun& run) noexcept {
  GroupMasks m;
  m.left = byte_lanes_equal(label_word(run.label - 1), kObstacleLabel);
  m.right = byte_lanes_equal(label_word(run.label + 1), kObstacleLabel);
  if (run.has_up) {
    const uint64_t w = label_word(run.label + run.row_stride);
    m.up = byte_lanes_equal(w, kObstacleLabel);
    m.up_ground = byte_lanes_equal(w, kGroundLabel);
  }
  if (run.has_down) {
    const uint64_t w = label_word(run.label - run.row_stride);
    m.down = byte_lanes_equal(w, kObstacleLabel);
    m.down_ground = byte_lanes_equal(w, kGroundLabel);
  }
  return m;
}

// One lane of the tests (the operations of squared_distance / too_steep in road_candidates.cc).
bool near1(const GroundTestRun& run, std::ptrdiff_t lane, std::ptrdiff_t off) noexcept {
  const float dx = run.x[lane] - run.x[lane + off], dy = run.y[lane] - run.y[lane + off];
  const float dz = run.z[lane] - run.z[lane + off];
  return dx * dx + dy * dy + dz * dz <= kReach2;
}

bool steep1(const GroundTestRun& run, std::ptrdiff_t lane, std::ptrdiff_t off) noexcept {
  const float dx = run.x[lane] - run.x[lane + off], dy = run.y[lane] - run.y[lane + off];
  return std::fabs(run.z[lane] - run.z[lane + off]) > run.slope * std::sqrt(dx * dx + dy * dy) + run.tolerance_m;
}

// Bit lane set where `test` holds for the lanes of `mask`.
template <typename Test>
unsigned lanes_where(unsigned mask, Test test) noexcept {
  unsigned bits = 0;
  for (; mask != 0; mask &= mask - 1) {
    const auto lane = static_cast<std::ptrdiff_t>(std::countr_zero(mask));
    if (test(lane)) bits |= 1u << lane;
  }
  return bits;
}

}  // namespace

unsigned run_ground_tests_portable(const GroundTestRun& run) noexcept {
  const GroupMasks m = group_masks(run);
  const std::ptrdiff_t s = run.row_stride;
  unsigned fail = lanes_where(m.left, [&](std::ptrdiff_t l) noexcept { return near1(run, l, -1); });
  fail |= lanes_where(m.right, [&](std::ptrdiff_t l) noexcept { return near1(run, l, 1); });
  fail |= lanes_where(m.up, [&](std::ptrdiff_t l) noexcept { return near1(run, l, s); });
  fail |= lanes_where(m.down, [&](std::ptrdiff_t l) noexcept { return near1(run, l, -s); });
  fail |= lanes_where(m.up_ground, [&](std::ptrdiff_t l) noexcept { return steep1(run, l, s); });
  fail |= lanes_where(m.down_ground, [&](std::ptrdiff_t l) noexcept { return steep1(run, l, -s); });
  return ~fail & 0xffu;
}

#if defined(__SSE2__)
namespace {

// Four lanes from `half` (0 or 4): bits of the lanes where the neighbour `off` pixels away is within reach.
unsigned near4(const GroundTestRun& run, std::ptrdiff_t half, std::ptrdiff_t off) noexcept {
  const __m128 dx = _mm_sub_ps(_mm_loadu_ps(run.x + half), _mm_loadu_ps(run.x + half + off));
  const __m128 dy = _mm_sub_ps(_mm_loadu_ps(run.y + half), _mm_loadu_ps(run.y + half + off));
  const __m128 dz = _mm_sub_ps(_mm_loadu_ps(run.z + half), _mm_loadu_ps(run.z + half + off));
  const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(d2, _mm_set1_ps(kReach2))));
}

unsigned steep4(const GroundTestRun& run, std::ptrdiff_t half, std::ptrdiff_t off) noexcept {
  const __m128 dx = _mm_sub_ps(_mm_loadu_ps(run.x + half), _mm_loadu_ps(run.x + half + off));
  const __m128 dy = _mm_sub_ps(_mm_loadu_ps(run.y + half), _mm_loadu_ps(run.y + half + off));
  const __m128 dz = _mm_andnot_ps(_mm_set1_ps(-0.0f), _mm_sub_ps(_mm_loadu_ps(run.z + half), _mm_loadu_ps(run.z + half + off)));
  const __m128 limit = _mm_add_ps(
      _mm_mul_ps(_mm_set1_ps(run.slope), _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)))),
      _mm_set1_ps(run.tolerance_m));
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmpgt_ps(dz, limit)));
}

// The lanes of `mask` where `test4` holds, measuring only the halves that have a lane in the mask.
template <typename Test4>
unsigned halves_where(unsigned mask, Test4 test4) noexcept {
  unsigned bits = 0;
  if ((mask & 0x0fu) != 0) bits |= test4(0);
  if ((mask & 0xf0u) != 0) bits |= test4(4) << 4;
  return bits & mask;
}

}  // namespace

unsigned run_ground_tests_sse2(const GroundTestRun& run) noexcept {
  const GroupMasks m = group_masks(run);
  const std::ptrdiff_t s = run.row_stride;
  unsigned fail = halves_where(m.left, [&](std::ptrdiff_t h) noexcept { return near4(run, h, -1); });
  fail |= halves_where(m.right, [&](std::ptrdiff_t h) noexcept { return near4(run, h, 1); });
  fail |= halves_where(m.up, [&](std::ptrdiff_t h) noexcept { return near4(run, h, s); });
  fail |= halves_where(m.down, [&](std::ptrdiff_t h) noexcept { return near4(run, h, -s); });
  fail |= halves_where(m.up_ground, [&](std::ptrdiff_t h) noexcept { return steep4(run, h, s); });
  fail |= halves_where(m.down_ground, [&](std::ptrdiff_t h) noexcept { return steep4(run, h, -s); });
  return ~fail & 0xffu;
}
#else
unsigned run_ground_tests_sse2(const GroundTestRun& run) noexcept { return run_ground_tests_portable(run); }
#endif

#if defined(DRIVABLE_ROAD_GROUND_AVX2)
namespace {

bool detect_avx2() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}
// Resolved once at load time (its own flag: another file's static may not be initialised yet then).
const bool kAvx2 = detect_avx2();

__attribute__((target("avx2"))) unsigned near8(const GroundTestRun& run, std::ptrdiff_t off) noexcept {
  const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(run.x), _mm256_loadu_ps(run.x + off));
  const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(run.y), _mm256_loadu_ps(run.y + off));
  const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(run.z), _mm256_loadu_ps(run.z + off));
  const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
  return static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(d2, _mm256_set1_ps(kReach2), _CMP_LE_OQ)));
}

__attribute__((target("avx2"))) unsigned steep8(const GroundTestRun& run, std::ptrdiff_t off) noexcept {
  const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(run.x), _mm256_loadu_ps(run.x + off));
  const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(run.y), _mm256_loadu_ps(run.y + off));
  const __m256 dz = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), _mm256_sub_ps(_mm256_loadu_ps(run.z), _mm256_loadu_ps(run.z + off)));
  const __m256 limit = _mm256_add_ps(
      _mm256_mul_ps(_mm256_set1_ps(run.slope), _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)))),
      _mm256_set1_ps(run.tolerance_m));
  return static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(dz, limit, _CMP_GT_OQ)));
}

}  // namespace

__attribute__((target("avx2"))) unsigned run_ground_tests_avx2(const GroundTestRun& run) noexcept {
  const GroupMasks m = group_masks(run);
  const std::ptrdiff_t s = run.row_stride;
  unsigned fail = m.left != 0 ? near8(run, -1) & m.left : 0u;
  if (m.right != 0) fail |= near8(run, 1) & m.right;
  if (m.up != 0) fail |= near8(run, s) & m.up;
  if (m.down != 0) fail |= near8(run, -s) & m.down;
  if (m.up_ground != 0) fail |= steep8(run, s) & m.up_ground;
  if (m.down_ground != 0) fail |= steep8(run, -s) & m.down_ground;
  return ~fail & 0xffu;
}

unsigned run_ground_tests(const GroundTestRun& run) noexcept {
  return kAvx2 ? run_ground_tests_avx2(run) : run_ground_tests_sse2(run);
}
#else
unsigned run_ground_tests_avx2(const GroundTestRun& run) noexcept { return run_ground_tests_sse2(run); }
unsigned run_ground_tests(const GroundTestRun& run) noexcept { return run_ground_tests_sse2(run); }
#endif

}  // namespace drivable::pipeline

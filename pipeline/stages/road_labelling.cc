#include "pipeline/stages/road_labelling.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "pipeline/stages/road_area_fill.h"

namespace drivable::pipeline {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kDegToRad = kPi / 180.0f;
// Beams that point down by less than this never meet the ground within a useful distance.
constexpr float kMinDepressionDeg = 0.2f;

int find_root(std::span<int32_t> parent, int32_t i) noexcept {
  while (parent[static_cast<std::size_t>(i)] != i) {
    const auto ui = static_cast<std::size_t>(i);
    parent[ui] = parent[static_cast<std::size_t>(parent[ui])];  // path halving
    i = parent[ui];
  }
  return i;
}

void unite(std::span<int32_t> parent, int32_t a, int32_t b) noexcept {
  const int32_t ra = find_root(parent, a), rb = find_root(parent, b);
  if (ra == rb) return;
  // The smaller index becomes the root, so the result does not depend on the visiting order.
  if (ra < rb) {
    parent[static_cast<std::size_t>(rb)] = ra;
  } else {
    parent[static_cast<std::size_t>(ra)] = rb;
  }
}

}  // namespace

float flat_ground_distance(float elevation_deg, float height_m, float max_distance_m) noexcept {
  if (elevation_deg > -kMinDepressionDeg || height_m <= 0.0f) return max_distance_m;
  return std::min(max_distance_m, height_m / std::tan(-elevation_deg * kDegToRad));
}

void distance_thresholds(std::span<const float> row_elevation_deg, int cols, float height_m, float tilt_deg,
                         float factor, float max_distance_m, std::span<float> s_dth) noexcept {
  const float step_rad = 2.0f * kPi / static_cast<float>(std::max(cols, 1));
  for (std::size_t r = 0; r < row_elevation_deg.size(); ++r) {
    const float e = row_elevation_deg[r];
    const float d = std::max(flat_ground_distance(e - tilt_deg, height_m, max_distance_m),
                             flat_ground_distance(e + tilt_deg, height_m, max_distance_m));
    s_dth[r] = factor * d * step_rad;
  }
}

void neighbour_strides(std::span<const float> row_elevation_deg, int cols, float height_m, float tilt_deg,
                       float min_spacing_m, float max_distance_m, std::span<int32_t> stride) noexcept {
  const float step_rad = 2.0f * kPi / static_cast<float>(std::max(cols, 1));
  for (std::size_t r = 0; r < row_elevation_deg.size(); ++r) {
    const float e = row_elevation_deg[r];
    // The nearer side of a tilted sensor has the smaller spacing.
    const float d = std::min(flat_ground_distance(e - tilt_deg, height_m, max_distance_m),
                             flat_ground_distance(e + tilt_deg, height_m, max_distance_m));
    const float spacing = d * step_rad;
    int s = 1;
    if (spacing > 0.0f && spacing < min_spacing_m) {
      s = static_cast<int>(std::ceil(min_spacing_m / spacing));
    } else if (!(spacing > 0.0f)) {
      s = kMaxNeighbourStride;
    }
    stride[r] = std::clamp(s, 1, kMaxNeighbourStride);
  }
}

float blind_radius(float lowest_elevation_deg, float height_m, float margin_m, float max_distance_m) noexcept {
  return flat_ground_distance(lowest_elevation_deg, height_m, max_distance_m) + margin_m;
}

namespace {

// Two range-map neighbours (heights in metres) are close enough to be connected (kMaxLinkStepM).
bool close_heights(float a, float b, float max_step_m) noexcept { return std::fabs(a - b) <= max_step_m; }

// Per-pixel link bits of up to 64 consecutive pixels of one row (bit j = column c0 + j): candidate; linked to the
// pixel before in the row (h); linked to the pixel below (v); the pixel below linked to the one before it (hb).
struct LinkBits {
  uint64_t candidate = 0, h = 0, v = 0, hb = 0;
};

// The stricter step of links across rings at ring ramps (mark_ring_ramps); an empty `ramp` has none.
struct RampLinks {
  std::span<const uint8_t> ramp;
  float step_m = 0.0f;
};

void scalar_link_bits(std::span<const uint8_t> cand, std::span<const float> z, float step, const RampLinks& ramps,
                      std::size_t i, bool first, bool has_below, std::size_t ucols, int bit, LinkBits& b) noexcept {
  if (!cand[i]) return;
  const uint64_t one = uint64_t{1} << bit;
  b.candidate |= one;
  if (!first && cand[i - 1] && close_heights(z[i], z[i - 1], step)) b.h |= one;
  if (!has_below) return;
  const std::size_t below = i - ucols;
  const bool here_lower = z[i] <= z[below];
  const bool ramp = !ramps.ramp.empty() && (ramps.ramp[here_lower ? i : below] != 0 ||
                                            ramps.ramp[here_lower ? below : i] == kRampBothWays);
  if (cand[below] && close_heights(z[i], z[below], ramp ? ramps.step_m : step)) b.v |= one;
  if (!first && cand[below] && cand[below - 1] && close_heights(z[below - 1], z[below], step)) b.hb |= one;
}

#if defined(__SSE2__)
// Bit j set where bytes[j] != 0, j < 16.
unsigned nonzero16(const uint8_t* bytes) noexcept {
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(bytes));
  return ~static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128()))) & 0xffffu;
}

// Bit j set where |a[j] - b[j]| <= step, j < 16 (the operations of close_heights).
unsigned close16(const float* a, const float* b, __m128 step) noexcept {
  const __m128 sign = _mm_set1_ps(-0.0f);
  unsigned bits = 0;
  for (int q = 0; q < 16; q += 4) {
    const __m128 d = _mm_andnot_ps(sign, _mm_sub_ps(_mm_loadu_ps(a + q), _mm_loadu_ps(b + q)));
    bits |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(d, step))) << q;
  }
  return bits;
}

// Bit j set where bytes[j] == value, j < 16.
unsigned equal16(const uint8_t* bytes, uint8_t value) noexcept {
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(bytes));
  return static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_set1_epi8(static_cast<char>(value)))));
}

// Bit j set where a[j] <= b[j], j < 16.
unsigned lower_or_equal16(const float* a, const float* b) noexcept {
  unsigned bits = 0;
  for (int q = 0; q < 16; q += 4) {
    bits |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(_mm_loadu_ps(a + q), _mm_loadu_ps(b + q)))) << q;
  }
  return bits;
}

// scalar_link_bits for sixteen pixels i .. i + 15 of one row that have a pixel before them in the row.
void link_bits16(std::span<const uint8_t> cand, std::span<const float> z, __m128 step, std::span<const uint8_t> ramp,
                 __m128 ramp_step, std::size_t i, bool has_below, std::size_t ucols, int bit, LinkBits& b) noexcept {
  const unsigned c = nonzero16(cand.data() + i);
  // Without a candidate every bit is 0 but hb, which only counts with v (link_components), so it may stay 0 too.
  if (c == 0) return;
  const unsigned h = c & nonzero16(cand.data() + i - 1) & close16(z.data() + i, z.data() + i - 1, step);
  b.candidate |= uint64_t{c} << bit;
  b.h |= uint64_t{h} << bit;
  if (!has_below) return;
  const std::size_t below = i - ucols;
  const unsigned cb = nonzero16(cand.data() + below);
  unsigned close = close16(z.data() + i, z.data() + below, step);
  if (!ramp.empty()) {
    const unsigned here_lower = lower_or_equal16(z.data() + i, z.data() + below);
    const unsigned any_i = nonzero16(ramp.data() + i), any_b = nonzero16(ramp.data() + below);
    const unsigned both_i = equal16(ramp.data() + i, kRampBothWays), both_b = equal16(ramp.data() + below, kRampBothWays);
    const unsigned on_ramp = (here_lower & (any_i | both_b)) | (~here_lower & (any_b | both_i));
    if (on_ramp != 0) close = (close & ~on_ramp) | (close16(z.data() + i, z.data() + below, ramp_step) & on_ramp);
  }
  const unsigned v = c & cb & close;
  const unsigned hb = cb & nonzero16(cand.data() + below - 1) & close16(z.data() + below - 1, z.data() + below, step);
  b.v |= uint64_t{v} << bit;
  b.hb |= uint64_t{hb} << bit;
}
#endif

// Link bits of columns c0 .. c0 + count - 1 (count <= 64) of row r; without `vertical`, only candidate and h.
LinkBits link_bits(std::span<const uint8_t> cand, std::span<const float> z, float step, int r, int cols, int c0,
                   int count, bool vertical = true, const RampLinks& ramps = {}) noexcept {
  const bool has_below = vertical && r > 0;
  LinkBits b;
  const auto ucols = static_cast<std::size_t>(cols);
  const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
  int j = 0;
#if defined(__SSE2__)
  if (count == 64) {
    // A block without candidates has no bits but hb, which only counts with v (link_components): all 0 (about half
    // the blocks of a scan, the beams above the horizon and the columns beyond the road).
    const uint8_t* block = cand.data() + row0 + static_cast<std::size_t>(c0);
    const auto load = [&](int q) noexcept { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(block + q)); };
    const __m128i any = _mm_or_si128(_mm_or_si128(load(0), load(16)), _mm_or_si128(load(32), load(48)));
    if (_mm_movemask_epi8(_mm_cmpeq_epi8(any, _mm_setzero_si128())) == 0xffff) return b;
  }
  const __m128 vstep = _mm_set1_ps(step);
  const __m128 vramp = _mm_set1_ps(ramps.step_m);
  for (; j + 16 <= count; j += 16) {
    if (c0 + j == 0) {  // the row's first pixel has no pixel before it: per pixel
      for (int q = j; q < j + 16; ++q) {
        scalar_link_bits(cand, z, step, ramps, row0 + static_cast<std::size_t>(c0 + q), c0 + q == 0, has_below, ucols,
                         q, b);
      }
      continue;
    }
    link_bits16(cand, z, vstep, ramps.ramp, vramp, row0 + static_cast<std::size_t>(c0 + j), has_below, ucols, j, b);
  }
#endif
  for (; j < count; ++j) {
    scalar_link_bits(cand, z, step, ramps, row0 + static_cast<std::size_t>(c0 + j), c0 + j == 0, has_below, ucols, j,
                     b);
  }
  return b;
}

// Calls f(first, end, starts) for every run segment of a block (count pixels, link bits b): bits first .. end - 1
// are candidates of one run (every bit after the first has h); `starts` is false for a segment that continues the
// run of the block before.
template <typename F>
void for_each_segment(const LinkBits& b, int count, F f) noexcept {
  for (uint64_t rest = b.candidate; rest != 0;) {
    const int first = std::countr_zero(rest);
    const uint64_t beyond = first == 63 ? 0 : ~b.h & (~uint64_t{0} << (first + 1));
    const int end = beyond == 0 ? count : std::min(count, std::countr_zero(beyond));
    f(first, end, ((b.h >> first) & 1u) == 0);
    rest = end >= 64 ? 0 : rest & (~uint64_t{0} << end);
  }
}

// The union-find forest of the candidates' 4-connected components (links as keep_large_components). A row is taken
// one run of horizontally linked candidates at a time: every pixel of a run points straight at the run's first
// pixel, so only the links to the row below and the wrap link need unions, and a link down is skipped when the
// previous pixel of the run is linked down and the pixel below is linked to the one before it (already one set).
// The links are bit masks of 64 pixels. parent[x] <= x throughout (unite keeps the smaller root), which
// flatten_and_count relies on. Entries of pixels that are not candidates are not written.
void link_components(std::span<const uint8_t> candidate, std::span<const float> z, float max_step_m, int rows,
                     int cols, const RampLinks& ramps, std::span<int32_t> parent) noexcept {
  const auto ucols = static_cast<std::size_t>(cols);
  for (int r = 0; r < rows; ++r) {
    const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
    int32_t start = -1;      // first pixel of the current run
    uint64_t down_carry = 0;  // v of the block's previous pixel
    for (int c0 = 0; c0 < cols; c0 += 64) {
      const int count = std::min(64, cols - c0);
      const LinkBits b = link_bits(candidate, z, max_step_m, r, cols, c0, count, true, ramps);
      const auto base = static_cast<int32_t>(row0) + c0;
      for_each_segment(b, count, [&](int first, int end, bool starts) noexcept {
        if (starts) start = base + first;
        std::fill(parent.begin() + base + first, parent.begin() + base + end, start);
      });
      const uint64_t previous_down = (b.v << 1) | down_carry;
      for (uint64_t need = b.v & ~(b.h & previous_down & b.hb); need != 0; need &= need - 1) {
        const int32_t i = base + std::countr_zero(need);
        unite(parent, parent[static_cast<std::size_t>(i)], i - cols);
      }
      down_carry = b.v >> 63;
    }
    const std::size_t last = row0 + ucols - 1;
    if (cols > 1 && candidate[row0] && candidate[last] && close_heights(z[last], z[row0], max_step_m)) {
      unite(parent, static_cast<int32_t>(row0), static_cast<int32_t>(last));
    }
  }
}

// size[root] counts the pixels of a component; the anchor flags ride in its high bits, and the sign bit marks a
// component that is kept.
constexpr int32_t kAnchored = 1 << 30, kAhead = 1 << 29, kCount = kAhead - 1;
constexpr int32_t kKept = std::numeric_limits<int32_t>::min();

// The anchors of up to 64 consecutive points (bit j = pixel i0 + j; metres, vehicle frame; a point beyond the
// radius anchors nothing): near (|z| <= band) and ahead (the corridor test), as ComponentAnchor describes.
struct AnchorBits {
  uint64_t near = 0, ahead = 0;
};

AnchorBits anchor_bits(const PointsView& points, const ComponentAnchor& anchor, std::size_t i0, int count) noexcept {
  const float r2 = anchor.radius_m * anchor.radius_m;
  AnchorBits a;
  int j = 0;
#if defined(__SSE2__)
  // The scalar tests below, four points at a time with the same operations.
  const __m128 sign = _mm_set1_ps(-0.0f), vr2 = _mm_set1_ps(r2), band = _mm_set1_ps(anchor.band_m);
  const __m128 half_width = _mm_set1_ps(anchor.corridor_half_width_m), grade = _mm_set1_ps(anchor.corridor_grade);
  for (; j + 4 <= count; j += 4) {
    const std::size_t i = i0 + static_cast<std::size_t>(j);
    const __m128 x = _mm_loadu_ps(points.x.data() + i), y = _mm_loadu_ps(points.y.data() + i);
    const __m128 az = _mm_andnot_ps(sign, _mm_loadu_ps(points.z.data() + i));
    const __m128 near = _mm_cmpngt_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), vr2);
    const __m128 ahead = _mm_and_ps(
        near, _mm_and_ps(_mm_cmple_ps(_mm_andnot_ps(sign, y), half_width),
                         _mm_cmple_ps(az, _mm_add_ps(band, _mm_mul_ps(grade, _mm_andnot_ps(sign, x))))));
    a.near |= uint64_t{static_cast<unsigned>(_mm_movemask_ps(_mm_and_ps(near, _mm_cmple_ps(az, band))))} << j;
    a.ahead |= uint64_t{static_cast<unsigned>(_mm_movemask_ps(ahead))} << j;
  }
#endif
  for (; j < count; ++j) {
    const std::size_t i = i0 + static_cast<std::size_t>(j);
    const float x = points.x[i], y = points.y[i], z = points.z[i];
    if (x * x + y * y > r2) continue;
    if (std::fabs(z) <= anchor.band_m) a.near |= uint64_t{1} << j;
    if (std::fabs(y) <= anchor.corridor_half_width_m && std::fabs(z) <= anchor.band_m + anchor.corridor_grade * std::fabs(x))
      a.ahead |= uint64_t{1} << j;
  }
  return a;
}

// Bits first .. end - 1 (end <= 64).
uint64_t bit_range(int first, int end) noexcept {
  const uint64_t below_end = end >= 64 ? ~uint64_t{0} : (uint64_t{1} << end) - 1;
  return below_end & (~uint64_t{0} << first);
}

// One run at a time in index order (the runs of link_components, found again from the same link bits): points
// every run start at its root (a root is the first run start of its set met in index order, and every other run
// start's parent is an earlier run start already pointed at its root) and accumulates size[root] (pixels and
// anchor flags). Consecutive runs of one component are summed locally and added once. Entries of `size` other than
// the roots' are not written; pixels that are not run starts keep pointing at their run's start.
void flatten_and_count(std::span<const uint8_t> candidate, const PointsView& points, float max_step_m, int rows,
                       int cols, const ComponentAnchor& anchor, std::span<int32_t> parent, std::span<int32_t> size) noexcept {
  int32_t current = -1, pixels = 0;  // the component being summed
  int32_t flags = 0;                 // anchor flags of its pixels
  const auto flush = [&]() noexcept {
    if (current < 0) return;
    int32_t& s = size[static_cast<std::size_t>(current)];
    s = (s + pixels) | flags;
  };
  for (int r = 0; r < rows; ++r) {
    for (int c0 = 0; c0 < cols; c0 += 64) {
      const int count = std::min(64, cols - c0);
      const LinkBits b = link_bits(candidate, points.z, max_step_m, r, cols, c0, count, false);
      if (b.candidate == 0) continue;
      const std::size_t base = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c0);
      const AnchorBits a = anchor_bits(points, anchor, base, count);
      for_each_segment(b, count, [&](int first, int end, bool starts) noexcept {
        if (starts) {
          const std::size_t s = base + static_cast<std::size_t>(first);
          const int32_t p = parent[s];
          int32_t root = p;
          if (static_cast<std::size_t>(p) == s) {
            size[s] = 0;
          } else {
            root = parent[static_cast<std::size_t>(p)];
            parent[s] = root;
          }
          if (root != current) {
            flush();
            current = root;
            pixels = 0;
            flags = 0;
          }
        }
        const uint64_t m = bit_range(first, end);
        pixels += end - first;
        flags |= ((a.near & m) != 0 ? kAnchored : 0) | ((a.ahead & m) != 0 ? kAhead : 0);
      });
    }
  }
  flush();
}

// The strongest anchor flag (kAhead over kAnchored over 0) of the components with at least min_pixels pixels, from
// their roots (candidates with parent[i] == i), in index order.
int32_t strongest_anchor(std::span<const uint8_t> candidate, std::span<const int32_t> parent,
                         std::span<const int32_t> size, int min_pixels) noexcept {
  int32_t required = 0;
  // false: kAhead found, nothing stronger exists.
  const auto visit = [&](std::size_t i) noexcept {
    if (static_cast<std::size_t>(parent[i]) != i) return true;
    const int32_t s = size[i];
    if ((s & kCount) < min_pixels) return true;
    if (s & kAhead) {
      required = kAhead;
      return false;
    }
    if (s & kAnchored) required = kAnchored;
    return true;
  };
  const std::size_t n = candidate.size();
  std::size_t i = 0;
#if defined(__SSE2__)
  // Sixteen candidates per compare: most of the map is not candidate.
  for (; i + 16 <= n; i += 16) {
    for (unsigned bits = nonzero16(candidate.data() + i); bits != 0; bits &= bits - 1) {
      if (!visit(i + static_cast<std::size_t>(std::countr_zero(bits)))) return required;
    }
  }
#endif
  for (; i < n; ++i) {
    if (candidate[i] && !visit(i)) return required;
  }
  return required;
}

}  // namespace

namespace {

uint8_t ring_ramp_value(const float* range, const float* z, std::size_t i) noexcept {
  const std::size_t a = i - kRampHalfSpan, e = i + kRampHalfSpan;
  const bool both = range[a] > 0.0f && range[e] > 0.0f;
  if (!both || std::fabs(z[e] - z[a]) <= kRampRiseM) return 0;
  return range[i] < kRampBothWaysRangeM ? kRampBothWays : kRampBelowOnly;
}

#if defined(__SSE2__)
// The masks of ring_ramp_value for the four pixels from i: ramp (all ones where the value is not 0) and near.
struct RampMasks {
  __m128i ramp, near;
};
inline RampMasks ring_ramp_masks4(const float* range, const float* z, std::size_t i) noexcept {
  const __m128 zero = _mm_setzero_ps();
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  const __m128 ra = _mm_loadu_ps(range + i - kRampHalfSpan), re = _mm_loadu_ps(range + i + kRampHalfSpan);
  const __m128 both = _mm_and_ps(_mm_cmpgt_ps(ra, zero), _mm_cmpgt_ps(re, zero));
  const __m128 rise = _mm_and_ps(_mm_sub_ps(_mm_loadu_ps(z + i + kRampHalfSpan), _mm_loadu_ps(z + i - kRampHalfSpan)),
                                 abs_mask);
  // Not (|rise| <= kRampRiseM): a NaN height difference is a ramp, as in the scalar test.
  const __m128 ramp = _mm_and_ps(both, _mm_cmpnle_ps(rise, _mm_set1_ps(kRampRiseM)));
  const __m128 near = _mm_cmplt_ps(_mm_loadu_ps(range + i), _mm_set1_ps(kRampBothWaysRangeM));
  return {_mm_castps_si128(ramp), _mm_castps_si128(near)};
}
#endif

}  // namespace

void mark_ring_ramps(const PointsView& points, int rows, int cols, std::span<uint8_t> ramp) noexcept {
  static_assert(kRampBelowOnly == 1 && kRampBothWays == 2, "the vector path computes 1 + near");
  const auto ucols = static_cast<std::size_t>(std::max(cols, 0));
  const float* range = points.range_m.data();
  const float* z = points.z.data();
  for (int r = 0; r < rows; ++r) {
    const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
    std::fill_n(ramp.begin() + static_cast<std::ptrdiff_t>(row0), ucols, uint8_t{0});
    std::size_t c = kRampHalfSpan;
#if defined(__SSE2__)
    // Sixteen pixels at a time: the masks of four groups of four packed to bytes; value = ramp & (1 - near), where
    // near is -1 or 0: 2 near the sensor, 1 beyond.
    for (; c + 16 + kRampHalfSpan <= ucols; c += 16) {
      const std::size_t i = row0 + c;
      const RampMasks m0 = ring_ramp_masks4(range, z, i), m1 = ring_ramp_masks4(range, z, i + 4);
      const RampMasks m2 = ring_ramp_masks4(range, z, i + 8), m3 = ring_ramp_masks4(range, z, i + 12);
      const __m128i ramp8 = _mm_packs_epi16(_mm_packs_epi32(m0.ramp, m1.ramp), _mm_packs_epi32(m2.ramp, m3.ramp));
      const __m128i near8 = _mm_packs_epi16(_mm_packs_epi32(m0.near, m1.near), _mm_packs_epi32(m2.near, m3.near));
      const __m128i value = _mm_and_si128(ramp8, _mm_sub_epi8(_mm_set1_epi8(1), near8));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(ramp.data() + i), value);
    }
#endif
    for (; c + kRampHalfSpan < ucols; ++c) ramp[row0 + c] = ring_ramp_value(range, z, row0 + c);
  }
}

int keep_large_components(std::span<const uint8_t> candidate, const PointsView& points, float max_step_m, int rows,
                          int cols, int min_pixels, const ComponentAnchor& anchor, std::span<int32_t> parent,
                          std::span<int32_t> size, std::span<uint8_t> road, std::span<const uint8_t> ramp) noexcept {
  const std::size_t n = candidate.size();
  const int map_rows = cols > 0 ? std::min(std::max(rows, 0), static_cast<int>(n / static_cast<std::size_t>(cols))) : 0;
  const std::size_t grid = static_cast<std::size_t>(map_rows) * static_cast<std::size_t>(std::max(cols, 0));
  const std::span<const uint8_t> map_ramp = ramp.size() >= grid ? ramp : std::span<const uint8_t>();
  link_components(candidate, points.z, max_step_m, map_rows, cols, RampLinks{map_ramp, kMaxRampLinkStepM}, parent);
  flatten_and_count(candidate, points, max_step_m, map_rows, cols, anchor, parent, size);
  // Pixels past the range map (a longer candidate span) are components of their own.
  for (std::size_t i = grid; i < n; ++i) {
    parent[i] = static_cast<int32_t>(i);
    if (!candidate[i]) continue;
    const AnchorBits a = anchor_bits(points, anchor, i, 1);
    size[i] = 1 | (a.near != 0 ? kAnchored : 0) | (a.ahead != 0 ? kAhead : 0);
  }
  // The strongest anchor any large component has decides which components are kept.
  const int32_t required = strongest_anchor(candidate, parent, size, min_pixels);
  // A root is its component's first pixel: it is decided there, before the other pixels read the decision.
  const auto kept_root = [&](std::size_t root) noexcept {
    if (static_cast<std::size_t>(parent[root]) == root) {
      const int32_t s = size[root];
      if (s >= 0 && (s & kCount) >= min_pixels && (s & required) == required) size[root] = s | kKept;
    }
    return size[root] < 0;
  };
  int kept = 0;
  for (int r = 0; r < map_rows; ++r) {
    bool keep = false;  // the decision of the current run (which may continue into the next block)
    for (int c0 = 0; c0 < cols; c0 += 64) {
      const int count = std::min(64, cols - c0);
      const std::size_t base = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c0);
      std::fill_n(road.begin() + static_cast<std::ptrdiff_t>(base), count, uint8_t{0});
      const LinkBits b = link_bits(candidate, points.z, max_step_m, r, cols, c0, count, false);
      for_each_segment(b, count, [&](int first, int end, bool starts) noexcept {
        if (starts) keep = kept_root(static_cast<std::size_t>(parent[base + static_cast<std::size_t>(first)]));
        if (!keep) return;
        std::fill(road.begin() + static_cast<std::ptrdiff_t>(base) + first, road.begin() + static_cast<std::ptrdiff_t>(base) + end, uint8_t{1});
        kept += end - first;
      });
    }
  }
  for (std::size_t i = grid; i < n; ++i) {
    const bool keep = candidate[i] && kept_root(i);
    road[i] = keep ? 1 : 0;
    kept += keep ? 1 : 0;
  }
  return kept;
}

int adopt_field_components(std::span<const uint8_t> candidate, std::span<const int32_t> parent,
                           std::span<const int32_t> size, int min_pixels, int min_seeds,
                           std::span<const int32_t> seeds, std::span<uint8_t> road) noexcept {
  // A root's parent is itself and a run start's parent is its root (flatten_and_count), so two steps reach the root
  // from any candidate.
  const auto root_of = [&](std::size_t i) noexcept {
    return static_cast<std::size_t>(parent[static_cast<std::size_t>(parent[i])]);
  };
  std::array<std::size_t, kMaxFieldComponents> roots{};
  std::array<int, kMaxFieldComponents> votes{};
  int found = 0;
  for (const int32_t seed : seeds) {
    const auto i = static_cast<std::size_t>(seed);
    if (i >= candidate.size() || !candidate[i] || road[i]) continue;
    const std::size_t root = root_of(i);
    const int32_t s = size[root];
    if (s < 0 || (s & kCount) < min_pixels) continue;  // kept already, or small
    const auto* at = std::find(roots.begin(), roots.begin() + found, root);
    if (at != roots.begin() + found) {
      ++votes[static_cast<std::size_t>(at - roots.begin())];
    } else if (found < kMaxFieldComponents) {
      votes[static_cast<std::size_t>(found)] = 1;
      roots[static_cast<std::size_t>(found++)] = root;
    }
  }
  // Only components that the walks of min_seeds columns reach: one misread return opens no field.
  int kept = 0;
  for (int k = 0; k < found; ++k) {
    if (votes[static_cast<std::size_t>(k)] >= min_seeds) roots[static_cast<std::size_t>(kept++)] = roots[static_cast<std::size_t>(k)];
  }
  found = kept;
  if (found == 0) return 0;
  int adopted = 0;
  const std::size_t n = candidate.size();
  const auto visit = [&](std::size_t i) noexcept {
    if (road[i]) return;
    const std::size_t root = root_of(i);
    if (std::find(roots.begin(), roots.begin() + found, root) == roots.begin() + found) return;
    road[i] = kFieldRoad;
    ++adopted;
  };
  std::size_t i = 0;
#if defined(__SSE2__)
  for (; i + 16 <= n; i += 16) {
    for (unsigned bits = nonzero16(candidate.data() + i); bits != 0; bits &= bits - 1) {
      visit(i + static_cast<std::size_t>(std::countr_zero(bits)));
    }
  }
#endif
  for (; i < n; ++i) {
    if (candidate[i]) visit(i);
  }
  return adopted;
}

namespace {
int profile_bin(float x) noexcept {
  const float b = std::floor(x / kGradeProfileBinM) + static_cast<float>(kGradeProfileBins / 2);
  return b >= 0.0f && b < static_cast<float>(kGradeProfileBins) ? static_cast<int>(b) : -1;
}
}  // namespace

void GradeProfile::build(const PointsView& points, std::span<const uint8_t> point_label, float half_width_m) noexcept {
  known.fill(0);
  const std::size_t n = std::min(points.size(), point_label.size());
  const auto ground = static_cast<uint8_t>(PointLabel::kGround);
  const auto take = [&](std::size_t i) noexcept {
    if (point_label[i] != ground || !(points.range_m[i] > 0.0f) || !(std::abs(points.y[i]) <= half_width_m)) return;
    const int b = profile_bin(points.x[i]);
    if (b < 0) return;
    const auto ub = static_cast<std::size_t>(b);
    if (!known[ub] || points.z[i] < z[ub]) {
      known[ub] = 1;
      x[ub] = points.x[i];
      z[ub] = points.z[i];
    }
  };
  std::size_t i = 0;
#if defined(__SSE2__)
  // Most pixels lie off the vehicle's path: four at a time, only those with |y| <= half_width_m go on.
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)), half = _mm_set1_ps(half_width_m);
  for (; i + 4 <= n; i += 4) {
    auto on_path = static_cast<unsigned>(
        _mm_movemask_ps(_mm_cmple_ps(_mm_and_ps(_mm_loadu_ps(points.y.data() + i), abs_mask), half)));
    for (; on_path != 0; on_path &= on_path - 1) take(i + static_cast<std::size_t>(std::countr_zero(on_path)));
  }
#endif
  for (; i < n; ++i) take(i);
  int16_t last = -1;
  for (std::size_t b = 0; b < known.size(); ++b) {
    if (known[b]) last = static_cast<int16_t>(b);
    below[b] = last;
  }
  last = -1;
  for (std::size_t b = known.size(); b-- > 0;) {
    if (known[b]) last = static_cast<int16_t>(b);
    above[b] = last;
  }
}

bool GradeProfile::height_at(float qx, float& qz) const noexcept {
  const int b = profile_bin(qx);
  if (b < 0) return false;
  const int window = static_cast<int>(std::ceil(kGradeProfileMaxGapM / kGradeProfileBinM));
  const auto ub = static_cast<std::size_t>(b);
  // The known sample with the largest x <= qx and the one with the smallest x >= qx: bins are ordered along x, so
  // they lie in bin b or the nearest known bin below (above) it. Then the window and the gap as a search would.
  int lo = known[ub] && x[ub] <= qx ? b : (b > 0 ? below[ub - 1] : -1);
  int hi = known[ub] && x[ub] >= qx ? b : (b + 1 < kGradeProfileBins ? above[ub + 1] : -1);
  if (lo >= 0 && (b - lo > window || !(qx - x[static_cast<std::size_t>(lo)] <= kGradeProfileMaxGapM))) lo = -1;
  if (hi >= 0 && (hi - b > window || !(x[static_cast<std::size_t>(hi)] - qx <= kGradeProfileMaxGapM))) hi = -1;
  if (lo >= 0 && hi >= 0 && x[static_cast<std::size_t>(hi)] - x[static_cast<std::size_t>(lo)] <= kGradeProfileMaxGapM) {
    const float x0 = x[static_cast<std::size_t>(lo)], x1 = x[static_cast<std::size_t>(hi)];
    const float z0 = z[static_cast<std::size_t>(lo)], z1 = z[static_cast<std::size_t>(hi)];
    qz = x1 > x0 ? z0 + (z1 - z0) * (qx - x0) / (x1 - x0) : std::min(z0, z1);
    return true;
  }
  int near = lo >= 0 ? lo : hi;
  if (lo >= 0 && hi >= 0 && x[static_cast<std::size_t>(hi)] - qx < qx - x[static_cast<std::size_t>(lo)]) near = hi;
  if (near < 0 || std::abs(x[static_cast<std::size_t>(near)] - qx) > kGradeProfileNearM) return false;
  qz = z[static_cast<std::size_t>(near)];
  return true;
}

namespace {

constexpr std::size_t kNoStop = ~std::size_t{0};  // road_area: no return ended the walk

// E21: the row of the first field pixel (road value kFieldRoad) of column c from row r on, reached over returns
// that are ground or short vegetation (at least one of them vegetation) within kFieldBridgeM of (x, y); up to
// kRoadWalkSkip obstacle returns less than kOccluderMinRiseM above the lowest other return before them are tufts
// (grass tops above the ground model) and crossed. -1 if there is none.
int field_bridge(const PointsView& points, std::span<const uint8_t> road, std::span<const uint8_t> point_label,
                 const RoadGradeWalk& walk, int c, int cols, int r, int rows, float x, float y) noexcept {
  bool vegetation_seen = false;
  int tufts = 0;
  float lowest = std::numeric_limits<float>::infinity();
  for (int rr = r; rr < rows; ++rr) {
    const std::size_t j = static_cast<std::size_t>(rr) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
    if (!(points.range_m[j] > 0.0f)) continue;
    if (road[j] == kFieldRoad) return vegetation_seen ? rr : -1;
    const float dx = points.x[j] - x, dy = points.y[j] - y;
    if (dx * dx + dy * dy > kFieldBridgeM * kFieldBridgeM) return -1;
    const uint8_t vegetation = walk.vegetation_at(points.x[j], points.y[j]);
    if (vegetation == kTallVegetation) return -1;
    if (point_label[j] == static_cast<uint8_t>(PointLabel::kObstacle)) {
      if (++tufts > kRoadWalkSkip || !(points.z[j] < lowest + kOccluderMinRiseM)) return -1;  // none before: -1
      continue;
    }
    if (vegetation == kShortVegetation) {
      vegetation_seen = true;
    } else if (point_label[j] != static_cast<uint8_t>(PointLabel::kGround)) {
      return -1;
    }
    lowest = std::min(lowest, points.z[j]);
  }
  return -1;
}

// E25: a walk that E14 paused over obstacle returns and that cannot resume at row `row` may still bridge to a field
// (E21) from that row, when the highest return paused over stood less than kOccluderMinRiseM above the last road
// point: grass tufts and a verge's face, which Eq. 4 labels obstacle (E14's rise vetted them as the bridge vets its
// tufts, against the road's height). Something standing (a car, a pole) hides what lies behind it and is no verge.
// The row to bridge from, or -1 (no pause, or not a low one).
int low_pause_bridge_row(std::size_t pending, int row, float occluder_rise) noexcept {
  if (pending == kNoStop || row < 0 || !(occluder_rise < kOccluderMinRiseM)) return -1;
  return row;
}

// Whether the straight line from (px, py) to (qx, qy), sampled every half cell (q's cell included), meets a step
// cell, or an obstacle cell when `obstacles`, or leaves the grid.
bool line_blocked(const RoadGradeWalk& w, float px, float py, float qx, float qy, bool obstacles) noexcept {
  const float d = std::hypot(qx - px, qy - py);
  const int n = static_cast<int>(std::ceil(d / (0.5f * w.grid.cell_m)));
  for (int k = 1; k <= n; ++k) {
    const float u = static_cast<float>(k) / static_cast<float>(n);
    const int cell = w.grid.cell_of(px + u * (qx - px), py + u * (qy - py));
    if (cell < 0) return true;
    const auto ci = static_cast<std::size_t>(cell);
    if (w.step_cell[ci] || (obstacles && w.obstacle_cell[ci])) return true;
  }
  return false;
}

// E12: q goes on from p at a drivable grade with no step or obstacle cell on the line between them.
// E20: off_road (past short vegetation), anywhere, not only in the corridor.
// E29: off the corridor, q, p when it lies off the corridor too, and the lowest return of every cell on the line
// between them lie at the height of the corridor's grade at their x (profile; no profile: q is not accepted).
bool continues_grade(const RoadGradeWalk& w, const GradeProfile* profile, float px, float py, float pz, float qx,
                     float qy, float qz, bool off_road) noexcept {
  bool aside = false;
  if (!off_road && std::abs(qy) > w.corridor_half_width_m) {
    float road_z = 0.0f;
    if (profile == nullptr || !profile->height_at(qx, road_z) || std::abs(qz - road_z) > kGradeProfileTolM) return false;
    // p aside too (a road pixel that ran onto a sidewalk): it lies on the corridor's grade as well.
    if (std::abs(py) > w.corridor_half_width_m && profile->height_at(px, road_z) &&
        std::abs(pz - road_z) > kGradeProfileTolM)
      return false;
    aside = true;
  }
  const float d = std::hypot(qx - px, qy - py);
  if (std::abs(qz - pz) > std::max(kMaxLinkStepM, w.max_grade * d)) return false;
  const int n = static_cast<int>(std::ceil(d / (0.5f * w.grid.cell_m)));
  int last_cell = -1;
  for (int k = 1; k <= n; ++k) {
    const float u = static_cast<float>(k) / static_cast<float>(n);
    const float sx = px + u * (qx - px);
    const int cell = w.grid.cell_of(sx, py + u * (qy - py));
    if (cell < 0) return false;
    const auto ci = static_cast<std::size_t>(cell);
    if (w.step_cell[ci] || w.obstacle_cell[ci]) return false;
    // E29: aside, the returns on the way (other rings, other columns) lie at the corridor's grade too; a sidewalk
    // between p and q that no step cell marks stands a kerb above it.
    if (aside && cell != last_cell && ci < w.cell_min_z.size() && std::isfinite(w.cell_min_z[ci])) {
      float road_z = 0.0f;
      if (!profile->height_at(sx, road_z)) road_z = pz + u * (qz - pz);  // no sample near: the line from p to q
      if (std::abs(w.cell_min_z[ci] - road_z) > kGradeProfileTolM) return false;
    }
    last_cell = cell;
  }
  return true;
}

// E20: the row of the first short-vegetation return of column c after row r within kVegetationEdgeM (horizontal) of
// (x, y), with no tall vegetation before it; -1 if there is none.
int short_vegetation_ahead(const PointsView& points, const RoadGradeWalk& walk, int c, int cols, int r, int rows,
                           float x, float y) noexcept {
  for (int rr = r + 1; rr < rows; ++rr) {
    const std::size_t j = static_cast<std::size_t>(rr) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
    if (!(points.range_m[j] > 0.0f)) continue;
    const uint8_t vegetation = walk.vegetation_at(points.x[j], points.y[j]);
    const float dx = points.x[j] - x, dy = points.y[j] - y;
    if (dx * dx + dy * dy > kVegetationEdgeM * kVegetationEdgeM || vegetation == kTallVegetation) return -1;
    if (vegetation == kShortVegetation) return rr;
  }
  return -1;
}

// E20: whether the first `count` returns of column c from row r on are all short vegetation.
bool short_vegetation_run(const PointsView& points, const RoadGradeWalk& walk, int c, int cols, int r, int rows,
                          int count) noexcept {
  int seen = 0;
  for (int rr = r; rr < rows && seen < count; ++rr) {
    const std::size_t j = static_cast<std::size_t>(rr) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
    if (!(points.range_m[j] > 0.0f)) continue;
    if (walk.vegetation_at(points.x[j], points.y[j]) != kShortVegetation) return false;
    ++seen;
  }
  return seen == count;
}

// E30: whether the return at pixel `from` is the foot of a standing face: it, or a later return of its column within
// kFaceDepthM of its horizontal distance (the same vertical face), stands at least kOccluderMinRiseM above `road_z`.
bool standing_face_at(const PointsView& points, std::size_t from, int cols, int rows, float road_z) noexcept {
  const auto ucols = static_cast<std::size_t>(cols);
  const std::size_t end = static_cast<std::size_t>(rows) * ucols;
  const float d = std::hypot(points.x[from], points.y[from]);
  for (std::size_t j = from; j < end; j += ucols) {
    if (!(points.range_m[j] > 0.0f)) continue;
    if (std::abs(std::hypot(points.x[j], points.y[j]) - d) > kFaceDepthM) continue;
    if (points.z[j] - road_z >= kOccluderMinRiseM) return true;
  }
  return false;
}

}  // namespace

float walk_slope(const WalkPoint& back, const WalkPoint& last) noexcept {
  const float run = std::hypot(last.x - back.x, last.y - back.y);
  if (!(run >= kKerbSlopeMinRunM)) return 0.0f;
  return std::clamp((last.z - back.z) / run, -kRoadMaxGrade, kRoadMaxGrade);
}

bool walk_meets_kerb(const RoadGradeWalk& walk, const WalkPoint& last, float slope, const WalkPoint& q) noexcept {
  // In the corridor the road the vehicle is on goes on (E12's reading); rough ground there marks speckled steps.
  if (std::abs(q.y) <= walk.corridor_half_width_m) return false;
  const float expected = last.z + slope * std::hypot(q.x - last.x, q.y - last.y);
  if (!(std::abs(q.z - expected) > kKerbResidualM)) return false;
  // Steps only: past an occluder (E14) the line crosses its obstacle cells.
  return line_blocked(walk, last.x, last.y, q.x, q.y, false);
}

int road_area(const PointsView& points, std::span<const uint8_t> road, int rows, int cols, const PolarLut& lut,
              float blind_radius_m, std::span<float> scratch, std::span<uint8_t> area,
              std::span<const uint8_t> point_label, const RoadGradeWalk* grade, const GridShape* lut_grid) noexcept {
  const bool record_seeds = grade != nullptr && !grade->field_seeds.empty() && !point_label.empty();
  const bool bridge = grade != nullptr && grade->bridge_to_field && !point_label.empty();
  int seeds = 0;
  const auto bins_u = static_cast<std::size_t>(lut.bins);
  const std::span<float> boundary = scratch.first(bins_u);
  const std::span<float> blind = scratch.subspan(bins_u, bins_u);
  std::fill(boundary.begin(), boundary.end(), 0.0f);
  std::fill(blind.begin(), blind.end(), blind_radius_m);
  // E27: per bin the farthest reach of the columns without a hidden interval, and the interval (near, far) that no
  // column with one covers; far < 0 once two columns' intervals do not overlap (no hole in that bin).
  const bool holes = scratch.size() >= 5 * bins_u;
  const std::span<float> solid = holes ? scratch.subspan(2 * bins_u, bins_u) : std::span<float>();
  const std::span<float> hole_near = holes ? scratch.subspan(3 * bins_u, bins_u) : std::span<float>();
  const std::span<float> hole_far = holes ? scratch.subspan(4 * bins_u, bins_u) : std::span<float>();
  std::fill(solid.begin(), solid.end(), 0.0f);
  std::fill(hole_near.begin(), hole_near.end(), 0.0f);
  std::fill(hole_far.begin(), hole_far.end(), 0.0f);
  // E29: the corridor's grade, for the grade walk off the corridor.
  GradeProfile profile;
  const GradeProfile* profile_ptr = nullptr;
  if (grade != nullptr && !point_label.empty()) {
    profile.build(points, point_label, std::min(kGradeProfileHalfWidthM, grade->corridor_half_width_m));
    profile_ptr = &profile;
  }
  for (int c = 0; c < cols; ++c) {
    float reach2 = 0.0f;
    std::size_t far = 0;
    bool first = true;
    int skipped = 0;
    bool behind_obstacle = false;
    bool off_road = false;  // E20: past short vegetation
    bool seeded = false;    // E21: this column's field seed is written
    bool from_road = false;  // E21: the walk met a road point (seeds come only from walks that started on road)
    float occluder_rise = 0.0f;
    float last_x = 0.0f, last_y = 0.0f, last_z = 0.0f;
    WalkPoint back;          // E28: the walk point the column's grade is taken from
    bool have_back = false;
    std::size_t stop = kNoStop;     // the first return past the last road point, when the walk ended
    std::size_t pending = kNoStop;  // the first return skipped or paused over since the last road point
    float col_near = 0.0f, col_far = 0.0f;  // E27: this column's hidden interval (none while col_far is 0)
    for (int r = 0; r < rows; ++r) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
      if (!(points.range_m[i] > 0.0f)) continue;
      const bool first_return = first;
      if (first) {
        first = false;
        const auto b = static_cast<std::size_t>(azimuth_bin(points.y[i], points.x[i], lut.bins));
        blind[b] = std::min(blind[b], std::hypot(points.x[i], points.y[i]));
      }
      // E20: short vegetation is driven over (the height of the walk stays that of the soil before it); tall
      // vegetation ends the walk.
      const uint8_t vegetation =
          !road[i] && grade != nullptr ? grade->vegetation_at(points.x[i], points.y[i]) : uint8_t{0};
      if (!road[i] && vegetation == kTallVegetation && reach2 > 0.0f) {
        stop = pending != kNoStop ? pending : i;
        break;
      }
      if (!road[i] && vegetation == kShortVegetation && !behind_obstacle &&
          (reach2 > 0.0f ||
           (first_return && short_vegetation_run(points, *grade, c, cols, r, rows, kVegetationStartReturns)))) {
        if (reach2 <= 0.0f) last_x = points.x[i], last_y = points.y[i], last_z = points.z[i];
        off_road = true;
        skipped = 0;
        pending = kNoStop;
        const float d2 = points.x[i] * points.x[i] + points.y[i] * points.y[i];
        if (d2 > reach2) {
          reach2 = d2;
          far = i;
        }
        continue;
      }
      // E20: the verge of a grass strip (its face, the first tufts) looks like a kerb; short vegetation just past it
      // tells them apart.
      if (!road[i] && vegetation == 0 && !behind_obstacle && reach2 > 0.0f && grade != nullptr &&
          !grade->vegetation_cell.empty()) {
        const int next = short_vegetation_ahead(points, *grade, c, cols, r, rows, last_x, last_y);
        if (next > r) {
          r = next - 1;
          continue;
        }
      }
      // E14: an obstacle return (a parked car, a pole) pauses the walk; road or ground seen past it, within
      // kOccludedGapM of the last road point and kMaxLinkStepM of its height, resumes it.
      const bool obstacle_return = !point_label.empty() && point_label[i] == static_cast<uint8_t>(PointLabel::kObstacle);
      if (!road[i] && obstacle_return && reach2 > 0.0f) {
        if (points.z[i] < last_z - kMaxLinkStepM) {  // a ditch's wall: a gap the road does not cross
          stop = pending != kNoStop ? pending : i;
          break;
        }
        if (pending == kNoStop) pending = i;
        behind_obstacle = true;
        occluder_rise = std::max(occluder_rise, points.z[i] - last_z);
        continue;
      }
      if (behind_obstacle) {
        // Only something standing (a kerb face is lower) hides road; the road past it is at the road's height.
        const bool ground_return = road[i] || (!point_label.empty() && point_label[i] == static_cast<uint8_t>(PointLabel::kGround));
        const float hidden = std::hypot(points.x[i] - last_x, points.y[i] - last_y);
        // E27: one long pause per column, its hidden interval left out of the area.
        const bool long_pause = holes && col_far == 0.0f && hidden > kOccludedGapM && hidden <= kOccludedHoleM;
        if (!ground_return || occluder_rise < kOccluderMinRiseM || std::abs(points.z[i] - last_z) > kMaxLinkStepM ||
            (hidden > kOccludedGapM && !long_pause)) {
          const int from = bridge ? low_pause_bridge_row(pending, r, occluder_rise) : -1;
          const int to =
              from < 0 ? -1 : field_bridge(points, road, point_label, *grade, c, cols, from, rows, last_x, last_y);
          if (to >= 0) {  // E25: the pause was over tufts of the verge; the field lies past them
            r = to - 1;
            off_road = true;
            behind_obstacle = false;
            occluder_rise = 0.0f;
            skipped = 0;
            pending = kNoStop;
            continue;
          }
          stop = pending != kNoStop ? pending : i;
          break;
        }
        if (hidden > kOccludedGapM) {
          const float last = std::hypot(last_x, last_y);
          col_near = last;
          if (pending != kNoStop) {  // the road's edge before the occluder, as where a walk ends there (E15, E30)
            const float foot = std::hypot(points.x[pending], points.y[pending]);
            const bool face = point_label[pending] == static_cast<uint8_t>(PointLabel::kObstacle) &&
                              standing_face_at(points, pending, cols, rows, last_z);
            if (foot > last) col_near = std::min(face ? foot : 0.5f * (last + foot), last + kRoadEdgeMaxGapM);
          }
          col_far = std::hypot(points.x[i], points.y[i]);
        }
        behind_obstacle = false;
        occluder_rise = 0.0f;
        skipped = 0;
      }
      if (!road[i] && grade != nullptr && reach2 > 0.0f && !point_label.empty() &&
          point_label[i] == static_cast<uint8_t>(PointLabel::kGround) &&
          continues_grade(*grade, profile_ptr, last_x, last_y, last_z, points.x[i], points.y[i], points.z[i],
                          off_road)) {
        skipped = 0;
        if (record_seeds && off_road && from_road && !seeded && vegetation == 0 &&
            seeds < static_cast<int>(grade->field_seeds.size())) {
          grade->field_seeds[static_cast<std::size_t>(seeds++)] = static_cast<int32_t>(i);
          seeded = true;
        }
      } else if (!road[i]) {
        if (skipped < kRoadWalkSkip && reach2 > 0.0f && !point_label.empty() &&
            point_label[i] == static_cast<uint8_t>(PointLabel::kGround) &&
            std::abs(points.z[i] - last_z) <= kMaxLinkStepM) {
          if (pending == kNoStop) pending = i;
          ++skipped;
          continue;
        }
        if (bridge && !behind_obstacle) {
          // E21: the field a verge separates from the road, reached from the blind circle or past the walk's end.
          const int to = field_bridge(points, road, point_label, *grade, c, cols, r, rows,
                                      reach2 > 0.0f ? last_x : points.x[i], reach2 > 0.0f ? last_y : points.y[i]);
          if (to > r) {
            r = to - 1;
            off_road = true;
            skipped = 0;
            pending = kNoStop;
            continue;
          }
        }
        stop = pending != kNoStop ? pending : i;
        break;
      }
      if (skipped > 0 && std::abs(points.z[i] - last_z) > kMaxLinkStepM) {
        stop = pending;
        break;
      }
      // E28: a road point past a kerb (off the corridor, off the column's grade, over a step cell) ends the walk.
      if (road[i] == 1 && grade != nullptr && reach2 > 0.0f && !off_road &&
          std::abs(points.y[i]) > grade->corridor_half_width_m &&  // walk_meets_kerb's first test, before the slope
          walk_meets_kerb(*grade, WalkPoint{last_x, last_y, last_z},
                          have_back ? walk_slope(back, WalkPoint{last_x, last_y, last_z}) : 0.0f,
                          WalkPoint{points.x[i], points.y[i], points.z[i]})) {
        stop = pending != kNoStop ? pending : i;
        break;
      }
      skipped = 0;
      pending = kNoStop;
      if (road[i] == 1) from_road = true;
      const float back_dx = last_x - back.x, back_dy = last_y - back.y;  // squared: this runs at every step
      if (reach2 > 0.0f && (!have_back || back_dx * back_dx + back_dy * back_dy >= kKerbSlopeBaseM * kKerbSlopeBaseM)) {
        back = WalkPoint{last_x, last_y, last_z};
        have_back = true;
      }
      last_x = points.x[i], last_y = points.y[i], last_z = points.z[i];
      const float d2 = points.x[i] * points.x[i] + points.y[i] * points.y[i];
      if (d2 > reach2) {
        reach2 = d2;
        far = i;
      }
    }
    if (reach2 <= 0.0f) continue;
    // E30: a walk paused at a standing face until its column ended stops there as well.
    if (stop == kNoStop && behind_obstacle && pending != kNoStop && standing_face_at(points, pending, cols, rows, last_z))
      stop = pending;
    const bool face = stop != kNoStop && !point_label.empty() &&
                      point_label[stop] == static_cast<uint8_t>(PointLabel::kObstacle) &&
                      standing_face_at(points, stop, cols, rows, last_z);
    float reach = std::sqrt(reach2);
    if (stop != kNoStop) {
      // E15: the road's edge (a kerb, an obstacle's foot) lies between the last road point and the return that
      // ended the walk; half way is the estimate with the least error either way. E30: at a standing face the
      // return's own distance is the foot.
      const float d_stop = std::hypot(points.x[stop], points.y[stop]);
      if (d_stop > reach) reach = std::min(face ? d_stop : 0.5f * (reach + d_stop), reach + kRoadEdgeMaxGapM);
    }
    const auto b = static_cast<std::size_t>(azimuth_bin(points.y[far], points.x[far], lut.bins));
    boundary[b] = std::max(boundary[b], reach);
    if (!holes) continue;
    if (col_far == 0.0f) {
      solid[b] = std::max(solid[b], reach);
    } else if (hole_far[b] == 0.0f) {
      hole_near[b] = col_near;
      hole_far[b] = col_far;
    } else if (hole_far[b] > 0.0f) {
      hole_near[b] = std::max(hole_near[b], col_near);
      hole_far[b] = std::min(hole_far[b], col_far);
      if (hole_far[b] <= hole_near[b]) hole_far[b] = -1.0f;
    }
  }
  // E27: what a column without an interval reaches, and the blind circle, is seen.
  for (std::size_t b = 0; b < solid.size(); ++b) hole_near[b] = std::max({hole_near[b], solid[b], blind[b]});
  // "Connected end to end": a short run of empty bins takes the nearer of the two bins that enclose it.
  const int bins = lut.bins;
  for (int b = 0; b < bins; ++b) {
    if (boundary[static_cast<std::size_t>(b)] > 0.0f) continue;
    int prev = 1, next = 1;
    while (prev <= kRoadGapBins && boundary[static_cast<std::size_t>((b - prev + bins) % bins)] == 0.0f) ++prev;
    while (next <= kRoadGapBins && boundary[static_cast<std::size_t>((b + next) % bins)] == 0.0f) ++next;
    if (prev + next - 1 <= kRoadGapBins) {
      // Reads only bins that were non-empty before this pass started at b (prev side may be a bridged bin: it is
      // never larger than the original ends, so the result does not grow across passes).
      boundary[static_cast<std::size_t>(b)] = std::min(boundary[static_cast<std::size_t>((b - prev + bins) % bins)],
                                                       boundary[static_cast<std::size_t>((b + next) % bins)]);
    }
  }
  // d <= blind or d <= boundary is d <= max of the two: one table per bin, one compare per cell.
  for (std::size_t b = 0; b < bins_u; ++b) blind[b] = std::max(blind[b], boundary[b]);
  if (lut_grid != nullptr && lut_grid->cells() == area.size()) {
    fill_within_reach(*lut_grid, lut, blind, area, hole_near, hole_far);
    return seeds;
  }
  const std::size_t cells = area.size();
  const float* distance = lut.distance_m.data();
  const auto* bin = lut.bin.data();
  const float* reach = blind.data();
  uint8_t* out = area.data();
  for (std::size_t c = 0; c < cells; ++c) {
    const float d = distance[c];
    const std::size_t b = bin[c];
    out[c] = d <= reach[b] && !(holes && d > hole_near[b] && d < hole_far[b]) ? 1 : 0;
  }
  return seeds;
}

}  // namespace drivable::pipeline

#include "pipeline/stages/mount_estimator.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(DRIVABLE_FRONT_AVX2)
#include <immintrin.h>
#endif

#include "pipeline/stages/polar.h"

namespace drivable::pipeline {
namespace {

constexpr float kDegToRad = std::numbers::pi_v<float> / 180.0f;

// Fits a plane to the candidates whose distance to `prior` is below `band` (all candidates when prior is invalid).
PlaneFit fit_once(const PointsView& points, std::span<const int32_t> candidates, const PlaneFit& prior, float band) noexcept {
  // Weighted by 1 / horizontal distance^2: the plane is the ground the vehicle stands on, not a raised area further
  // out (sidewalks, parking decks).
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  double weight = 0.0;
  int n = 0;
  for (int32_t idx : candidates) {
    if (idx < 0) continue;
    const auto i = static_cast<std::size_t>(idx);
    const Eigen::Vector3d p(points.x[i], points.y[i], points.z[i]);
    if (prior.valid) {
      const double dist = prior.nx * p.x() + prior.ny * p.y() + prior.nz * p.z() + prior.d;
      if (std::fabs(dist) >= band) continue;
    }
    const double w = 1.0 / std::max(1.0, p.x() * p.x() + p.y() * p.y());
    sum += w * p;
    outer += w * p * p.transpose();
    weight += w;
    ++n;
  }
  PlaneFit fit;
  if (n < 3) return fit;
  const Eigen::Vector3d mean = sum / weight;
  const Eigen::Matrix3d cov = outer / weight - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);  // smallest eigenvalue first
  if (normal.z() < 0.0) normal = -normal;
  fit.valid = true;
  fit.nx = static_cast<float>(normal.x());
  fit.ny = static_cast<float>(normal.y());
  fit.nz = static_cast<float>(normal.z());
  fit.d = static_cast<float>(-normal.dot(mean));
  fit.rms_m = static_cast<float>(std::sqrt(std::max(0.0, solver.eigenvalues()(0))));
  fit.inliers = n;
  return fit;
}

#if defined(__SSE2__)
// The polar bin (sector * kPlaneRings + ring) of four points as the scalar loop of fit_ground_plane computes it
// (fast_atan2 and azimuth_bin of polar.h, the ring from the distance), lane by lane with the same operations in
// the same order, or -1 where the point has no return or lies outside the distance band. A NaN distance counts
// as outside (the scalar bin of such a point is undefined).
void plane_bins4(const float* px, const float* py, const float* range, float min2, float max2, float min_distance_m,
                 float ring_m, int32_t* out) noexcept {
  constexpr float kPi = std::numbers::pi_v<float>;
  constexpr float kTwoPi = 2.0f * kPi;
  const __m128 x = _mm_loadu_ps(px), y = _mm_loadu_ps(py), zero = _mm_setzero_ps();
  const __m128 r2 = _mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y));
  const __m128 keep = _mm_and_ps(_mm_cmpgt_ps(_mm_loadu_ps(range), zero),
                                 _mm_and_ps(_mm_cmpge_ps(r2, _mm_set1_ps(min2)), _mm_cmplt_ps(r2, _mm_set1_ps(max2))));
  if (_mm_movemask_ps(keep) == 0) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm_set1_epi32(-1));
    return;
  }
  const auto select = [](__m128 mask, __m128 a, __m128 b) noexcept {
    return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b));
  };
  const __m128 sign = _mm_set1_ps(-0.0f);
  const __m128 ax = _mm_andnot_ps(sign, x), ay = _mm_andnot_ps(sign, y);
  const __m128 swap = _mm_cmpgt_ps(ay, ax);
  const __m128 z = _mm_div_ps(select(swap, ax, ay), select(swap, ay, ax));
  const __m128 poly = _mm_mul_ps(_mm_mul_ps(z, _mm_sub_ps(z, _mm_set1_ps(1.0f))),
                                 _mm_add_ps(_mm_set1_ps(0.2447f), _mm_mul_ps(_mm_set1_ps(0.0663f), z)));
  __m128 a = _mm_sub_ps(_mm_mul_ps(_mm_set1_ps(kPi / 4.0f), z), poly);
  a = select(swap, _mm_sub_ps(_mm_set1_ps(kPi / 2.0f), a), a);
  a = select(_mm_cmplt_ps(x, zero), _mm_sub_ps(_mm_set1_ps(kPi), a), a);
  a = select(_mm_cmplt_ps(y, zero), _mm_xor_ps(a, sign), a);
  a = _mm_andnot_ps(_mm_and_ps(_mm_cmpeq_ps(ax, zero), _mm_cmpeq_ps(ay, zero)), a);  // atan2(0, 0) = 0
  a = select(_mm_cmplt_ps(a, zero), _mm_add_ps(a, _mm_set1_ps(kTwoPi)), a);
  const __m128i sectors = _mm_set1_epi32(kPlaneSectors), rings = _mm_set1_epi32(kPlaneRings);
  __m128i sector = _mm_cvttps_epi32(_mm_mul_ps(a, _mm_set1_ps(static_cast<float>(kPlaneSectors) / kTwoPi)));
  const __m128i last_sector = _mm_sub_epi32(sectors, _mm_set1_epi32(1));
  sector = _mm_castps_si128(select(_mm_castsi128_ps(_mm_cmplt_epi32(sector, sectors)), _mm_castsi128_ps(sector),
                                   _mm_castsi128_ps(last_sector)));
  __m128i ring = _mm_cvttps_epi32(
      _mm_div_ps(_mm_sub_ps(_mm_sqrt_ps(r2), _mm_set1_ps(min_distance_m)), _mm_set1_ps(ring_m)));
  const __m128i last_ring = _mm_sub_epi32(rings, _mm_set1_epi32(1));
  ring = _mm_castps_si128(select(_mm_castsi128_ps(_mm_cmplt_epi32(ring, last_ring)), _mm_castsi128_ps(ring),
                                 _mm_castsi128_ps(last_ring)));
  // sector * kPlaneRings: small non-negative values, exact through the 16-bit multiply.
  const __m128i bin = _mm_add_epi32(_mm_madd_epi16(sector, _mm_set1_epi32(kPlaneRings)), ring);
  const __m128i keep_i = _mm_castps_si128(keep);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                   _mm_or_si128(_mm_and_si128(keep_i, bin), _mm_andnot_si128(keep_i, _mm_set1_epi32(-1))));
}
#endif

#if defined(DRIVABLE_FRONT_AVX2)
__attribute__((target("avx2"))) inline __m256 select8(__m256 mask, __m256 a, __m256 b) noexcept {
  return _mm256_or_ps(_mm256_and_ps(mask, a), _mm256_andnot_ps(mask, b));
}

// plane_bins4 for eight points (the same operations lane by lane); returns the mask of the points kept (bit k for
// point k), 0 when none is (then `out` is not written).
__attribute__((target("avx2"))) unsigned plane_bins8(const float* px, const float* py, const float* range, float min2,
                                                     float max2, float min_distance_m, float ring_m,
                                                     int32_t* out) noexcept {
  constexpr float kPi = std::numbers::pi_v<float>;
  constexpr float kTwoPi = 2.0f * kPi;
  const __m256 x = _mm256_loadu_ps(px), y = _mm256_loadu_ps(py), zero = _mm256_setzero_ps();
  const __m256 r2 = _mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y));
  const __m256 keep = _mm256_and_ps(_mm256_cmp_ps(_mm256_loadu_ps(range), zero, _CMP_GT_OQ),
                                    _mm256_and_ps(_mm256_cmp_ps(r2, _mm256_set1_ps(min2), _CMP_GE_OQ),
                                                  _mm256_cmp_ps(r2, _mm256_set1_ps(max2), _CMP_LT_OQ)));
  const auto kept = static_cast<unsigned>(_mm256_movemask_ps(keep));
  if (kept == 0) return 0;
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m256 ax = _mm256_andnot_ps(sign, x), ay = _mm256_andnot_ps(sign, y);
  const __m256 swap = _mm256_cmp_ps(ay, ax, _CMP_GT_OQ);
  const __m256 z = _mm256_div_ps(select8(swap, ax, ay), select8(swap, ay, ax));
  const __m256 poly = _mm256_mul_ps(_mm256_mul_ps(z, _mm256_sub_ps(z, _mm256_set1_ps(1.0f))),
                                    _mm256_add_ps(_mm256_set1_ps(0.2447f), _mm256_mul_ps(_mm256_set1_ps(0.0663f), z)));
  __m256 a = _mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(kPi / 4.0f), z), poly);
  a = select8(swap, _mm256_sub_ps(_mm256_set1_ps(kPi / 2.0f), a), a);
  a = select8(_mm256_cmp_ps(x, zero, _CMP_LT_OQ), _mm256_sub_ps(_mm256_set1_ps(kPi), a), a);
  a = select8(_mm256_cmp_ps(y, zero, _CMP_LT_OQ), _mm256_xor_ps(a, sign), a);
  a = _mm256_andnot_ps(_mm256_and_ps(_mm256_cmp_ps(ax, zero, _CMP_EQ_OQ), _mm256_cmp_ps(ay, zero, _CMP_EQ_OQ)), a);
  a = select8(_mm256_cmp_ps(a, zero, _CMP_LT_OQ), _mm256_add_ps(a, _mm256_set1_ps(kTwoPi)), a);
  const __m256i sector = _mm256_min_epi32(
      _mm256_cvttps_epi32(_mm256_mul_ps(a, _mm256_set1_ps(static_cast<float>(kPlaneSectors) / kTwoPi))),
      _mm256_set1_epi32(kPlaneSectors - 1));
  const __m256i ring = _mm256_min_epi32(
      _mm256_cvttps_epi32(
          _mm256_div_ps(_mm256_sub_ps(_mm256_sqrt_ps(r2), _mm256_set1_ps(min_distance_m)), _mm256_set1_ps(ring_m))),
      _mm256_set1_epi32(kPlaneRings - 1));
  const __m256i bin = _mm256_add_epi32(_mm256_mullo_epi32(sector, _mm256_set1_epi32(kPlaneRings)), ring);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), bin);
  return kept;
}

// Of the points `kept` (bit k: point k, bin bins[k], height pz[k]), those that may become their bin's candidate:
// not at or above the bin's lowest height so far (`best_z`, NaN for an empty bin). The heights only fall while the
// eight are offered, so a point dropped here would be dropped by the offer too.
__attribute__((target("avx2"))) unsigned may_lower8(const float* pz, const int32_t* bins, unsigned kept,
                                                    const float* best_z) noexcept {
  const __m256i lanes = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  const __m256i mask = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(kept)), lanes), lanes);
  const __m256 nan = _mm256_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const __m256 best = _mm256_mask_i32gather_ps(nan, best_z, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bins)),
                                               _mm256_castsi256_ps(mask), 4);
  const __m256 at_or_above = _mm256_cmp_ps(_mm256_loadu_ps(pz), best, _CMP_GE_OQ);
  const auto not_lower = static_cast<unsigned>(_mm256_movemask_ps(at_or_above));
  return kept & ~not_lower;
}
#endif

// vote_ground_plane's height bins of one tilt: bins[k] = (int)((h - min_h) / bin_h) for h = -(n . p_k) when
// h >= min_h and the bin is in [0, bins_h), else -1; the vector kernels do the scalar operations lane by lane.
struct VoteBins {
  float min_h, bin_h;
  int bins_h;
};

void height_bins_scalar(const float* cx, const float* cy, const float* cz, std::size_t k, std::size_t n, float nx,
                        float ny, float nz, const VoteBins& v, int32_t* bins) noexcept {
  for (; k < n; ++k) {
    const float h = -(nx * cx[k] + ny * cy[k] + nz * cz[k]);
    const int b = static_cast<int>((h - v.min_h) / v.bin_h);
    bins[k] = h >= v.min_h && b >= 0 && b < v.bins_h ? b : -1;
  }
}

#if defined(__SSE2__)
std::size_t height_bins_sse2(const float* cx, const float* cy, const float* cz, std::size_t k, std::size_t n, float nx,
                             float ny, float nz, const VoteBins& v, int32_t* bins) noexcept {
  const __m128 vx = _mm_set1_ps(nx), vy = _mm_set1_ps(ny), vz = _mm_set1_ps(nz), sign = _mm_set1_ps(-0.0f);
  const __m128 min_h = _mm_set1_ps(v.min_h), bin_h = _mm_set1_ps(v.bin_h);
  const __m128i minus_one = _mm_set1_epi32(-1), bins_h = _mm_set1_epi32(v.bins_h);
  for (; k + 4 <= n; k += 4) {
    const __m128 xy = _mm_add_ps(_mm_mul_ps(vx, _mm_loadu_ps(cx + k)), _mm_mul_ps(vy, _mm_loadu_ps(cy + k)));
    const __m128 dot = _mm_add_ps(xy, _mm_mul_ps(vz, _mm_loadu_ps(cz + k)));
    const __m128 h = _mm_xor_ps(dot, sign);
    const __m128i b = _mm_cvttps_epi32(_mm_div_ps(_mm_sub_ps(h, min_h), bin_h));
    const __m128i ok = _mm_and_si128(_mm_castps_si128(_mm_cmpge_ps(h, min_h)),
                                     _mm_and_si128(_mm_cmpgt_epi32(b, minus_one), _mm_cmplt_epi32(b, bins_h)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(bins + k),
                     _mm_or_si128(_mm_and_si128(ok, b), _mm_andnot_si128(ok, minus_one)));
  }
  return k;
}
#endif

#if defined(DRIVABLE_FRONT_AVX2)
__attribute__((target("avx2"))) std::size_t height_bins_avx2(const float* cx, const float* cy, const float* cz,
                                                              std::size_t k, std::size_t n, float nx, float ny,
                                                              float nz, const VoteBins& v, int32_t* bins) noexcept {
  const __m256 vx = _mm256_set1_ps(nx), vy = _mm256_set1_ps(ny), vz = _mm256_set1_ps(nz);
  const __m256 sign = _mm256_set1_ps(-0.0f), min_h = _mm256_set1_ps(v.min_h), bin_h = _mm256_set1_ps(v.bin_h);
  const __m256i minus_one = _mm256_set1_epi32(-1), bins_h = _mm256_set1_epi32(v.bins_h);
  for (; k + 8 <= n; k += 8) {
    const __m256 xy =
        _mm256_add_ps(_mm256_mul_ps(vx, _mm256_loadu_ps(cx + k)), _mm256_mul_ps(vy, _mm256_loadu_ps(cy + k)));
    const __m256 dot = _mm256_add_ps(xy, _mm256_mul_ps(vz, _mm256_loadu_ps(cz + k)));
    const __m256 h = _mm256_xor_ps(dot, sign);
    const __m256i b = _mm256_cvttps_epi32(_mm256_div_ps(_mm256_sub_ps(h, min_h), bin_h));
    const __m256i in_bins = _mm256_and_si256(_mm256_cmpgt_epi32(b, minus_one), _mm256_cmpgt_epi32(bins_h, b));
    const __m256i ok = _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(h, min_h, _CMP_GE_OQ)), in_bins);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(bins + k), _mm256_blendv_epi8(minus_one, b, ok));
  }
  return k;
}
#endif

void height_bins(const float* cx, const float* cy, const float* cz, std::size_t n, float nx, float ny, float nz,
                 const VoteBins& v, int32_t* bins, FrontSimd simd) noexcept {
  std::size_t k = 0;
#if defined(DRIVABLE_FRONT_AVX2)
  if (simd == FrontSimd::kAvx2 && front_avx2_available()) k = height_bins_avx2(cx, cy, cz, k, n, nx, ny, nz, v, bins);
#else
  (void)simd;
#endif
#if defined(__SSE2__)
  k = height_bins_sse2(cx, cy, cz, k, n, nx, ny, nz, v, bins);
#endif
  height_bins_scalar(cx, cy, cz, k, n, nx, ny, nz, v, bins);
}

}  // namespace

PlaneFit vote_ground_plane(const PointsView& points, std::span<const int32_t> candidates, float max_tilt_deg) noexcept {
  return vote_ground_plane(points, candidates, max_tilt_deg, front_simd_best());
}

PlaneFit vote_ground_plane(const PointsView& points, std::span<const int32_t> candidates, float max_tilt_deg,
                           FrontSimd simd) noexcept {
  constexpr float kMinH = 0.2f, kMaxH = 4.0f, kBinH = 0.04f;
  constexpr int kBinsH = static_cast<int>((kMaxH - kMinH) / kBinH);
  std::array<float, kBinsH> hist{};
  // x, y, z and weight of each candidate, one array each (the height bins are computed several at a time).
  std::array<float, kPlaneBins> cx{}, cy{}, cz{}, cw{};
  std::array<int32_t, kPlaneBins> bins{};
  std::size_t n = 0;
  for (int32_t idx : candidates) {
    if (idx < 0 || n >= kPlaneBins) continue;
    const auto i = static_cast<std::size_t>(idx);
    cx[n] = points.x[i], cy[n] = points.y[i], cz[n] = points.z[i];
    cw[n] = 1.0f / std::max(1.0f, std::hypot(points.x[i], points.y[i]));
    ++n;
  }
  PlaneFit out;
  if (n < 3) return out;
  // Votes of one tilt: fills hist (in candidate order), returns the best 3-bin window weight and its centre bin.
  const auto vote = [&](float roll, float pitch, int& best_bin) {
    const float nx = -std::sin(pitch), ny = std::sin(roll) * std::cos(pitch), nz = std::cos(roll) * std::cos(pitch);
    hist.fill(0.0f);
    height_bins(cx.data(), cy.data(), cz.data(), n, nx, ny, nz, VoteBins{kMinH, kBinH, kBinsH}, bins.data(), simd);
    for (std::size_t k = 0; k < n; ++k) {
      if (bins[k] >= 0) hist[static_cast<std::size_t>(bins[k])] += cw[k];
    }
    float best = 0.0f;
    best_bin = -1;
    for (int b = 1; b + 1 < kBinsH; ++b) {
      const auto u = static_cast<std::size_t>(b);
      const float w = hist[u - 1] + hist[u] + hist[u + 1];
      if (w > best) best = w, best_bin = b;
    }
    return best;
  };
  float best = -1.0f, best_roll = 0.0f, best_pitch = 0.0f;
  int bin = -1;
  const auto search = [&](float r0, float p0, float span, float step) {
    const float rc = r0, pc = p0;
    for (float r = rc - span; r <= rc + span + 1e-4f; r += step)
      for (float p = pc - span; p <= pc + span + 1e-4f; p += step) {
        int b = -1;
        const float w = vote(r * kDegToRad, p * kDegToRad, b);
        if (w > best) best = w, best_roll = r, best_pitch = p, bin = b;
      }
  };
  search(0.0f, 0.0f, std::ceil(max_tilt_deg / 2.0f) * 2.0f, 2.0f);
  search(best_roll, best_pitch, 1.5f, 0.5f);
  if (bin < 0) return out;
  // The lowest well-supported plane of the winning tilt.
  (void)vote(best_roll * kDegToRad, best_pitch * kDegToRad, bin);
  int chosen = bin;
  for (int b = kBinsH - 2; b > bin; --b) {
    const auto u = static_cast<std::size_t>(b);
    if (hist[u - 1] + hist[u] + hist[u + 1] >= kLowerPlaneShare * best) {
      chosen = b;
      break;
    }
  }
  const float roll = best_roll * kDegToRad, pitch = best_pitch * kDegToRad;
  out.valid = true;
  out.nx = -std::sin(pitch);
  out.ny = std::sin(roll) * std::cos(pitch);
  out.nz = std::cos(roll) * std::cos(pitch);
  out.d = kMinH + (static_cast<float>(chosen) + 0.5f) * kBinH;
  return out;
}

PlaneFit fit_ground_plane(const PointsView& points, const PlaneFitParams& params,
                          std::span<int32_t, kPlaneBins> bin_best) noexcept {
  return fit_ground_plane(points, params, bin_best, front_simd_best());
}

PlaneFit fit_ground_plane(const PointsView& points, const PlaneFitParams& params,
                          std::span<int32_t, kPlaneBins> bin_best, FrontSimd simd) noexcept {
  std::fill(bin_best.begin(), bin_best.end(), -1);
  const float ring_m = (params.max_distance_m - params.min_distance_m) / static_cast<float>(kPlaneRings);
  const float min2 = params.min_distance_m * params.min_distance_m;
  const float max2 = params.max_distance_m * params.max_distance_m;
  // The height of each bin's lowest return so far, beside its index: the comparison then needs no load through
  // the index (a dependent load per point on this pass).
  std::array<float, kPlaneBins> best_z;
  best_z.fill(std::numeric_limits<float>::quiet_NaN());  // empty bins, for may_lower8
  const std::size_t n = points.size();
  const auto offer = [&](std::size_t b, std::size_t i) noexcept {
    const float z = points.z[i];
    if (bin_best[b] < 0 || z < best_z[b]) {
      bin_best[b] = static_cast<int32_t>(i);
      best_z[b] = z;
    }
  };
  std::size_t i = 0;
#if defined(DRIVABLE_FRONT_AVX2)
  if (simd == FrontSimd::kAvx2 && front_avx2_available()) {
    for (; i + 8 <= n; i += 8) {
      alignas(32) std::array<int32_t, 8> bins;
      // The kept points in index order, as the scalar loop offers them.
      unsigned kept = plane_bins8(points.x.data() + i, points.y.data() + i, points.range_m.data() + i, min2, max2,
                                  params.min_distance_m, ring_m, bins.data());
      if (kept == 0) continue;
      for (kept = may_lower8(points.z.data() + i, bins.data(), kept, best_z.data()); kept != 0; kept &= kept - 1) {
        const auto k = static_cast<std::size_t>(std::countr_zero(kept));
        offer(static_cast<std::size_t>(bins[k]), i + k);
      }
    }
  }
#else
  (void)simd;
#endif
#if defined(__SSE2__)
  for (; i + 4 <= n; i += 4) {
    alignas(16) std::array<int32_t, 4> bins;
    plane_bins4(points.x.data() + i, points.y.data() + i, points.range_m.data() + i, min2, max2,
                params.min_distance_m, ring_m, bins.data());
    for (std::size_t k = 0; k < 4; ++k) {
      if (bins[k] >= 0) offer(static_cast<std::size_t>(bins[k]), i + k);
    }
  }
#endif
  for (; i < n; ++i) {
    if (!(points.range_m[i] > 0.0f)) continue;
    const float x = points.x[i], y = points.y[i];
    const float r2 = x * x + y * y;
    if (r2 < min2 || r2 >= max2) continue;
    const int sector = azimuth_bin(y, x, kPlaneSectors);
    const int ring = std::min(kPlaneRings - 1, static_cast<int>((std::sqrt(r2) - params.min_distance_m) / ring_m));
    offer(static_cast<std::size_t>(sector * kPlaneRings + ring), i);
  }
  // The first fit uses only the two nearest populated rings of each sector: the ground the vehicle stands on, so
  // that a larger raised area further out (sidewalks, a parking deck) cannot pull the plane up to itself.
  std::array<int32_t, kPlaneBins> nearest{};
  std::fill(nearest.begin(), nearest.end(), -1);
  for (int s = 0; s < kPlaneSectors; ++s) {
    int taken = 0;
    for (int r = 0; r < kPlaneRings && taken < 2; ++r) {
      const auto b = static_cast<std::size_t>(s * kPlaneRings + r);
      if (bin_best[b] >= 0) {
        nearest[b] = bin_best[b];
        ++taken;
      }
    }
  }
  PlaneFit fit;
  if (params.search_tilt_deg > 0.0f) {
    fit = vote_ground_plane(points, bin_best, params.search_tilt_deg, simd);
    constexpr std::array<float, 2> kVoteBands{0.12f, 0.08f};
    for (float band : kVoteBands) {
      if (!fit.valid) break;
      fit = fit_once(points, bin_best, fit, band);
    }
  } else {
    fit = fit_once(points, nearest, PlaneFit{}, 0.0f);
    constexpr std::array<float, 3> kNearBands{0.25f, 0.12f, 0.06f};
    for (float band : kNearBands) {
      if (!fit.valid) break;
      fit = fit_once(points, nearest, fit, band);
    }
  }
  constexpr std::array<float, 3> kAllBands{0.08f, 0.05f, 0.03f};
  for (float band : kAllBands) {
    if (!fit.valid) break;
    fit = fit_once(points, bin_best, fit, band);
  }
  if (!fit.valid || fit.inliers < params.min_inliers || fit.nz < std::cos(params.max_tilt_deg * kDegToRad)) {
    fit.valid = false;
  }
  return fit;
}

MountEstimate mount_from_plane(const PlaneFit& plane) noexcept {
  MountEstimate m;
  if (!plane.valid) return m;
  m.valid = true;
  m.height_m = plane.d;
  // Ground normal in the sensor frame = R^T e_z = (-sin p, sin r cos p, cos r cos p) for R = Ry(p) Rx(r).
  m.pitch_deg = std::asin(std::clamp(-static_cast<double>(plane.nx), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  m.roll_deg = std::atan2(static_cast<double>(plane.ny), static_cast<double>(plane.nz)) * 180.0 / std::numbers::pi;
  m.rms_m = plane.rms_m;
  m.inliers = plane.inliers;
  return m;
}

std::array<float, 9> level_rotation(const MountEstimate& mount) noexcept {
  const double r = mount.roll_deg * std::numbers::pi / 180.0, p = mount.pitch_deg * std::numbers::pi / 180.0;
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p);
  // Ry(p) * Rx(r)
  return {static_cast<float>(cp), static_cast<float>(sp * sr), static_cast<float>(sp * cr),
          0.0f,                   static_cast<float>(cr),      static_cast<float>(-sr),
          static_cast<float>(-sp), static_cast<float>(cp * sr), static_cast<float>(cp * cr)};
}

#if defined(DRIVABLE_FRONT_AVX2)
namespace {

// level_points' vector loop eight points at a time from point i; returns the first point not done.
__attribute__((target("avx2"))) std::size_t level_points_avx2(const PointsView& points, const std::array<float, 9>& m,
                                                               float height_m, std::span<float> x, std::span<float> y,
                                                               std::span<float> z, std::size_t i) noexcept {
  const std::size_t n = points.size();
  __m256 r[9];
  for (std::size_t k = 0; k < 9; ++k) r[k] = _mm256_set1_ps(m[k]);
  const __m256 h = _mm256_set1_ps(height_m);
  for (; i + 8 <= n; i += 8) {
    const __m256 px = _mm256_loadu_ps(points.x.data() + i), py = _mm256_loadu_ps(points.y.data() + i);
    const __m256 pz = _mm256_loadu_ps(points.z.data() + i);
    const __m256 lx = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r[0], px), _mm256_mul_ps(r[1], py)),
                                    _mm256_mul_ps(r[2], pz));
    const __m256 ly = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r[3], px), _mm256_mul_ps(r[4], py)),
                                    _mm256_mul_ps(r[5], pz));
    const __m256 lz = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r[6], px), _mm256_mul_ps(r[7], py)),
                                    _mm256_mul_ps(r[8], pz));
    _mm256_storeu_ps(x.data() + i, lx);
    _mm256_storeu_ps(y.data() + i, ly);
    _mm256_storeu_ps(z.data() + i, _mm256_add_ps(lz, h));
  }
  return i;
}

}  // namespace
#endif

void level_points(const PointsView& points, const std::array<float, 9>& m, float height_m, std::span<float> x,
                  std::span<float> y, std::span<float> z) noexcept {
  level_points(points, m, height_m, x, y, z, front_simd_best());
}

void level_points(const PointsView& points, const std::array<float, 9>& m, float height_m, std::span<float> x,
                  std::span<float> y, std::span<float> z, FrontSimd simd) noexcept {
  const std::size_t n = points.size();
  std::size_t i = 0;
#if defined(DRIVABLE_FRONT_AVX2)
  if (simd == FrontSimd::kAvx2 && front_avx2_available()) i = level_points_avx2(points, m, height_m, x, y, z, i);
#else
  (void)simd;
#endif
#if defined(__SSE2__)
  // Four points at a time by hand (the compiler leaves this loop scalar), with the scalar operation order.
  const auto splat = [](float v) noexcept { return _mm_set1_ps(v); };
  const __m128 m0 = splat(m[0]), m1 = splat(m[1]), m2 = splat(m[2]), m3 = splat(m[3]), m4 = splat(m[4]);
  const __m128 m5 = splat(m[5]), m6 = splat(m[6]), m7 = splat(m[7]), m8 = splat(m[8]), h = splat(height_m);
  const auto row = [](__m128 a, __m128 b, __m128 c, __m128 px, __m128 py, __m128 pz) noexcept {
    return _mm_add_ps(_mm_add_ps(_mm_mul_ps(a, px), _mm_mul_ps(b, py)), _mm_mul_ps(c, pz));
  };
  for (; i + 4 <= n; i += 4) {
    const __m128 px = _mm_loadu_ps(points.x.data() + i), py = _mm_loadu_ps(points.y.data() + i);
    const __m128 pz = _mm_loadu_ps(points.z.data() + i);
    _mm_storeu_ps(x.data() + i, row(m0, m1, m2, px, py, pz));
    _mm_storeu_ps(y.data() + i, row(m3, m4, m5, px, py, pz));
    _mm_storeu_ps(z.data() + i, _mm_add_ps(row(m6, m7, m8, px, py, pz), h));
  }
#endif
  for (; i < n; ++i) {
    const float px = points.x[i], py = points.y[i], pz = points.z[i];
    x[i] = m[0] * px + m[1] * py + m[2] * pz;
    y[i] = m[3] * px + m[4] * py + m[5] * pz;
    z[i] = m[6] * px + m[7] * py + m[8] * pz + height_m;
  }
}

bool plane_disagrees(const PlaneFit& plane, const MountCheckParams& params) noexcept {
  if (!plane.valid) return false;
  const float height_at_origin = -plane.d / plane.nz;
  const float tilt_deg = std::acos(std::clamp(plane.nz, -1.0f, 1.0f)) / kDegToRad;
  return std::fabs(height_at_origin) > params.height_tolerance_m || tilt_deg > params.tilt_tolerance_deg;
}

}  // namespace drivable::pipeline

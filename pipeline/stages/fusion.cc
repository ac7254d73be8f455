#include "pipeline/stages/fusion.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drivable::pipeline {

Posteriors Posteriors::uniform(double right) noexcept {
  Posteriors out;
  for (auto& classifier : out.p) {
    classifier[0] = {right, 1.0 - right};  // says drivable
    classifier[1] = {1.0 - right, right};  // says not drivable
  }
  return out;
}

PlanarMotion PlanarMotion::between(const EgoPose& previous, const EgoPose& current) noexcept {
  PlanarMotion m;
  if (!previous.valid || !current.valid) return m;
  const double dx = current.x - previous.x, dy = current.y - previous.y;
  const double c = std::cos(previous.yaw), s = std::sin(previous.yaw);
  m.x = c * dx + s * dy;
  m.y = -s * dx + c * dy;
  m.yaw = current.yaw - previous.yaw;
  return m;
}

namespace {

// Index of the first / last non-zero byte of row[0, n), or -1; sixteen bytes per compare where SSE2 is there.
int first_set(const uint8_t* row, int n) noexcept {
  int k = 0;
#if defined(__SSE2__)
  for (; k + 16 <= n; k += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + k));
    const int zero = _mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128()));
    if (zero != 0xFFFF) return k + std::countr_zero(static_cast<unsigned>(~zero & 0xFFFF));
  }
#endif
  for (; k < n; ++k)
    if (row[k] != 0) return k;
  return -1;
}
int last_set(const uint8_t* row, int n) noexcept {
  int k = n;
#if defined(__SSE2__)
  for (; k >= 16; k -= 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + k - 16));
    const int zero = _mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128()));
    if (zero != 0xFFFF) return k - 16 + 31 - std::countl_zero(static_cast<unsigned>(~zero & 0xFFFF));
  }
#endif
  for (--k; k >= 0; --k)
    if (row[k] != 0) return k;
  return -1;
}

}  // namespace

void move_previous(std::span<const uint8_t> previous, const GridShape& grid, const PlanarMotion& motion,
                   std::span<uint8_t> moved) noexcept {
  if (motion.x == 0.0 && motion.y == 0.0 && motion.yaw == 0.0) {
    std::copy(previous.begin(), previous.end(), moved.begin());
    return;
  }
  // Only target cells whose source can lie in the bounding box of the set cells of `previous` need the transform;
  // the others are 0. The box is found first; per row the column range comes from the linear source coordinates,
  // widened by two cells against rounding, and every cell in it is computed exactly as before.
  int r0 = grid.rows, r1 = -1, c0 = grid.cols, c1 = -1;
  for (int r = 0; r < grid.rows; ++r) {
    const uint8_t* row = previous.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(grid.cols);
    const int first = first_set(row, grid.cols);
    if (first < 0) continue;
    const int last = last_set(row, grid.cols);
    r0 = std::min(r0, r), r1 = std::max(r1, r), c0 = std::min(c0, first), c1 = std::max(c1, last);
  }
  std::fill(moved.begin(), moved.end(), uint8_t{0});
  if (r1 < 0) return;
  const auto c = static_cast<float>(std::cos(motion.yaw)), s = static_cast<float>(std::sin(motion.yaw));
  const auto tx = static_cast<float>(motion.x), ty = static_cast<float>(motion.y);
  const float inv = 1.0f / grid.cell_m;
  // floor() without a library call (the build has no SSE4.1 rounding): exact for the grid's magnitudes.
  const auto floor_int = [](float v) noexcept {
    const int t = static_cast<int>(v);
    return t - (static_cast<float>(t) > v ? 1 : 0);
  };
  // Source coordinates in cells, relative to the vehicle cell, of target (r, col): u = a_u + b_u * col (rows),
  // v = a_v + b_v * col (columns). The box in the same units: u in [r0 - vr, r1 - vr + 1), v in [c0 - vc, c1 - vc + 1).
  const double lo_u = r0 - grid.vehicle_row, hi_u = r1 - grid.vehicle_row + 1;
  const double lo_v = c0 - grid.vehicle_col, hi_v = c1 - grid.vehicle_col + 1;
  const double bu = -static_cast<double>(s), bv = static_cast<double>(c);  // per column, in cells
  const auto range = [](double a, double b, double lo, double hi, double& from, double& to) {
    if (b == 0.0) {
      if (a < lo || a >= hi) from = 1.0, to = 0.0;  // empty
      return;
    }
    double t0 = (lo - a) / b, t1 = (hi - a) / b;
    if (t0 > t1) std::swap(t0, t1);
    from = std::max(from, t0), to = std::min(to, t1);
  };
  for (int r = 0; r < grid.rows; ++r) {
    const float x = grid.centre_x(r);
    const float cx = c * x, sx = s * x;  // the same products the per-cell expressions start with
    // Continuous source position of column 0's centre, in cells.
    const double y0 = grid.centre_y(0);
    const double au = (static_cast<double>(cx) - static_cast<double>(s) * y0 + tx) * inv;
    const double av = (static_cast<double>(sx) + static_cast<double>(c) * y0 + ty) * inv;
    double from = 0.0, to = grid.cols - 1;
    range(au, bu, lo_u, hi_u, from, to);
    range(av, bv, lo_v, hi_v, from, to);
    if (from > to) continue;
    const int first = std::max(0, static_cast<int>(std::floor(from)) - 2);
    const int last = std::min(grid.cols - 1, static_cast<int>(std::ceil(to)) + 2);
    for (int col = first; col <= last; ++col) {
      const float y = grid.centre_y(col);
      const float px = cx - s * y + tx, py = sx + c * y + ty;
      const int pr = floor_int(px * inv) + grid.vehicle_row;
      const int pc = floor_int(py * inv) + grid.vehicle_col;
      moved[static_cast<std::size_t>(grid.index(r, col))] =
          grid.contains(pr, pc) ? previous[static_cast<std::size_t>(grid.index(pr, pc))] : uint8_t{0};
    }
  }
}

void bayes_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                  const Posteriors& posteriors, double lambda, std::span<uint8_t> drivable,
                  std::span<float> probability, FusionCounts& counts) noexcept {
  counts = FusionCounts{};
  // p1 and p2 depend only on the four binary inputs: tabulate the 16 combinations once.
  std::array<float, 16> p1_table{}, p2_table{};
  for (int code = 0; code < 16; ++code) {
    double p1 = 0.0, p2 = 0.0;
    for (int i = 0; i < kClassifiers; ++i) {
      const int j = ((code >> i) & 1) ? 0 : 1;
      const double w = i == 3 ? lambda : 1.0;
      p1 += w * posteriors.p[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)][0];
      p2 += w * posteriors.p[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)][1];
    }
    p1_table[static_cast<std::size_t>(code)] = static_cast<float>(p1);
    p2_table[static_cast<std::size_t>(code)] = static_cast<float>(p2);
  }
  // The decision and the probability also depend on the code only: tabulated too, with code 0 (outside M: no
  // classifier says drivable) giving 0 and 0. Per cell that leaves a branch-free code, two lookups and a count.
  std::array<uint8_t, 16> yes_table{};
  std::array<float, 16> probability_table{};
  for (std::size_t code = 1; code < 16; ++code) {
    const float p1 = p1_table[code], p2 = p2_table[code];
    yes_table[code] = p1 > p2 ? 1 : 0;
    probability_table[code] = p1 / (p1 + p2);
  }
  const std::size_t n = drivable.size();
  const uint8_t* __restrict a1 = m1.data();
  const uint8_t* __restrict a2 = m2.data();
  const uint8_t* __restrict a3 = m3.data();
  uint8_t* __restrict out = drivable.data();
  float* __restrict prob = probability.data();
  // Four histograms used in turn, so that runs of equal codes do not chain every count through one memory slot.
  std::array<std::array<int64_t, 16>, 4> seen{};
  const auto decide = [&](std::size_t c) noexcept {
    const unsigned a = a1[c] ? 1u : 0u, b = a2[c] ? 1u : 0u, d = a3[c] ? 1u : 0u;
    const std::size_t code = a | (b << 1) | (d << 2) | ((b & d) << 3);
    out[c] = yes_table[code];
    prob[c] = probability_table[code];
    ++seen[c & 3u][code];
  };
  std::size_t c = 0;
#if defined(__SSE2__)
  // Most of the grid is outside M = M1 | M2 | M3 in large areas: sixteen such cells at a time are two stores.
  const __m128i zero = _mm_setzero_si128();
  for (; c + 16 <= n; c += 16) {
    const __m128i any = _mm_or_si128(_mm_or_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a1 + c)),
                                                  _mm_loadu_si128(reinterpret_cast<const __m128i*>(a2 + c))),
                                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(a3 + c)));
    if (_mm_movemask_epi8(_mm_cmpeq_epi8(any, zero)) == 0xFFFF) {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + c), zero);
      for (std::size_t k = 0; k < 16; k += 4) _mm_storeu_ps(prob + c + k, _mm_setzero_ps());
      continue;
    }
    for (std::size_t k = c; k < c + 16; ++k) decide(k);
  }
#endif
  for (; c < n; ++c) decide(c);
  std::array<int64_t, 16> decided{}, undecided{};
  // Code 0 is outside M: not counted.
  for (std::size_t code = 1; code < 16; ++code) {
    const int64_t cells = seen[0][code] + seen[1][code] + seen[2][code] + seen[3][code];
    (yes_table[code] ? decided : undecided)[code] = cells;
  }
  for (std::size_t code = 0; code < 16; ++code) {
    counts.candidates += decided[code] + undecided[code];
    counts.drivable += decided[code];
    for (int i = 0; i < kClassifiers; ++i) {
      const std::size_t j = ((code >> i) & 1u) ? 0 : 1;
      counts.in_drivable[static_cast<std::size_t>(i)][j] += decided[code];
      counts.in_other[static_cast<std::size_t>(i)][j] += undecided[code];
    }
  }
}

Posteriors estimate_posteriors(const FusionCounts& counts, double min_p, double max_p) noexcept {
  Posteriors out;
  // Eq. 26; the +1 of the paper's second denominator is applied to both so an empty A_d divides safely.
  const double drivable = static_cast<double>(counts.drivable) + 1.0;
  const double other = static_cast<double>(counts.candidates - counts.drivable) + 1.0;
  for (std::size_t i = 0; i < kClassifiers; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      const double t1 = static_cast<double>(counts.in_drivable[i][j]) / drivable;
      const double t2 = static_cast<double>(counts.in_other[i][j]) / other;
      const double sum = t1 + t2;
      // Eqs. 27-29; with no evidence at all the classifier says nothing (0.5).
      const double q1 = sum > 0.0 ? t1 / sum : 0.5;
      const double q2 = sum > 0.0 ? t2 / sum : 0.5;
      out.p[i][j] = {std::clamp(q1, min_p, max_p), std::clamp(q2, min_p, max_p)};
    }
  }
  return out;
}

Posteriors mean_posteriors(std::span<const Posteriors> history) noexcept {
  Posteriors out;
  if (history.empty()) return out;
  for (const Posteriors& h : history) {
    for (std::size_t i = 0; i < kClassifiers; ++i) {
      for (std::size_t j = 0; j < 2; ++j) {
        for (std::size_t k = 0; k < 2; ++k) out.p[i][j][k] += h.p[i][j][k];
      }
    }
  }
  const double scale = 1.0 / static_cast<double>(history.size());
  for (auto& classifier : out.p) {
    for (auto& given : classifier) {
      for (double& v : given) v *= scale;
    }
  }
  return out;
}

void vote_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3, int v_th,
                 std::span<uint8_t> drivable, std::span<float> probability) noexcept {
  const std::size_t n = drivable.size();
  for (std::size_t c = 0; c < n; ++c) {
    const int votes = (m1[c] ? 1 : 0) + (m2[c] ? 1 : 0) + (m3[c] ? 1 : 0);
    drivable[c] = votes >= v_th ? 1 : 0;
    probability[c] = static_cast<float>(votes) / 3.0f;
  }
}

}  // namespace drivable::pipeline

#include "pipeline/stages/road_candidates.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <numbers>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "pipeline/stages/road_kernels_ground.h"
#include "pipeline/stages/smoothness_angles.h"

namespace drivable::pipeline {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kDegToRad = kPi / 180.0f;

float squared_distance(const PointsView& p, std::size_t a, std::size_t b) noexcept {
  const float dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b], dz = p.z[a] - p.z[b];
  return dx * dx + dy * dy + dz * dz;
}

float distance(const PointsView& p, std::size_t a, std::size_t b) noexcept { return std::sqrt(squared_distance(p, a, b)); }

// v = sqrt(v) element-wise (v >= 0).
void sqrt_in_place(std::span<float> v) noexcept {
  std::size_t i = 0;
#if defined(__SSE2__)
  for (; i + 4 <= v.size(); i += 4) _mm_storeu_ps(v.data() + i, _mm_sqrt_ps(_mm_loadu_ps(v.data() + i)));
#endif
  for (; i < v.size(); ++i) v[i] = std::sqrt(v[i]);
}

// Population variance of gaps[0..n); +inf when fewer than two gaps (fewer than three points).
float gap_variance(const float* gaps, int n) noexcept {
  if (n < 2) return kInf;
  float sum = 0.0f;
  for (int k = 0; k < n; ++k) sum += gaps[k];
  const float mean = sum / static_cast<float>(n);
  float acc = 0.0f;
  for (int k = 0; k < n; ++k) acc += (gaps[k] - mean) * (gaps[k] - mean);
  return acc / static_cast<float>(n);
}

// s_d of Eq. 9 from the gaps between consecutive neighbours of each side (nearest first).
float side_deviation(const float* left_gaps, int n_left, const float* right_gaps, int n_right) noexcept {
  return std::sqrt(std::min(gap_variance(left_gaps, n_left - 1), gap_variance(right_gaps, n_right - 1)));
}

// Writes the vectors p -> L_n, p -> R_n of one pixel into `lane` of the batch (n < pairs).
void fill_lane(const PointsView& p, std::size_t centre, const int32_t* left, const int32_t* right, int pairs,
               std::size_t lane, AngleBatch& batch) noexcept {
  const float cx = p.x[centre], cy = p.y[centre], cz = p.z[centre];
  for (int k = 0; k < pairs; ++k) {
    const auto l = static_cast<std::size_t>(left[k]), r = static_cast<std::size_t>(right[k]);
    const auto uk = static_cast<std::size_t>(k);
    batch.ax[uk][lane] = p.x[l] - cx;
    batch.ay[uk][lane] = p.y[l] - cy;
    batch.az[uk][lane] = p.z[l] - cz;
    batch.bx[uk][lane] = p.x[r] - cx;
    batch.by[uk][lane] = p.y[r] - cy;
    batch.bz[uk][lane] = p.z[r] - cz;
  }
}

// s_a from the angle sum of `pairs` pairs: pi minus the mean angle (the paper's mean, summed nearest first).
float angle_term(float angle_sum, int pairs) noexcept { return kPi - angle_sum / static_cast<float>(pairs); }

// s_a of Eq. 9 for one pixel; +inf without a pair.
float angle_smoothness(const PointsView& p, std::size_t centre, const int32_t* left, int n_left, const int32_t* right,
                       int n_right) noexcept {
  const int pairs = std::min(n_left, n_right);
  if (pairs == 0) return kInf;
  AngleBatch batch{};
  fill_lane(p, centre, left, right, pairs, 0, batch);
  AngleSums sums{};
  angle_sums(batch, pairs, sums);
  return angle_term(sums[0], pairs);
}

// Bit lane set where v[lane] < limit (false for NaN, as the scalar compare).
unsigned lanes_below(const AngleSums& v, float limit) noexcept {
  unsigned bits = 0;
#if defined(__SSE2__)
  const __m128 vlimit = _mm_set1_ps(limit);
  for (std::size_t half = 0; half < v.size(); half += 4) {
    bits |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(v.data() + half), vlimit))) << half;
  }
#else
  for (std::size_t lane = 0; lane < v.size(); ++lane) bits |= (v[lane] < limit ? 1u : 0u) << lane;
#endif
  return bits;
}

// kLaneBytes[bits]: byte lane (in memory order) is 1 where bit lane of `bits` is set.
constexpr std::array<uint64_t, 256> make_lane_bytes() noexcept {
  std::array<uint64_t, 256> table{};
  for (std::size_t bits = 0; bits < table.size(); ++bits) {
    std::array<uint8_t, 8> bytes{};
    for (std::size_t lane = 0; lane < bytes.size(); ++lane) bytes[lane] = static_cast<uint8_t>((bits >> lane) & 1u);
    table[bits] = std::bit_cast<uint64_t>(bytes);
  }
  return table;
}
constexpr std::array<uint64_t, 256> kLaneBytes = make_lane_bytes();
static_assert(kAngleLanes == 8, "push_run writes one 8-byte word of candidates per run");

// Pixels that passed Eq. 8, the slope test and s_d, waiting for their angles (computed kAngleLanes at a time).
class AngleQueue {
 public:
  AngleQueue(const PointsView& points, float threshold, std::span<uint8_t> candidate) noexcept
      : points_(points), threshold_(threshold), candidate_(candidate) {}

  void push(std::size_t pixel, const int32_t* left, const int32_t* right, int pairs) noexcept {
    const auto lane = static_cast<std::size_t>(lanes_);
    // The indices only (gathered_angle_sums forms the vectors p -> L_n, p -> R_n of the whole batch).
    indices_.centre[lane] = static_cast<int32_t>(pixel);
    for (int k = 0; k < pairs; ++k) {
      indices_.left[static_cast<std::size_t>(k)][lane] = left[k];
      indices_.right[static_cast<std::size_t>(k)][lane] = right[k];
    }
    pixel_[lane] = pixel;
    pairs_[lane] = pairs;
    indices_.pairs[lane] = pairs;
    batch_pairs_ = std::max(batch_pairs_, pairs);
    if (++lanes_ == kAngleLanes) flush();
  }

  // Eight consecutive pixels i0 .. i0 + 7 of one row whose neighbours are i -+ step * (n + 1), n < pairs (all in
  // the row): the angles are one run kernel on the coordinates; only the pixels whose bit is set in `keep` (bit
  // lane) can become candidates.
  void push_run(std::size_t i0, int step, int pairs, unsigned keep) noexcept {
    keep &= run_angle_candidates(RunCoordinates{points_.x.data() + i0, points_.y.data() + i0, points_.z.data() + i0},
                                 step, pairs, threshold_);
    // Eight candidate bytes at once (0 or 1 each, bit lane -> byte lane); their sum is the number of new candidates
    // (std::popcount would be a library call without the POPCNT instruction, which x86-64 does not guarantee).
    const uint64_t lanes = kLaneBytes[keep];
    uint64_t bytes = 0;
    std::memcpy(&bytes, candidate_.data() + i0, sizeof bytes);
    bytes |= lanes;
    std::memcpy(candidate_.data() + i0, &bytes, sizeof bytes);
    count_ += static_cast<int>((lanes * 0x0101010101010101ULL) >> 56);
  }

  // Decides every queued pixel; returns the candidates found so far.
  int flush() noexcept {
    if (lanes_ > 0) {
      for (std::size_t lane = static_cast<std::size_t>(lanes_); lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
        indices_.centre[lane] = indices_.centre[0];  // unused lanes: no pairs, a valid centre
        indices_.pairs[lane] = 0;
      }
      AngleSums sums;
      gathered_angle_sums(RunCoordinates{points_.x.data(), points_.y.data(), points_.z.data()}, indices_,
                          batch_pairs_, sums);
      for (std::size_t lane = 0; lane < static_cast<std::size_t>(lanes_); ++lane) {
        if (angle_term(sums[lane], pairs_[lane]) < threshold_) {
          candidate_[pixel_[lane]] = 1;
          ++count_;
        }
      }
    }
    lanes_ = 0;
    batch_pairs_ = 0;
    return count_;
  }

 private:
  const PointsView& points_;
  float threshold_;
  std::span<uint8_t> candidate_;
  IndexBatch indices_;  // entries are written before they are read (push, flush)
  std::array<std::size_t, kAngleLanes> pixel_{};
  std::array<int, kAngleLanes> pairs_{};
  int lanes_ = 0, batch_pairs_ = 0, count_ = 0;
};

// One lane of a GapBatch side: gaps[k] is gap k of that lane.
class GapLane {
 public:
  GapLane(AngleBatch::Plane& plane, std::size_t lane) noexcept : plane_(plane), lane_(lane) {}
  float& operator[](std::size_t k) noexcept { return plane_[k][lane_]; }

 private:
  AngleBatch::Plane& plane_;
  std::size_t lane_;
};

// Pixels of the one-pixel path (beside holes in the ground, near the ends of a beam's ground) that passed Eq. 8 and
// the slope test, with their neighbours: s_d of Eq. 9 kAngleLanes pixels at a time (side_deviations_counted; one
// pixel at a time, its sums are chains of dependent additions), the ones below their row's S_dth queued for the
// angles. The neighbour lists of the next pixel are written in place (left(), left_gaps(), ...) before push().
class DeviationQueue {
 public:
  explicit DeviationQueue(AngleQueue& angles) noexcept : angles_(angles) {}

  int32_t* left() noexcept { return left_[lane()].data(); }
  int32_t* right() noexcept { return right_[lane()].data(); }
  GapLane left_gaps() noexcept { return GapLane(gaps_.left, lane()); }
  GapLane right_gaps() noexcept { return GapLane(gaps_.right, lane()); }

  // n_left / n_right neighbours (n - 1 gaps each side) of `pixel` written; s_d must stay below s_d_limit.
  void push(std::size_t pixel, int n_left, int n_right, float s_d_limit) noexcept {
    const std::size_t l = lane();
    pixel_[l] = pixel;
    left_count_[l] = n_left - 1;
    right_count_[l] = n_right - 1;
    pairs_[l] = std::min(n_left, n_right);
    limit_[l] = s_d_limit;
    if (++lanes_ == kAngleLanes) flush();
  }

  // Decides every queued pixel's s_d (the angles of those that pass are queued in `angles`).
  void flush() noexcept {
    if (lanes_ == 0) return;
    for (std::size_t l = static_cast<std::size_t>(lanes_); l < static_cast<std::size_t>(kAngleLanes); ++l) {
      left_count_[l] = right_count_[l] = 0;  // unused lanes: +inf, not read below
    }
    AngleSums s_d;
    side_deviations_counted(gaps_, left_count_, right_count_, s_d);
    for (std::size_t l = 0; l < static_cast<std::size_t>(lanes_); ++l) {
      if (s_d[l] < limit_[l]) angles_.push(pixel_[l], left_[l].data(), right_[l].data(), pairs_[l]);
    }
    lanes_ = 0;
  }

 private:
  [[nodiscard]] std::size_t lane() const noexcept { return static_cast<std::size_t>(lanes_); }

  AngleQueue& angles_;
  GapBatch gaps_{};  // zero at first: lanes' entries beyond their counts are masked, but never indeterminate
  std::array<std::array<int32_t, kMaxSmoothnessNeighbours>, kAngleLanes> left_, right_;  // written before read
  std::array<std::size_t, kAngleLanes> pixel_{};
  GapCounts left_count_{}, right_count_{};
  std::array<int, kAngleLanes> pairs_{};
  std::array<float, kAngleLanes> limit_{};
  int lanes_ = 0;
};

// Eq. 9 given the neighbours (nearest first) and the gaps between consecutive neighbours of each side.
Smoothness smoothness_core(const PointsView& p, std::size_t centre, const int32_t* left, int n_left,
                           const int32_t* right, int n_right, const float* left_gaps, const float* right_gaps) noexcept {
  Smoothness s;
  s.s_d = side_deviation(left_gaps, n_left, right_gaps, n_right);
  s.s_a = angle_smoothness(p, centre, left, n_left, right, n_right);
  return s;
}

// The rise from a to b is steeper than `slope` (tan) plus `tolerance_m`.
bool too_steep(const PointsView& p, std::size_t a, std::size_t b, float slope, float tolerance_m) noexcept {
  const float dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
  return std::fabs(p.z[a] - p.z[b]) > slope * std::sqrt(dx * dx + dy * dy) + tolerance_m;
}

bool is_ground(uint8_t label) noexcept { return label == static_cast<uint8_t>(PointLabel::kGround); }
bool blocks_road(uint8_t label) noexcept { return label == static_cast<uint8_t>(PointLabel::kObstacle); }

// The Eq. 8 and slope tests of road_candidates for the kAngleLanes pixels i0 .. of one row (columns inside the row,
// so their left / right neighbours need no wrap): bit lane set where the pixel passes (road_kernels_ground.h).
unsigned run_ground_tests(const PointsView& p, std::span<const uint8_t> label, std::size_t i0, std::size_t ucols,
                          bool has_up, bool has_down, float slope, float tolerance_m) noexcept {
  GroundTestRun run;
  run.x = p.x.data() + i0;
  run.y = p.y.data() + i0;
  run.z = p.z.data() + i0;
  run.label = label.data() + i0;
  run.row_stride = static_cast<std::ptrdiff_t>(ucols);
  run.has_up = has_up;
  run.has_down = has_down;
  run.slope = slope;
  run.tolerance_m = tolerance_m;
  return pipeline::run_ground_tests(run);
}

// road_candidates for the eight ground pixels i0 .. i0 + 7 (ground-point index k0 ..) of a run of ground columns
// that extends window * step columns beyond them on both sides: the left / right neighbours are k -+ step * (n + 1),
// so their gaps are offset loads of gap_prev / gap_next. `keep` holds the results of run_ground_tests.
void regular_run(std::size_t i0, int k0, int step, int window, float s_d_limit, unsigned keep,
                 std::span<const float> gap_prev, std::span<const float> gap_next, AngleQueue& angles) noexcept {
  if (keep == 0) return;
  AngleSums s_d;
  const auto k = static_cast<std::size_t>(k0);
  // window - 1 gaps between the window neighbours of one side
  run_side_deviations(gap_prev.data() + k, gap_next.data() + k, step, window - 1, s_d);
  keep &= lanes_below(s_d, s_d_limit);
  if (keep != 0) angles.push_run(i0, step, window, keep);
}

// The ground columns of one row in order into `column` (row.size() entries); returns their number.
int ground_columns(std::span<const uint8_t> row, std::span<int32_t> column) noexcept {
  const int cols = static_cast<int>(row.size());
  int m = 0, c = 0;
#if defined(__SSE2__)
  // Sixteen ground pixels in a row are sixteen consecutive columns.
  const __m128i ground = _mm_set1_epi8(static_cast<char>(PointLabel::kGround));
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  for (; c + 16 <= cols; c += 16) {
    const __m128i labels = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row.data() + c));
    auto mask = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(labels, ground)));
    if (mask != 0xffffu) {
      for (; mask != 0; mask &= mask - 1) column[static_cast<std::size_t>(m++)] = c + std::countr_zero(mask);
      continue;
    }
    for (int q = 0; q < 16; q += 4) {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(column.data() + m + q), _mm_add_epi32(_mm_set1_epi32(c + q), lane));
    }
    m += 16;
  }
#endif
  for (; c < cols; ++c) {
    // Written for every column, kept for ground ones (no branch; m <= c, so the entry exists).
    column[static_cast<std::size_t>(m)] = c;
    m += is_ground(row[static_cast<std::size_t>(c)]) ? 1 : 0;
  }
  return m;
}

// gap[j] = squared distance from pixel i + j to pixel i + j + step, j < 4 (the operations of squared_distance).
void contiguous_gaps4(const PointsView& p, std::size_t i, int step, float* gap) noexcept {
  const auto s = static_cast<std::size_t>(step);
#if defined(__SSE2__)
  const __m128 dx = _mm_sub_ps(_mm_loadu_ps(p.x.data() + i), _mm_loadu_ps(p.x.data() + i + s));
  const __m128 dy = _mm_sub_ps(_mm_loadu_ps(p.y.data() + i), _mm_loadu_ps(p.y.data() + i + s));
  const __m128 dz = _mm_sub_ps(_mm_loadu_ps(p.z.data() + i), _mm_loadu_ps(p.z.data() + i + s));
  _mm_storeu_ps(gap, _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz)));
#else
  for (std::size_t j = 0; j < 4; ++j) gap[j] = squared_distance(p, i + j, i + j + s);
#endif
}

// Stride-1 gaps of one beam: gap_next[k] = distance from ground point k to k + 1, gap_prev[k] = from k to k - 1
// (circular; the same pair in the same order as gap_next[k - 1]). `column` holds the beam's m >= 2 ground columns.
void stride_one_gaps(const PointsView& p, std::size_t row0, std::span<const int32_t> column, std::span<float> gap_next,
                     std::span<float> gap_prev) noexcept {
  const std::size_t m = column.size();
  std::size_t k = 0;
  // Four ground points in five consecutive columns: their pixels and successors are plain loads.
  while (k + 4 < m) {
    if (column[k + 4] - column[k] == 4) {
      contiguous_gaps4(p, row0 + static_cast<std::size_t>(column[k]), 1, gap_next.data() + k);
      k += 4;
    } else {
      gap_next[k] = squared_distance(p, row0 + static_cast<std::size_t>(column[k]), row0 + static_cast<std::size_t>(column[k + 1]));
      ++k;
    }
  }
  for (; k < m; ++k) {
    const std::size_t nk = k + 1 == m ? 0 : k + 1;
    gap_next[k] = squared_distance(p, row0 + static_cast<std::size_t>(column[k]), row0 + static_cast<std::size_t>(column[nk]));
  }
  // Squared above, rooted here in one vector pass (the same correctly rounded square root as distance()).
  sqrt_in_place(gap_next.first(m));
  gap_prev[0] = gap_next[m - 1];
  std::copy_n(gap_next.begin(), m - 1, gap_prev.begin() + 1);
}

}  // namespace

namespace {
// The rows [row_begin, row_end) of road_candidates; their candidate bytes must be 0 on entry.
int candidate_rows(const PointsView& points, std::span<const uint8_t> point_label, int rows, int cols,
                   std::span<const float> s_dth, std::span<const int32_t> stride, const SmoothnessParams& params,
                   int row_begin, int row_end, std::span<int32_t> index_scratch, std::span<float> gap_scratch,
                   std::span<uint8_t> candidate) noexcept;
}  // namespace

void road_input_labels(std::span<const int32_t> pixel_cell, std::span<const uint8_t> point_label,
                       std::span<const uint8_t> step_cell, std::span<uint8_t> out) noexcept {
  const std::size_t n = std::min({out.size(), pixel_cell.size(), point_label.size()});
  const auto none = static_cast<uint8_t>(PointLabel::kNone), ground = static_cast<uint8_t>(PointLabel::kGround);
  const auto obstacle = static_cast<uint8_t>(PointLabel::kObstacle);
  // Plain pointers: a byte store may alias any buffer, so through the spans every pixel would reload them.
  const int32_t* cell = pixel_cell.data();
  const uint8_t* label = point_label.data();
  const uint8_t* step = step_cell.data();
  uint8_t* to = out.data();
  const auto one = [&](std::size_t i) noexcept {
    if (cell[i] < 0) {
      to[i] = none;
    } else if (label[i] == ground && step[static_cast<std::size_t>(cell[i])]) {
      to[i] = obstacle;
    } else {
      to[i] = label[i];
    }
  };
  std::size_t i = 0;
#if defined(__SSE2__)
  // Sixteen pixels per step: kNone where the cell is negative, the label elsewhere; then only the ground points in
  // the map look up their cell's step flag.
  const __m128i vground = _mm_set1_epi8(static_cast<char>(ground)), vnone = _mm_set1_epi8(static_cast<char>(none));
  for (; i + 16 <= n; i += 16) {
    const auto cells = [&](std::size_t q) noexcept {
      return _mm_srai_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(cell + i + q)), 31);
    };
    // All-ones bytes where the cell is negative (the sign, saturated from 32 to 8 bits).
    const __m128i outside = _mm_packs_epi16(_mm_packs_epi32(cells(0), cells(4)), _mm_packs_epi32(cells(8), cells(12)));
    const __m128i labels = _mm_loadu_si128(reinterpret_cast<const __m128i*>(label + i));
    const __m128i kept = _mm_or_si128(_mm_and_si128(outside, vnone), _mm_andnot_si128(outside, labels));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(to + i), kept);
    auto lookups = static_cast<unsigned>(_mm_movemask_epi8(_mm_andnot_si128(outside, _mm_cmpeq_epi8(labels, vground))));
    for (; lookups != 0; lookups &= lookups - 1) {
      const std::size_t j = i + static_cast<std::size_t>(std::countr_zero(lookups));
      if (step[static_cast<std::size_t>(cell[j])]) to[j] = obstacle;
    }
  }
#endif
  for (; i < n; ++i) one(i);
}

Smoothness beam_smoothness(const PointsView& points, int32_t centre, std::span<const int32_t> left,
                           std::span<const int32_t> right) noexcept {
  std::array<float, kMaxSmoothnessNeighbours> left_gaps{}, right_gaps{};
  const int n_left = std::min(static_cast<int>(left.size()), kMaxSmoothnessNeighbours);
  const int n_right = std::min(static_cast<int>(right.size()), kMaxSmoothnessNeighbours);
  for (int k = 0; k + 1 < n_left; ++k) {
    left_gaps[static_cast<std::size_t>(k)] =
        distance(points, static_cast<std::size_t>(left[static_cast<std::size_t>(k)]), static_cast<std::size_t>(left[static_cast<std::size_t>(k + 1)]));
  }
  for (int k = 0; k + 1 < n_right; ++k) {
    right_gaps[static_cast<std::size_t>(k)] =
        distance(points, static_cast<std::size_t>(right[static_cast<std::size_t>(k)]), static_cast<std::size_t>(right[static_cast<std::size_t>(k + 1)]));
  }
  return smoothness_core(points, static_cast<std::size_t>(centre), left.data(), n_left, right.data(), n_right,
                         left_gaps.data(), right_gaps.data());
}

int road_candidates(const PointsView& points, std::span<const uint8_t> point_label, int rows, int cols,
                    std::span<const float> s_dth, std::span<const int32_t> stride, const SmoothnessParams& params,
                    std::span<int32_t> index_scratch, std::span<float> gap_scratch,
                    std::span<uint8_t> candidate) noexcept {
  std::fill(candidate.begin(), candidate.end(), uint8_t{0});
  return candidate_rows(points, point_label, rows, cols, s_dth, stride, params, 0, rows, index_scratch, gap_scratch,
                        candidate);
}

int road_candidates_rows(const PointsView& points, std::span<const uint8_t> point_label, int rows, int cols,
                         std::span<const float> s_dth, std::span<const int32_t> stride, const SmoothnessParams& params,
                         int row_begin, int row_end, std::span<int32_t> index_scratch, std::span<float> gap_scratch,
                         std::span<uint8_t> candidate) noexcept {
  row_begin = std::clamp(row_begin, 0, rows);
  row_end = std::clamp(row_end, row_begin, rows);
  const auto ucols = static_cast<std::size_t>(std::max(cols, 0));
  std::fill(candidate.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(row_begin) * ucols),
            candidate.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(row_end) * ucols), uint8_t{0});
  return candidate_rows(points, point_label, rows, cols, s_dth, stride, params, row_begin, row_end, index_scratch,
                        gap_scratch, candidate);
}

namespace {

int candidate_rows(const PointsView& points, std::span<const uint8_t> point_label, int rows, int cols,
                   std::span<const float> s_dth, std::span<const int32_t> stride, const SmoothnessParams& params,
                   int row_begin, int row_end, std::span<int32_t> index_scratch, std::span<float> gap_scratch,
                   std::span<uint8_t> candidate) noexcept {
  const int window = std::clamp(params.neighbours, 1, kMaxSmoothnessNeighbours);
  const float max_slope = std::tan(params.max_slope_deg * kDegToRad);
  const auto ucols = static_cast<std::size_t>(cols);
  // Per row: the ground columns in order, and for each ground point the next / previous ground point at least
  // `step` columns away (circular; -1 = none) with the distance to it.
  const std::span<int32_t> column = index_scratch.first(ucols);
  const std::span<int32_t> next = index_scratch.subspan(ucols, ucols);
  const std::span<int32_t> prev = index_scratch.subspan(2 * ucols, ucols);
  const std::span<float> gap_next = gap_scratch.first(ucols);
  const std::span<float> gap_prev = gap_scratch.subspan(ucols, ucols);
  AngleQueue angles(points, params.angle_threshold_rad, candidate);
  DeviationQueue deviations(angles);
  for (int r = row_begin; r < row_end; ++r) {
    const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
    const int m = ground_columns(point_label.subspan(row0, ucols), column);
    if (m < 2) continue;
    const int step = stride.empty() ? 1 : std::clamp(stride[static_cast<std::size_t>(r)], 1, kMaxNeighbourStride);
    const int span_cols = window * step;  // neighbours lie within this many columns of the pixel
    // Column of ground point q (q in [0, 2m): the second lap is shifted by one turn).
    const auto col_of = [&](int q) noexcept {
      return q < m ? column[static_cast<std::size_t>(q)] : column[static_cast<std::size_t>(q - m)] + cols;
    };
    if (step == 1) {
      // Stride 1: the next / previous ground point is the neighbour in `column` (circular) and the backward gap of
      // a point is the forward gap of its predecessor; next / prev stay unused (the chains below are index
      // arithmetic).
      stride_one_gaps(points, row0, column.first(static_cast<std::size_t>(m)), gap_next, gap_prev);
    } else {
      for (int k = 0, q = 1; k < m; ++k) {
        // Four ground points whose columns and the step columns after them are all ground: the next ones are
        // k + step, four plain loads apart (q = the last of them, a valid start for the search of k + 4).
        if (k + 3 + step < m && column[static_cast<std::size_t>(k + 3 + step)] - column[static_cast<std::size_t>(k)] == 3 + step) {
          contiguous_gaps4(points, row0 + static_cast<std::size_t>(column[static_cast<std::size_t>(k)]), step,
                           gap_next.data() + k);
          for (int j = 0; j < 4; ++j) next[static_cast<std::size_t>(k + j)] = k + j + step;
          k += 3;
          q = k + step;
          continue;
        }
        if (q <= k) q = k + 1;
        const int ck = column[static_cast<std::size_t>(k)];
        while (q < k + m && col_of(q) - ck < step) ++q;
        const int nk = q < k + m ? (q < m ? q : q - m) : -1;
        next[static_cast<std::size_t>(k)] = nk;
        // Squared here, rooted below in one vector pass (the same correctly rounded square root as distance()).
        gap_next[static_cast<std::size_t>(k)] =
            nk >= 0 ? squared_distance(points, row0 + static_cast<std::size_t>(ck),
                                       row0 + static_cast<std::size_t>(column[static_cast<std::size_t>(nk)]))
                    : 0.0f;
      }
      sqrt_in_place(gap_next.first(static_cast<std::size_t>(m)));
      for (int k = m - 1, q = m - 2 + m; k >= 0; --k) {
        // Four ground points k - 3 .. k whose step columns before are all ground: the previous ones are k - step
        // (q = the last of them in the doubled index space, a valid start for the search of k - 4), with the
        // forward gaps of those.
        if (k - 3 - step >= 0 && column[static_cast<std::size_t>(k)] - column[static_cast<std::size_t>(k - 3 - step)] == 3 + step) {
          for (int j = k - 3; j <= k; ++j) {
            prev[static_cast<std::size_t>(j)] = j - step;
            gap_prev[static_cast<std::size_t>(j)] = gap_next[static_cast<std::size_t>(j - step)];
          }
          k -= 3;
          q = k - step + m;
          continue;
        }
        // Walk down from k + m - 1 (the previous lap) in the doubled index space.
        if (q >= k + m) q = k + m - 1;
        const int ck = column[static_cast<std::size_t>(k)] + cols;
        while (q > k && ck - col_of(q) < step) --q;
        const int pk = q > k ? (q < m ? q : q - m) : -1;
        prev[static_cast<std::size_t>(k)] = pk;
        if (pk >= 0 && next[static_cast<std::size_t>(pk)] == k) {
          // The same pair, in the same order, as the forward gap of pk (always so for stride 1).
          gap_prev[static_cast<std::size_t>(k)] = gap_next[static_cast<std::size_t>(pk)];
        } else if (pk >= 0) {
          gap_prev[static_cast<std::size_t>(k)] =
              distance(points, row0 + static_cast<std::size_t>(column[static_cast<std::size_t>(pk)]), row0 + static_cast<std::size_t>(ck - cols));
        }
      }
    }
    // Integer modulo is slow on this path: indices wrap by one compare instead.
    const auto wrap = [](int v, int n) noexcept { return v < 0 ? v + n : (v >= n ? v - n : v); };
    // Eq. 8 on the four range-map neighbours (a neighbour without a point in the grid does not count) and the
    // slope to the ground neighbours in the beams above and below.
    const auto passes_ground_tests = [&](int c) noexcept {
      const std::size_t i = row0 + static_cast<std::size_t>(c);
      const uint8_t up = r + 1 < rows ? point_label[i + ucols] : uint8_t{0};
      const uint8_t down = r > 0 ? point_label[i - ucols] : uint8_t{0};
      const uint8_t left_label = point_label[row0 + static_cast<std::size_t>(wrap(c - 1, cols))];
      const uint8_t right_label = point_label[row0 + static_cast<std::size_t>(wrap(c + 1, cols))];
      // A neighbour farther than kEq8ReachM is not near enough to say anything about this point (a sparse sensor's
      // next beam up can land metres away, on a wall).
      const auto blocks = [&](uint8_t label, std::size_t j) noexcept {
        return blocks_road(label) && squared_distance(points, i, j) <= kEq8ReachM * kEq8ReachM;
      };
      if ((r + 1 < rows && blocks(up, i + ucols)) || (r > 0 && blocks(down, i - ucols)) ||
          blocks(left_label, row0 + static_cast<std::size_t>(wrap(c - 1, cols))) ||
          blocks(right_label, row0 + static_cast<std::size_t>(wrap(c + 1, cols)))) {
        return false;
      }
      return !((is_ground(up) && too_steep(points, i, i + ucols, max_slope, params.slope_tolerance_m)) ||
               (is_ground(down) && too_steep(points, i, i - ucols, max_slope, params.slope_tolerance_m)));
    };
    // The same tests for the pixels of the one-pixel path below: columns 1 .. cols - 2 in blocks of kAngleLanes
    // from column 1 (their left / right neighbours need no wrap) take run_ground_tests once per block (the pixels
    // beside a hole come in runs of columns); the columns at the row's ends one at a time.
    int tested_block = -1;
    unsigned tested_bits = 0;
    const auto ground_tests = [&](int c) noexcept {
      if (c < 1) return passes_ground_tests(c);
      const int block = (c - 1) / kAngleLanes, c0 = 1 + block * kAngleLanes;
      if (c0 + kAngleLanes > cols - 1) return passes_ground_tests(c);
      if (block != tested_block) {
        tested_block = block;
        tested_bits = run_ground_tests(points, point_label, row0 + static_cast<std::size_t>(c0), ucols, r + 1 < rows,
                                       r > 0, max_slope, params.slope_tolerance_m);
      }
      return ((tested_bits >> (c - c0)) & 1u) != 0;
    };
    // Ground point k (span_cols <= k < m - span_cols) has all its neighbours at k -+ step * (n + 1): the
    // columns from span_cols before it to span_cols after it are all ground.
    const auto whole_window = [&](int k) noexcept {
      return column[static_cast<std::size_t>(k + span_cols)] - column[static_cast<std::size_t>(k - span_cols)] == 2 * span_cols;
    };
    const float s_d_limit = s_dth[static_cast<std::size_t>(r)];
    for (int k = 0; k < m;) {
      // Eight ground points in a run of ground columns that reaches span_cols beyond them on both sides (no wrap):
      // every neighbour chain is k -+ step * (n + 1) with all `window` neighbours present, so the gaps and vectors
      // are plain offset loads and s_d, s_a run eight pixels at a time with the operations of the one-pixel path.
      if (window >= 3 && k >= span_cols && k + kAngleLanes + span_cols <= m &&
          column[static_cast<std::size_t>(k + kAngleLanes - 1 + span_cols)] - column[static_cast<std::size_t>(k - span_cols)] ==
              kAngleLanes - 1 + 2 * span_cols) {
        const std::size_t i0 = row0 + static_cast<std::size_t>(column[static_cast<std::size_t>(k)]);
        regular_run(i0, k, step, window, s_d_limit,
                    run_ground_tests(points, point_label, i0, ucols, r + 1 < rows, r > 0, max_slope,
                                     params.slope_tolerance_m),
                    gap_prev, gap_next, angles);
        k += kAngleLanes;
        continue;
      }
      // The last pixels of such a run (fewer than eight whose window is whole, or the block above would have taken
      // them): the eight ending at the run's last such pixel, where the ones before k, decided already, are masked.
      if (window >= 3 && k >= span_cols && k + span_cols < m && whole_window(k)) {
        int end = k + 1;  // one past the last pixel of the run whose window is whole (at most k + 7)
        while (end + span_cols < m && whole_window(end)) ++end;
        const int k0 = end - kAngleLanes;
        if (k0 >= span_cols && column[static_cast<std::size_t>(end - 1 + span_cols)] -
                                       column[static_cast<std::size_t>(k0 - span_cols)] ==
                                   kAngleLanes - 1 + 2 * span_cols) {
          const std::size_t i0 = row0 + static_cast<std::size_t>(column[static_cast<std::size_t>(k0)]);
          const unsigned fresh = (0xffu << (k - k0)) & 0xffu;
          regular_run(i0, k0, step, window, s_d_limit,
                      fresh & run_ground_tests(points, point_label, i0, ucols, r + 1 < rows, r > 0, max_slope,
                                               params.slope_tolerance_m),
                      gap_prev, gap_next, angles);
          k = end;
          continue;
        }
      }
      const int c = column[static_cast<std::size_t>(k)];
      const std::size_t i = row0 + static_cast<std::size_t>(c);
      if (!ground_tests(c)) {
        ++k;
        continue;
      }
      // Written in place into the next lane of the s_d queue (only the first n_left / n_right entries are read).
      int32_t* const left = deviations.left();
      int32_t* const right = deviations.right();
      GapLane left_gaps = deviations.left_gaps(), right_gaps = deviations.right_gaps();
      int n_left = 0, n_right = 0;
      if (step == 1) {
        // Stride 1: the next / previous ground point is the neighbour in `column` (circular), so the chains are
        // index arithmetic rather than dependent loads of next / prev. Away from both ends of `column` (most
        // pixels) the indices and column distances need no wrap.
        const bool interior = k >= window && k + window < m;
        if (interior) {
          for (int j = 1; j <= window; ++j) {
            const int col = column[static_cast<std::size_t>(k - j)];
            if (c - col > span_cols) break;
            left[static_cast<std::size_t>(n_left)] = static_cast<int32_t>(row0) + col;
            left_gaps[static_cast<std::size_t>(n_left)] = gap_prev[static_cast<std::size_t>(k - j)];
            ++n_left;
          }
          for (int j = 1; j <= window; ++j) {
            const int col = column[static_cast<std::size_t>(k + j)];
            if (col - c > span_cols) break;
            right[static_cast<std::size_t>(n_right)] = static_cast<int32_t>(row0) + col;
            right_gaps[static_cast<std::size_t>(n_right)] = gap_next[static_cast<std::size_t>(k + j)];
            ++n_right;
          }
        }
        for (int kk = k; !interior && n_left < window;) {
          kk = kk == 0 ? m - 1 : kk - 1;
          if (kk == k) break;
          const int col = column[static_cast<std::size_t>(kk)];
          if (wrap(c - col, cols) > span_cols) break;
          left[static_cast<std::size_t>(n_left)] = static_cast<int32_t>(row0) + col;
          left_gaps[static_cast<std::size_t>(n_left)] = gap_prev[static_cast<std::size_t>(kk)];
          ++n_left;
        }
        for (int kk = k; !interior && n_right < window;) {
          kk = kk + 1 == m ? 0 : kk + 1;
          if (kk == k) break;
          const int col = column[static_cast<std::size_t>(kk)];
          if (wrap(col - c, cols) > span_cols) break;
          right[static_cast<std::size_t>(n_right)] = static_cast<int32_t>(row0) + col;
          right_gaps[static_cast<std::size_t>(n_right)] = gap_next[static_cast<std::size_t>(kk)];
          ++n_right;
        }
      } else {
        for (int kk = prev[static_cast<std::size_t>(k)]; kk >= 0 && kk != k && n_left < window;
             kk = prev[static_cast<std::size_t>(kk)]) {
          const int col = column[static_cast<std::size_t>(kk)];
          if (wrap(c - col, cols) > span_cols) break;
          left[static_cast<std::size_t>(n_left)] = static_cast<int32_t>(row0) + col;
          // Gap between this left neighbour and the next one further left.
          left_gaps[static_cast<std::size_t>(n_left)] = gap_prev[static_cast<std::size_t>(kk)];
          ++n_left;
        }
        for (int kk = next[static_cast<std::size_t>(k)]; kk >= 0 && kk != k && n_right < window;
             kk = next[static_cast<std::size_t>(kk)]) {
          const int col = column[static_cast<std::size_t>(kk)];
          if (wrap(col - c, cols) > span_cols) break;
          right[static_cast<std::size_t>(n_right)] = static_cast<int32_t>(row0) + col;
          right_gaps[static_cast<std::size_t>(n_right)] = gap_next[static_cast<std::size_t>(kk)];
          ++n_right;
        }
      }
      // s_d first (eight pixels at a time): a pixel that fails it needs no angles. Without a pair, s_a = +inf.
      if (n_left > 0 && n_right > 0) deviations.push(i, n_left, n_right, s_d_limit);
      ++k;
    }
  }
  deviations.flush();
  return angles.flush();
}

}  // namespace

}  // namespace drivable::pipeline

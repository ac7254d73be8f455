#include "pipeline/stages/reachable_box.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <emmintrin.h>
#include <numbers>

namespace drivable::pipeline {
namespace {

std::size_t at(int r, int c, int cols) noexcept {
  return static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
}

// fast_atan2's error bound (polar.h: below 0.0015 rad) with room for the float rounding of the bin computation.
constexpr double kAtanErrorRad = 0.002;

// One row of the separable 3 x 3 max (dilate) or min: `left` / `right` stand for the cells beside the row's ends.
void morph_row(const uint8_t* __restrict in, uint8_t* __restrict out, int n, bool dilate, uint8_t left,
               uint8_t right) noexcept {
  if (n == 1) {
    out[0] = dilate ? static_cast<uint8_t>(left | in[0] | right) : static_cast<uint8_t>(left & in[0] & right);
    return;
  }
  if (dilate) {
    out[0] = static_cast<uint8_t>(left | in[0] | in[1]);
    for (int c = 1; c + 1 < n; ++c) out[c] = static_cast<uint8_t>(in[c - 1] | in[c] | in[c + 1]);
    out[n - 1] = static_cast<uint8_t>(in[n - 2] | in[n - 1] | right);
  } else {
    out[0] = static_cast<uint8_t>(left & in[0] & in[1]);
    for (int c = 1; c + 1 < n; ++c) out[c] = static_cast<uint8_t>(in[c - 1] & in[c] & in[c + 1]);
    out[n - 1] = static_cast<uint8_t>(in[n - 2] & in[n - 1] & right);
  }
}

// The vertical pass: out = op(up, mid, down) over n cells.
void morph_column(const uint8_t* __restrict up, const uint8_t* __restrict mid, const uint8_t* __restrict down,
                  uint8_t* __restrict out, int n, bool dilate) noexcept {
  if (dilate) {
    for (int c = 0; c < n; ++c) out[c] = static_cast<uint8_t>(up[c] | mid[c] | down[c]);
  } else {
    for (int c = 0; c < n; ++c) out[c] = static_cast<uint8_t>(up[c] & mid[c] & down[c]);
  }
}

// reachable_area.cc's morph3 on the cells of `box`: cells off the grid count as unset for dilation and set for
// erosion, cells of the grid outside the box as unset (close_mask_box's contract makes them so).
void morph3_box(std::span<const uint8_t> in, const GridShape& grid, const CellBox& box, bool dilate,
                std::span<uint8_t> tmp, std::span<uint8_t> out, std::span<const uint8_t> zero_row,
                std::span<const uint8_t> outside_row) noexcept {
  const uint8_t outside = dilate ? 0 : 1;
  const int n = box.col1 - box.col0;
  const uint8_t left = box.col0 > 0 ? 0 : outside, right = box.col1 < grid.cols ? 0 : outside;
  for (int r = box.row0; r < box.row1; ++r) {
    morph_row(in.data() + at(r, box.col0, grid.cols), tmp.data() + at(r, box.col0, grid.cols), n, dilate, left, right);
  }
  // The rows beside the box: unset inside the grid, `outside` beyond it.
  const uint8_t* below = box.row0 > 0 ? zero_row.data() : outside_row.data();
  const uint8_t* above = box.row1 < grid.rows ? zero_row.data() : outside_row.data();
  for (int r = box.row0; r < box.row1; ++r) {
    const uint8_t* up = r > box.row0 ? tmp.data() + at(r - 1, box.col0, grid.cols) : below;
    const uint8_t* down = r + 1 < box.row1 ? tmp.data() + at(r + 1, box.col0, grid.cols) : above;
    morph_column(up, tmp.data() + at(r, box.col0, grid.cols), down, out.data() + at(r, box.col0, grid.cols), n, dilate);
  }
}

// The offsets of close_obstacles as rows: offsets k..k+n with the same dr and consecutive dc (dr = 0 may skip
// dc = 0, the cell itself, which is never a candidate) in the list's order. rows = -1: the list is not of that
// form (or has more rows than kMaxRows).
struct DiscRows {
  static constexpr int kMaxRows = 64;
  int rows = 0;
  int dr[kMaxRows], dc_first[kMaxRows], dc_last[kMaxRows];
};

DiscRows disc_rows(std::span<const std::pair<int, int>> offsets) noexcept {
  DiscRows d;
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    const auto [dr, dc] = offsets[i];
    const int last = d.rows - 1;
    if (d.rows > 0 && d.dr[last] == dr) {
      const bool next = dc == d.dc_last[last] + 1 || (dr == 0 && d.dc_last[last] == -1 && dc == 1);
      if (!next) return DiscRows{-1, {}, {}, {}};
      d.dc_last[last] = dc;
      continue;
    }
    for (int k = 0; k < d.rows; ++k) {
      if (d.dr[k] == dr) return DiscRows{-1, {}, {}, {}};  // the row came before: its order would change
    }
    if (d.rows == DiscRows::kMaxRows) return DiscRows{-1, {}, {}, {}};
    d.dr[d.rows] = dr;
    d.dc_first[d.rows] = d.dc_last[d.rows] = dc;
    ++d.rows;
  }
  return d;
}

// The first column c in [from, end) of grid row `row` (its first cell's index) with v[row + c] != 0, else end.
// `v` holds 0 / 1; eight bytes per load where they lie inside `v`.
int next_set(std::span<const uint8_t> v, std::size_t row, int from, int end) noexcept {
  int c = from;
  while (c < end) {
    const std::size_t i = row + static_cast<std::size_t>(c);
    const int n = std::min(8, end - c);
    if (i + 8 > v.size()) {
      for (int k = 0; k < n; ++k) {
        if (v[i + static_cast<std::size_t>(k)]) return c + k;
      }
      return end;
    }
    static_assert(std::endian::native == std::endian::little, "byte k of the load is bits 8k..8k+7");
    uint64_t w;
    std::memcpy(&w, v.data() + i, 8);
    if (n < 8) w &= (uint64_t{1} << (8 * n)) - 1;
    if (w != 0) return c + std::countr_zero(w) / 8;
    c += n;
  }
  return end;
}

// One row of one growth pass (grow_reachable_edges); __restrict so that the loop vectorises.
void grow_row(const uint8_t* __restrict here, const uint8_t* __restrict up, const uint8_t* __restrict down,
              const uint8_t* __restrict in_mask, const uint8_t* __restrict block, const uint8_t* __restrict open,
              uint8_t* __restrict out, std::size_t cols) noexcept {
  const auto grow = [&](std::size_t c, uint8_t side) noexcept {
    const auto next = static_cast<uint8_t>(up[c] | down[c] | side);
    const auto free = static_cast<uint8_t>((in_mask[c] != 0) & (block[c] == 0) & open[c] & (here[c] == 0));
    out[c] = static_cast<uint8_t>(out[c] | ((next != 0) & free));
  };
  if (cols == 1) {
    grow(0, 0);
    return;
  }
  grow(0, here[1]);
  // Every input is 0 or 1 here (upsampled masks, this function's own marks): plain byte logic.
  for (std::size_t c = 1; c + 1 < cols; ++c) {
    const auto next = static_cast<uint8_t>(up[c] | down[c] | here[c - 1] | here[c + 1]);
    const auto free = static_cast<uint8_t>(in_mask[c] & (block[c] ^ 1u) & open[c] & (here[c] ^ 1u));
    out[c] = static_cast<uint8_t>(out[c] | (next & free));
  }
  grow(cols - 1, here[cols - 2]);
}

// out[c] = in[c / 2] for the full columns c in [first, end) of a row (`in`: its half row from half column 0).
// SSE2 (the x86-64 baseline): 16 half cells become 32 full cells by interleaving the bytes with themselves.
void expand_pairs(const uint8_t* __restrict in, std::size_t first, std::size_t end, uint8_t* __restrict out) noexcept {
  std::size_t c = first;
  if (c < end && c % 2 == 1) {
    out[c] = in[c / 2];
    ++c;
  }
  for (; c + 32 <= end; c += 32) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + c / 2));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + c), _mm_unpacklo_epi8(v, v));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + c + 16), _mm_unpackhi_epi8(v, v));
  }
  for (; c < end; ++c) out[c] = in[c / 2];
}

// E16's open flags of the full columns [first, end) of a row into out[0, end - first): 1 unless the half cell is a
// closing line (closed, not an obstacle); `closed` and `obstacle` are the half row from half column 0. The same
// 16 -> 32 interleave.
void open_flags(const uint8_t* __restrict closed, const uint8_t* __restrict obstacle, std::size_t first,
                std::size_t end, uint8_t* __restrict out) noexcept {
  const auto open = [&](std::size_t h) noexcept {
    return static_cast<uint8_t>(1u ^ ((closed[h] != 0) & (obstacle[h] == 0)));
  };
  std::size_t c = first;
  if (c < end && c % 2 == 1) {
    out[c - first] = open(c / 2);
    ++c;
  }
  const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi8(1);
  for (; c + 32 <= end; c += 32) {
    const __m128i closed_zero = _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(closed + c / 2)), zero);
    const __m128i obstacle_zero =
        _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(obstacle + c / 2)), zero);
    const __m128i line = _mm_andnot_si128(closed_zero, obstacle_zero);  // closed != 0 and obstacle == 0
    const __m128i v = _mm_andnot_si128(line, one);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + (c - first)), _mm_unpacklo_epi8(v, v));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + (c - first) + 16), _mm_unpackhi_epi8(v, v));
  }
  for (; c < end; ++c) out[c - first] = open(c / 2);
}

}  // namespace

CellBox box_union(const CellBox& a, const CellBox& b) noexcept {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return CellBox{std::min(a.row0, b.row0), std::max(a.row1, b.row1), std::min(a.col0, b.col0),
                 std::max(a.col1, b.col1)};
}

CellBox half_box(const CellBox& full, const GridShape& half_grid) noexcept {
  if (full.empty()) return CellBox{};
  return CellBox{full.row0 / 2, std::min((full.row1 + 1) / 2, half_grid.rows), full.col0 / 2,
                 std::min((full.col1 + 1) / 2, half_grid.cols)};
}

CellBox full_box(const CellBox& half, const GridShape& full_grid) noexcept {
  if (half.empty()) return CellBox{};
  return CellBox{2 * half.row0, std::min(2 * half.row1, full_grid.rows), 2 * half.col0,
                 std::min(2 * half.col1, full_grid.cols)};
}

int line_mask_margin(const GridShape& grid, const PolarLut& lut) noexcept {
  if (lut.bins <= 0 || grid.rows <= 0 || grid.cols <= 0) return 0;
  const double half_diagonal = grid.cell_m * 0.5 * std::numbers::sqrt2;
  const double x = std::max(std::fabs(grid.centre_x(0)), std::fabs(grid.centre_x(grid.rows - 1)));
  const double y = std::max(std::fabs(grid.centre_y(0)), std::fabs(grid.centre_y(grid.cols - 1)));
  const double farthest = std::hypot(x, y);
  const double bin_rad = 2.0 * std::numbers::pi / lut.bins;
  const double reach_m = 2.0 * half_diagonal + farthest * (2.0 * bin_rad + 2.0 * kAtanErrorRad);
  return static_cast<int>(std::ceil(reach_m / grid.cell_m)) + 1;
}

std::size_t line_mask_table_size(int bins) noexcept {
  if (bins <= 0) return 0;
  const auto levels = static_cast<std::size_t>(std::bit_width(static_cast<unsigned>(bins)));
  return levels * 2 * static_cast<std::size_t>(bins);
}

void line_mask_box(std::span<const uint8_t> ground, const PolarLut& lut, const GridShape& grid, const CellBox& box,
                   std::span<float> table, std::span<uint8_t> mask) noexcept {
  if (box.empty()) return;
  const int bins = lut.bins;
  if (bins <= 0 || table.size() < line_mask_table_size(bins)) return;
  const auto span2 = 2 * static_cast<std::size_t>(bins);
  // Level 0: the farthest ground cell of each bin (-1 = none), twice in a row so that a window across bin 0 is one
  // range; level j: the maximum of 2^j bins from each.
  float* level0 = table.data();
  std::fill_n(level0, bins, -1.0f);
  for (int r = box.row0; r < box.row1; ++r) {
    for (int c = box.col0; c < box.col1; ++c) {
      const std::size_t i = at(r, c, grid.cols);
      if (ground[i]) level0[lut.bin[i]] = std::max(level0[lut.bin[i]], lut.distance_m[i]);
    }
  }
  std::copy_n(level0, bins, level0 + bins);
  for (std::size_t j = 1, width = 2; width <= static_cast<std::size_t>(bins); ++j, width *= 2) {
    const float* __restrict prev = table.data() + (j - 1) * span2;
    float* __restrict cur = table.data() + j * span2;
    const std::size_t step = width / 2;
    for (std::size_t i = 0; i + width <= span2; ++i) cur[i] = std::max(prev[i], prev[i + step]);
  }
  // Raw pointers: the byte stores into `mask` could alias the LUT's vectors, whose pointers would be reloaded.
  const uint16_t* __restrict bin = lut.bin.data();
  const uint16_t* __restrict half_span = lut.half_span.data();
  const float* __restrict distance = lut.distance_m.data();
  const float* __restrict levels = table.data();
  uint8_t* __restrict out = mask.data();
  for (int r = box.row0; r < box.row1; ++r) {
    const std::size_t end = at(r, box.col1, grid.cols);
    for (std::size_t i = at(r, box.col0, grid.cols); i < end; ++i) {
      const int b = bin[i], s = half_span[i];
      // line_mask's bins b - s .. b + s modulo bins: every bin when the span is as wide as the circle.
      int first = b - s, count = 2 * s + 1;
      if (count >= bins) {
        first = 0;
        count = bins;
      } else if (first < 0) {
        first += bins;
      }
      const int level = std::bit_width(static_cast<unsigned>(count)) - 1;
      const float* lv = levels + static_cast<std::size_t>(level) * span2;
      const float reach = std::max(lv[first], lv[first + count - (1 << level)]);
      out[i] = reach >= distance[i] ? 1 : 0;
    }
  }
}

void close_mask_box(std::span<uint8_t> mask, const GridShape& grid, const CellBox& box,
                    std::span<uint8_t> scratch) noexcept {
  if (box.empty() || scratch.size() < close_mask_box_scratch(grid)) return;
  // The rows beside the box: zeros (inside the grid) and ones (beyond it, for the erosion) past the grid's cells.
  const auto n = static_cast<std::size_t>(box.col1 - box.col0);
  uint8_t* zeros = scratch.data() + grid.cells();
  uint8_t* ones = zeros + grid.cols;
  std::memset(zeros, 0, n);
  std::memset(ones, 1, n);
  const std::span<const uint8_t> zero_row(zeros, n), one_row(ones, n);
  const auto tmp = scratch.first(grid.cells());
  morph3_box(mask, grid, box, true, tmp, mask, zero_row, zero_row);
  morph3_box(mask, grid, box, false, tmp, mask, zero_row, one_row);
}

void reach_inputs_box(std::span<const uint8_t> cell_state, std::span<const uint8_t> obstacle_cell,
                      std::span<const uint8_t> step_cell, const GridShape& grid, const CellBox& box,
                      std::span<uint8_t> ground, std::span<uint8_t> blocked) noexcept {
  if (box.empty()) return;
  const auto width = static_cast<std::size_t>(box.col1 - box.col0);
  for (int r = box.row0; r < box.row1; ++r) {
    const std::size_t row = at(r, box.col0, grid.cols);
    // __restrict per row: byte stores may alias anything, and the loop would not vectorise without it.
    const uint8_t* __restrict state = cell_state.data() + row;
    const uint8_t* __restrict obstacle = obstacle_cell.data() + row;
    const uint8_t* __restrict step = step_cell.data() + row;
    uint8_t* __restrict g = ground.data() + row;
    uint8_t* __restrict b = blocked.data() + row;
    for (std::size_t c = 0; c < width; ++c) {
      g[c] = state[c] == static_cast<uint8_t>(CellState::kGround) ? 1 : 0;
      b[c] = (obstacle[c] | step[c]) != 0 ? 1 : 0;
    }
  }
}

void downsample_any_box(std::span<const uint8_t> full, const GridShape& full_grid, std::span<uint8_t> half,
                        const GridShape& half_grid, const CellBox& half_box) noexcept {
  if (half_box.empty()) return;
  const auto fcols = static_cast<std::size_t>(full_grid.cols), hcols = static_cast<std::size_t>(half_grid.cols);
  const auto h0 = static_cast<std::size_t>(half_box.col0), h1 = static_cast<std::size_t>(half_box.col1);
  for (int hr = half_box.row0; hr < half_box.row1; ++hr) {
    const int r0 = 2 * hr, r1 = std::min(r0 + 1, full_grid.rows - 1);
    const uint8_t* __restrict a = full.data() + static_cast<std::size_t>(r0) * fcols;
    const uint8_t* __restrict b = full.data() + static_cast<std::size_t>(r1) * fcols;
    uint8_t* __restrict out = half.data() + static_cast<std::size_t>(hr) * hcols;
    // The last half column of an odd-width grid has one full column.
    const std::size_t pairs_end = std::min(h1, fcols / 2);
    for (std::size_t c = h0; c < pairs_end; ++c) {
      out[c] = static_cast<uint8_t>((a[2 * c] | a[2 * c + 1] | b[2 * c] | b[2 * c + 1]) != 0);
    }
    if (h1 > fcols / 2 && fcols % 2 != 0) out[fcols / 2] = static_cast<uint8_t>((a[fcols - 1] | b[fcols - 1]) != 0);
  }
}

int close_obstacles_box(std::span<const uint8_t> obstacle, const GridShape& grid, const CellBox& box,
                        std::span<const std::pair<int, int>> offsets, std::span<uint8_t> visited,
                        std::span<int32_t> queue, std::span<uint8_t> closed) noexcept {
  if (box.empty()) return 0;
  // `visited` holds "obstacle, not yet visited" (1 / 0): a cell joins when it is 1, and joining clears it, so the
  // neighbours of a cell are found by scanning its disc's rows eight bytes at a time.
  const auto width = static_cast<std::size_t>(box.col1 - box.col0);
  for (int r = box.row0; r < box.row1; ++r) {
    const std::size_t row = at(r, box.col0, grid.cols);
    std::memcpy(closed.data() + row, obstacle.data() + row, width);
    const uint8_t* __restrict in = obstacle.data() + row;
    uint8_t* __restrict pending = visited.data() + row;
    for (std::size_t c = 0; c < width; ++c) pending[c] = in[c] != 0 ? 1 : 0;
  }
  const DiscRows disc = disc_rows(offsets);
  int clusters = 0;
  for (int sr = box.row0; sr < box.row1; ++sr) {
    const std::size_t row = at(sr, 0, grid.cols);
    for (int sc = next_set(visited, row, box.col0, box.col1); sc < box.col1;
         sc = next_set(visited, row, sc + 1, box.col1)) {
      const std::size_t seed = row + static_cast<std::size_t>(sc);
      ++clusters;
      std::size_t head = 0, tail = 0;
      queue[tail++] = static_cast<int32_t>(seed);
      visited[seed] = 0;
      const auto join = [&](int pr, int pc, int qr, int qc) noexcept {
        const std::size_t q = at(qr, qc, grid.cols);
        visited[q] = 0;
        queue[tail++] = static_cast<int32_t>(q);
        // p is q's parent: close the gap between them.
        if (std::abs(qr - pr) > 1 || std::abs(qc - pc) > 1) draw_line(pr, pc, qr, qc, grid.cols, closed);
      };
      while (head < tail) {
        const int32_t p = queue[head++];
        const int pr = p / grid.cols, pc = p % grid.cols;
        if (disc.rows < 0) {  // offsets that are not rows of a disc: one by one, as close_obstacles does
          for (const auto& [dr, dc] : offsets) {
            const int qr = pr + dr, qc = pc + dc;
            if (qr < box.row0 || qr >= box.row1 || qc < box.col0 || qc >= box.col1) continue;
            if (visited[at(qr, qc, grid.cols)]) join(pr, pc, qr, qc);
          }
          continue;
        }
        for (int k = 0; k < disc.rows; ++k) {
          const int qr = pr + disc.dr[k];
          if (qr < box.row0 || qr >= box.row1) continue;
          const int end = std::min(pc + disc.dc_last[k] + 1, box.col1);
          const std::size_t qrow = at(qr, 0, grid.cols);
          for (int qc = next_set(visited, qrow, std::max(pc + disc.dc_first[k], box.col0), end); qc < end;
               qc = next_set(visited, qrow, qc + 1, end)) {
            join(pr, pc, qr, qc);
          }
        }
      }
    }
  }
  return clusters;
}

int forward_flood_fill_box(std::span<const uint8_t> mask, std::span<const uint8_t> closed, const GridShape& grid,
                           const CellBox& box, std::span<int32_t> queue, std::span<uint8_t> reachable) noexcept {
  if (box.empty()) return 0;
  const auto width = static_cast<std::size_t>(box.col1 - box.col0);
  for (int r = box.row0; r < box.row1; ++r) std::memset(reachable.data() + at(r, box.col0, grid.cols), 0, width);
  const int vr = grid.vehicle_row, vc = grid.vehicle_col, cols = grid.cols;
  const int row0 = box.row0, row1 = box.row1, col0 = box.col0, col1 = box.col1;
  if (vr < row0 || vr >= row1 || vc < col0 || vc >= col1) return 0;
  // The queue holds (row << 16) | column where that fits (every configured grid: at most 10000 cells a side), so
  // that a step needs no division; else the cell index.
  const bool packed = grid.rows < (1 << 15) && cols < (1 << 16);
  const auto entry = [packed, cols](int r, int c) noexcept { return packed ? (r << 16) | c : r * cols + c; };
  const auto d2 = [vr, vc](int r, int c) noexcept {
    const int dr = r - vr, dc = c - vc;
    return dr * dr + dc * dc;
  };
  const uint8_t* __restrict in_mask = mask.data();
  const uint8_t* __restrict shut = closed.data();
  uint8_t* __restrict out = reachable.data();
  int32_t* __restrict fifo = queue.data();
  std::size_t head = 0, tail = 0;
  out[at(vr, vc, cols)] = 1;
  fifo[tail++] = entry(vr, vc);
  constexpr int kDr[4] = {1, -1, 0, 0};
  constexpr int kDc[4] = {0, 0, 1, -1};
  while (head < tail) {
    const int32_t p = fifo[head++];
    const int pr = packed ? p >> 16 : p / cols, pc = packed ? p & 0xffff : p % cols;
    const int pd = d2(pr, pc);
    // Away from the box's border every neighbour is inside it.
    const bool interior = pr > row0 && pr + 1 < row1 && pc > col0 && pc + 1 < col1;
    for (int k = 0; k < 4; ++k) {
      const int qr = pr + kDr[k], qc = pc + kDc[k];
      if (!interior && (qr < row0 || qr >= row1 || qc < col0 || qc >= col1)) continue;
      const std::size_t q = at(qr, qc, cols);
      if (out[q] || !in_mask[q] || shut[q] || d2(qr, qc) < pd) continue;
      out[q] = 1;
      fifo[tail++] = entry(qr, qc);
    }
  }
  return static_cast<int>(tail);
}

void upsample_box(std::span<const uint8_t> half, const GridShape& half_grid, const CellBox& half_box,
                  std::span<uint8_t> full, const GridShape& full_grid) noexcept {
  const auto fcols = static_cast<std::size_t>(full_grid.cols), hcols = static_cast<std::size_t>(half_grid.cols);
  const CellBox fb = full_box(half_box, full_grid);
  for (int r = 0; r < full_grid.rows; ++r) {
    uint8_t* __restrict out = full.data() + static_cast<std::size_t>(r) * fcols;
    if (r < fb.row0 || r >= fb.row1) {
      std::memset(out, 0, fcols);
      continue;
    }
    if (r > fb.row0 && r % 2 == 1) {  // the same half row as the row above, written whole
      std::memcpy(out, out - fcols, fcols);
      continue;
    }
    const auto c0 = static_cast<std::size_t>(fb.col0), c1 = static_cast<std::size_t>(fb.col1);
    std::memset(out, 0, c0);
    expand_pairs(half.data() + static_cast<std::size_t>(r / 2) * hcols, c0, c1, out);
    std::memset(out + c1, 0, fcols - c1);
  }
}

void grow_reachable_edges_box(std::span<uint8_t> reachable, std::span<const uint8_t> mask,
                              std::span<const uint8_t> blocked, std::span<const uint8_t> closed_half,
                              std::span<const uint8_t> obstacle_half, const GridShape& full_grid,
                              const GridShape& half_grid, const CellBox& box, int passes,
                              std::span<uint8_t> scratch) noexcept {
  if (box.empty()) return;
  const auto ucols = static_cast<std::size_t>(full_grid.cols), hcols = static_cast<std::size_t>(half_grid.cols);
  const auto width = static_cast<std::size_t>(box.col1 - box.col0);
  const auto c0 = static_cast<std::size_t>(box.col0);
  // The box's rows side by side (width apart), then a row of zeros (the rows beside the box: nothing reachable
  // there) and the row of open flags.
  uint8_t* before = scratch.data();
  uint8_t* zero_row = before + static_cast<std::size_t>(box.row1 - box.row0) * width;
  uint8_t* open_row = zero_row + width;  // 1 where the full cell's half cell is not a closing line
  std::fill_n(zero_row, width, uint8_t{0});
  // Raw pointers and 0/1 bytes: the inner loop is branch-free and vectorises (16 cells per SSE2 step).
  for (int pass = 0; pass < passes; ++pass) {
    for (int r = box.row0; r < box.row1; ++r) {
      std::copy_n(reachable.data() + static_cast<std::size_t>(r) * ucols + c0, width,
                  before + static_cast<std::size_t>(r - box.row0) * width);
    }
    for (int r = box.row0; r < box.row1; ++r) {
      const std::size_t row = static_cast<std::size_t>(r) * ucols + c0;
      const std::size_t here = static_cast<std::size_t>(r - box.row0) * width;
      if (r % 2 == 0 || r == box.row0) {
        const std::size_t half_row = static_cast<std::size_t>(r / 2) * hcols;
        open_flags(closed_half.data() + half_row, obstacle_half.data() + half_row, c0, c0 + width, open_row);
      }
      grow_row(before + here, r > box.row0 ? before + here - width : zero_row,
               r + 1 < box.row1 ? before + here + width : zero_row, mask.data() + row, blocked.data() + row, open_row,
               reachable.data() + row, width);
    }
  }
}

}  // namespace drivable::pipeline

#include "pipeline/stages/reachable_area.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "pipeline/stages/reachable_box.h"

namespace drivable::pipeline {
namespace {

std::size_t at(int r, int c, int cols) noexcept {
  return static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
}

// Separable binary 3 x 3 max (dilate = true) or min over `in` into `out`, through `tmp`.
void morph3(std::span<const uint8_t> in, int rows, int cols, bool dilate, std::span<uint8_t> tmp,
            std::span<uint8_t> out) noexcept {
  // Outside the grid counts as unset for dilation and as set for erosion, so the border does not erode.
  const uint8_t outside = dilate ? 0 : 1;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const uint8_t l = c > 0 ? in[at(r, c - 1, cols)] : outside;
      const uint8_t m = in[at(r, c, cols)];
      const uint8_t rr = c + 1 < cols ? in[at(r, c + 1, cols)] : outside;
      tmp[at(r, c, cols)] = dilate ? static_cast<uint8_t>(l | m | rr) : static_cast<uint8_t>(l & m & rr);
    }
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const uint8_t u = r > 0 ? tmp[at(r - 1, c, cols)] : outside;
      const uint8_t m = tmp[at(r, c, cols)];
      const uint8_t d = r + 1 < rows ? tmp[at(r + 1, c, cols)] : outside;
      out[at(r, c, cols)] = dilate ? static_cast<uint8_t>(u | m | d) : static_cast<uint8_t>(u & m & d);
    }
  }
}

}  // namespace

void draw_line(int r0, int c0, int r1, int c1, int cols, std::span<uint8_t> out) noexcept {
  const int dr = std::abs(r1 - r0), dc = std::abs(c1 - c0);
  const int sr = r0 < r1 ? 1 : -1, sc = c0 < c1 ? 1 : -1;
  int err = dc - dr;
  for (;;) {
    out[at(r0, c0, cols)] = 1;
    if (r0 == r1 && c0 == c1) break;
    const int e2 = 2 * err;
    if (e2 > -dr) {
      err -= dr;
      c0 += sc;
    }
    if (e2 < dc) {
      err += dc;
      r0 += sr;
    }
  }
}

void downsample_any(std::span<const uint8_t> full, const GridShape& full_grid, std::span<uint8_t> half,
                    const GridShape& half_grid) noexcept {
  // Row pairs OR-ed first, then column pairs: plain passes over contiguous bytes that the compiler vectorises.
  const auto fcols = static_cast<std::size_t>(full_grid.cols), hcols = static_cast<std::size_t>(half_grid.cols);
  for (int hr = 0; hr < half_grid.rows; ++hr) {
    const int r0 = 2 * hr, r1 = std::min(r0 + 1, full_grid.rows - 1);
    const uint8_t* a = full.data() + static_cast<std::size_t>(r0) * fcols;
    const uint8_t* b = full.data() + static_cast<std::size_t>(r1) * fcols;
    uint8_t* out = half.data() + static_cast<std::size_t>(hr) * hcols;
    const std::size_t pairs = fcols / 2;
    for (std::size_t c = 0; c < pairs; ++c) {
      out[c] = static_cast<uint8_t>((a[2 * c] | a[2 * c + 1] | b[2 * c] | b[2 * c + 1]) != 0);
    }
    if (fcols % 2 != 0) out[pairs] = static_cast<uint8_t>((a[fcols - 1] | b[fcols - 1]) != 0);
  }
}

void upsample(std::span<const uint8_t> half, const GridShape& half_grid, std::span<uint8_t> full,
              const GridShape& full_grid) noexcept {
  const auto fcols = static_cast<std::size_t>(full_grid.cols), hcols = static_cast<std::size_t>(half_grid.cols);
  for (int r = 0; r < full_grid.rows; ++r) {
    uint8_t* out = full.data() + static_cast<std::size_t>(r) * fcols;
    if (r % 2 == 1) {  // the same half row as the row above
      std::copy_n(out - fcols, fcols, out);
      continue;
    }
    const uint8_t* in = half.data() + static_cast<std::size_t>(r / 2) * hcols;
    for (std::size_t c = 0; c < fcols; ++c) out[c] = in[c / 2];
  }
}

void line_mask(std::span<const uint8_t> ground, const PolarLut& lut, std::span<float> boundary,
               std::span<uint8_t> mask) noexcept {
  std::fill(boundary.begin(), boundary.end(), -1.0f);
  const std::size_t n = mask.size();
  for (std::size_t c = 0; c < n; ++c) {
    if (ground[c]) boundary[lut.bin[c]] = std::max(boundary[lut.bin[c]], lut.distance_m[c]);
  }
  // A cell is on a line from the vehicle to a ground cell when some bin it spans reaches beyond it.
  const int bins = lut.bins;
  for (std::size_t c = 0; c < n; ++c) {
    const int b = lut.bin[c], s = lut.half_span[c];
    const float d = lut.distance_m[c];
    uint8_t in = 0;
    for (int k = -s; k <= s && !in; ++k) in = boundary[static_cast<std::size_t>((b + k + bins) % bins)] >= d ? 1 : 0;
    mask[c] = in;
  }
}

void close_mask(std::span<uint8_t> mask, int rows, int cols, std::span<uint8_t> scratch) noexcept {
  // Dilate mask -> mask via scratch rows, then erode the same way. morph3 reads `in` fully in its first pass into
  // tmp before writing `out`, so in and out may be the same buffer.
  morph3(mask, rows, cols, true, scratch, mask);
  morph3(mask, rows, cols, false, scratch, mask);
}

std::size_t fill_disc_offsets(float radius_cells, std::span<std::pair<int, int>> out) noexcept {
  const int reach = static_cast<int>(std::ceil(radius_cells));
  const float r2 = radius_cells * radius_cells;
  std::size_t n = 0;
  for (int dr = -reach; dr <= reach; ++dr) {
    for (int dc = -reach; dc <= reach; ++dc) {
      const auto d2 = static_cast<float>(dr * dr + dc * dc);
      if (d2 > 0.0f && d2 < r2 && n < out.size()) out[n++] = {dr, dc};
    }
  }
  return n;
}

std::vector<std::pair<int, int>> disc_offsets(float radius_cells) {
  const int reach = static_cast<int>(std::ceil(std::max(radius_cells, 0.0f)));
  std::vector<std::pair<int, int>> out(static_cast<std::size_t>((2 * reach + 1) * (2 * reach + 1)));
  out.resize(fill_disc_offsets(radius_cells, out));
  return out;
}

int close_obstacles(std::span<const uint8_t> obstacle, const GridShape& grid,
                    std::span<const std::pair<int, int>> offsets, std::span<uint8_t> visited,
                    std::span<int32_t> queue, std::span<uint8_t> closed) noexcept {
  const std::size_t n = grid.cells();
  std::copy(obstacle.begin(), obstacle.end(), closed.begin());
  std::fill(visited.begin(), visited.end(), uint8_t{0});
  int clusters = 0;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (!obstacle[seed] || visited[seed]) continue;
    ++clusters;
    std::size_t head = 0, tail = 0;
    queue[tail++] = static_cast<int32_t>(seed);
    visited[seed] = 1;
    while (head < tail) {
      const int32_t p = queue[head++];
      const int pr = p / grid.cols, pc = p % grid.cols;
      for (const auto& [dr, dc] : offsets) {
        const int qr = pr + dr, qc = pc + dc;
        if (!grid.contains(qr, qc)) continue;
        const std::size_t q = at(qr, qc, grid.cols);
        if (!obstacle[q] || visited[q]) continue;
        visited[q] = 1;
        queue[tail++] = static_cast<int32_t>(q);
        // p is q's parent: close the gap between them.
        if (std::abs(dr) > 1 || std::abs(dc) > 1) draw_line(pr, pc, qr, qc, grid.cols, closed);
      }
    }
  }
  return clusters;
}

int forward_flood_fill(std::span<const uint8_t> mask, std::span<const uint8_t> closed, const GridShape& grid,
                       std::span<int32_t> queue, std::span<uint8_t> reachable) noexcept {
  std::fill(reachable.begin(), reachable.end(), uint8_t{0});
  if (!grid.contains(grid.vehicle_row, grid.vehicle_col)) return 0;
  const auto d2 = [&grid](int r, int c) noexcept {
    const int dr = r - grid.vehicle_row, dc = c - grid.vehicle_col;
    return dr * dr + dc * dc;
  };
  std::size_t head = 0, tail = 0;
  const int start = grid.index(grid.vehicle_row, grid.vehicle_col);
  reachable[static_cast<std::size_t>(start)] = 1;
  queue[tail++] = start;
  constexpr int kDr[4] = {1, -1, 0, 0};
  constexpr int kDc[4] = {0, 0, 1, -1};
  while (head < tail) {
    const int32_t p = queue[head++];
    const int pr = p / grid.cols, pc = p % grid.cols;
    const int pd = d2(pr, pc);
    for (int k = 0; k < 4; ++k) {
      const int qr = pr + kDr[k], qc = pc + kDc[k];
      if (!grid.contains(qr, qc)) continue;
      const std::size_t q = at(qr, qc, grid.cols);
      if (reachable[q] || !mask[q] || closed[q] || d2(qr, qc) < pd) continue;
      reachable[q] = 1;
      queue[tail++] = static_cast<int32_t>(q);
    }
  }
  return static_cast<int>(tail);
}

void grow_reachable_edges(std::span<uint8_t> reachable, std::span<const uint8_t> mask, std::span<const uint8_t> blocked,
                          std::span<const uint8_t> closed_half, std::span<const uint8_t> obstacle_half,
                          const GridShape& full_grid, const GridShape& half_grid, int passes,
                          std::span<uint8_t> scratch) noexcept {
  grow_reachable_edges_box(reachable, mask, blocked, closed_half, obstacle_half, full_grid, half_grid,
                           CellBox::whole(full_grid), passes, scratch);
}

}  // namespace drivable::pipeline

#include "pipeline/stages/grid_output.h"

#include <algorithm>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "pipeline/stages/ground_model.h"
#include "pipeline/stages/reachable_box.h"

namespace drivable::pipeline {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Heights of cells [begin, end): the ground model's height where G > 0, NaN elsewhere.
void heights(const float* __restrict g, float height_limit_m, std::size_t begin, std::size_t end,
             float* __restrict height) noexcept {
  std::size_t c = begin;
#if defined(__SSE2__)
  // By hand: the compiler does not if-convert the float comparison. Same operations as height_from_g.
  const __m128 scale = _mm_set1_ps(height_limit_m), offset = _mm_set1_ps(0.5f * height_limit_m);
  const __m128 grey = _mm_set1_ps(255.0f), zero = _mm_setzero_ps(), nan = _mm_set1_ps(kNaN);
  for (; c + 4 <= end; c += 4) {
    const __m128 v = _mm_loadu_ps(g + c);
    const __m128 h = _mm_sub_ps(_mm_div_ps(_mm_mul_ps(v, scale), grey), offset);
    const __m128 known = _mm_cmpgt_ps(v, zero);
    _mm_storeu_ps(height + c, _mm_or_ps(_mm_and_ps(known, h), _mm_andnot_ps(known, nan)));
  }
#endif
  for (; c < end; ++c) height[c] = g[c] > 0.0f ? height_from_g(g[c], height_limit_m) : kNaN;
}

// The class layer and the confidence of cells [begin, end).
void classes_and_confidence(const PerceptionBuffers& b, std::size_t begin, std::size_t end, OutputGrid& grid) noexcept {
  constexpr auto kUnknown = static_cast<uint8_t>(CellClass::kUnknown);
  constexpr auto kObstacle = static_cast<uint8_t>(CellClass::kObstacle);
  constexpr auto kNotDrivable = static_cast<uint8_t>(CellClass::kGroundNotDrivable);
  constexpr auto kDrivable = static_cast<uint8_t>(CellClass::kDrivable);
  constexpr auto kGroundCell = static_cast<uint8_t>(CellState::kGround);
  // One plain pass per output layer, each branch-free over restrict-qualified pointers (the byte layers could alias
  // as far as the compiler knows) so that it vectorises. The class is the first match of: obstacle, step (kerb),
  // drivable, observed ground, unknown.
  const uint8_t* __restrict state = b.cell_state.data();
  const uint16_t* __restrict ground_points = b.cell_ground_points.data();
  const uint8_t* __restrict drivable = b.drivable.data();
  const uint8_t* __restrict obstacle = b.obstacle_cell.data();
  const uint8_t* __restrict step = b.step_cell.data();
  uint8_t* __restrict cls = grid.cls.data();
  // select(m, a, b) = m ? a : b as bit operations (all ones or zero masks), which the vectoriser takes.
  const auto mask = [](bool m) noexcept { return static_cast<uint8_t>(-static_cast<int>(m)); };
  const auto select = [](uint8_t m, uint8_t yes, uint8_t no) noexcept {
    return static_cast<uint8_t>((m & yes) | (static_cast<uint8_t>(~m) & no));
  };
  for (std::size_t c = begin; c < end; ++c) {
    const uint8_t observed = mask((state[c] == kGroundCell) | (ground_points[c] > 0));
    const uint8_t low = select(mask(drivable[c] != 0), kDrivable, select(observed, kNotDrivable, kUnknown));
    cls[c] = select(mask(obstacle[c] != 0), kObstacle, select(mask(step[c] != 0), kNotDrivable, low));
  }
  std::copy(b.drivable_probability.begin() + static_cast<std::ptrdiff_t>(begin),
            b.drivable_probability.begin() + static_cast<std::ptrdiff_t>(end),
            grid.confidence.begin() + static_cast<std::ptrdiff_t>(begin));
}

// The heights of write_output_grid_box.
CellBox heights_box(const PerceptionBuffers& b, float height_limit_m, const CellBox& previous,
                    OutputGrid& grid) noexcept {
  const GridShape shape = b.grid;
  const CellBox box = b.ground_box_known ? b.ground_box : CellBox::whole(shape);
  fill_box_except(std::span<float>(grid.height_m), shape, previous, box, kNaN);
  if (box.empty()) return box;
  for (int r = box.row0; r < box.row1; ++r) {
    const auto begin = static_cast<std::size_t>(shape.index(r, box.col0));
    heights(b.ground_g.data(), height_limit_m, begin, begin + static_cast<std::size_t>(box.col1 - box.col0),
            grid.height_m.data());
  }
  return box;
}

}  // namespace

void write_output_grid(const PerceptionBuffers& b, float height_limit_m, OutputGrid& grid) noexcept {
  classes_and_confidence(b, 0, grid.cells(), grid);
  heights(b.ground_g.data(), height_limit_m, 0, grid.cells(), grid.height_m.data());
}

CellBox write_output_grid_box(const PerceptionBuffers& b, float height_limit_m, const CellBox& previous,
                              OutputGrid& grid) noexcept {
  classes_and_confidence(b, 0, grid.cells(), grid);
  return heights_box(b, height_limit_m, previous, grid);
}

CellBox output_classes_box(const PerceptionBuffers& b) noexcept {
  const CellBox whole = CellBox::whole(b.grid);
  const CellBox cells = box_union(b.cell_box_known ? b.cell_box : whole, b.count_box_known ? b.count_box : whole);
  const CellBox ground = box_union(cells, b.ground_box_known ? b.ground_box : whole);
  return box_union(ground, b.fused_box_known ? b.fused_box : whole);
}

OutputBoxes write_output_grid_boxes(const PerceptionBuffers& b, float height_limit_m, const OutputBoxes& previous,
                                    OutputGrid& grid) noexcept {
  const GridShape shape = b.grid;
  const CellBox box = output_classes_box(b);
  constexpr auto kUnknown = static_cast<uint8_t>(CellClass::kUnknown);
  fill_box_except(std::span<uint8_t>(grid.cls), shape, previous.classes, box, kUnknown);
  fill_box_except(std::span<float>(grid.confidence), shape, previous.classes, box, 0.0f);
  for (int r = box.row0; r < box.row1; ++r) {
    const auto begin = static_cast<std::size_t>(shape.index(r, box.col0));
    classes_and_confidence(b, begin, begin + static_cast<std::size_t>(box.col1 - box.col0), grid);
  }
  return OutputBoxes{box, heights_box(b, height_limit_m, previous.heights, grid)};
}

}  // namespace drivable::pipeline

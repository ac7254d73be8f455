// E20 short vegetation (pipeline/stages/vegetation.h) on hand-built rings.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "pipeline/stages/vegetation.h"

namespace drivable::pipeline {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// Rings of a sensor 1.8 m up: row k is a circle of radius radius[k] m around the vehicle, `columns` returns 0.2
// degrees apart from azimuth -20 degrees on, heights from `height(row, x, y)`. The range is the 3D distance to the sensor.
struct Rings {
  int rows = 0, cols = 0;
  std::vector<float> x, y, z, range;
  template <typename Height>
  Rings(std::vector<float> radius, int columns, Height height) : rows(static_cast<int>(radius.size())), cols(columns) {
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const float a = (-20.0f + 0.2f * static_cast<float>(c)) * kPi / 180.0f;
        const float px = radius[static_cast<std::size_t>(r)] * std::cos(a);
        const float py = radius[static_cast<std::size_t>(r)] * std::sin(a);
        const float pz = height(r, px, py);
        x.push_back(px);
        y.push_back(py);
        z.push_back(pz);
        range.push_back(std::sqrt(px * px + py * py + (1.8f - pz) * (1.8f - pz)));
      }
    }
  }
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, range}; }
};

// Blades: a height that changes every 0.12 m along y, by a fixed hash of the 0.12 m slot, between `low` and `high`
// above the soil (the simulator's grass is a value noise of that wavelength).
float tuft(float y, float low, float high) {
  const auto slot = static_cast<unsigned>(static_cast<int>(std::floor(y / 0.12f)) + 1000);
  const float u = static_cast<float>((slot * 2654435761u) >> 8 & 0xFFFF) / 65535.0f;
  return low + (high - low) * u;
}

struct Marked {
  GridShape grid{100, 100, 0.2f, 50, 50};
  std::vector<int32_t> pixel_cell;
  std::vector<uint16_t> cell_points;
  std::vector<uint8_t> cell;
  std::size_t short_cells = 0;
  VegetationScratch scratch;
  explicit Marked(const Rings& rings, const VegetationParams& params = {})
      : scratch(rings.cols, static_cast<std::size_t>(100 * 100)) {
    const std::size_t pixels = rings.x.size();
    pixel_cell.assign(pixels, -1);
    cell_points.assign(grid.cells(), 0);
    for (std::size_t i = 0; i < pixels; ++i) {
      pixel_cell[i] = grid.cell_of(rings.x[i], rings.y[i]);
      if (pixel_cell[i] >= 0) ++cell_points[static_cast<std::size_t>(pixel_cell[i])];
    }
    cell.assign(grid.cells(), 0);
    short_cells =
        mark_vegetation(rings.view(), pixel_cell, rings.rows, rings.cols, grid, 1.8f, cell_points, params, scratch, cell);
  }
  [[nodiscard]] uint8_t at(float px, float py) const { return cell[static_cast<std::size_t>(grid.cell_of(px, py))]; }
};

// Road (z = 0) for |y| < 2 m, a strip of grass of the given tuft heights for 2 <= y < 5 m, field beyond.
// Four rings 7.8-8.4 m out, azimuth -20 to +60 degrees.
Rings verge(float low, float high) {
  return Rings({7.8f, 8.0f, 8.2f, 8.4f}, 400,
               [=](int, float, float py) { return py >= 2.0f && py < 5.0f ? tuft(py, low, high) : 0.0f; });
}

TEST(Vegetation, ShortGrassBesideTheRoadIsShortVegetationAndTheRoadIsNot) {
  // Tufts 0.08-0.25 m (mean 0.165 <= 0.2): the strip's cells are short vegetation, the road and the field are not.
  const Marked m(verge(0.08f, 0.25f));
  EXPECT_GT(m.short_cells, 5u);
  int grass = 0, grass_short = 0;
  for (float py = 2.3f; py < 4.7f; py += 0.2f) {
    const float px = std::sqrt(64.0f - py * py);
    ++grass;
    grass_short += m.at(px, py) == kShortVegetation ? 1 : 0;
  }
  EXPECT_GE(grass_short, grass * 3 / 4);
  for (const float py : {-2.0f, -1.0f, 0.0f, 1.0f, 1.5f, 5.6f})
    EXPECT_EQ(m.at(std::sqrt(64.0f - py * py), py), 0) << py;
  // The cells set are listed.
  int listed_short = 0;
  for (const int32_t c : m.scratch.cells()) listed_short += m.cell[static_cast<std::size_t>(c)] == kShortVegetation ? 1 : 0;
  EXPECT_EQ(static_cast<std::size_t>(listed_short), m.short_cells);
}

TEST(Vegetation, TallGrassIsTallVegetation) {
  // Tufts 0.2-0.5 m (mean 0.35): vegetation, but taller than the vehicle drives over.
  const Marked m(verge(0.2f, 0.5f));
  EXPECT_EQ(m.short_cells, 0u);
  int tall = 0;
  for (float py = 2.3f; py < 4.7f; py += 0.2f) tall += m.at(std::sqrt(64.0f - py * py), py) == kTallVegetation ? 1 : 0;
  EXPECT_GE(tall, 8);
}

TEST(Vegetation, AKerbAndASmoothRaisedStripAreNotVegetation) {
  // The ring climbs a 0.12 m kerb at y = 2 m onto a flat sidewalk: one jump, not several.
  const Rings kerb({8.0f}, 200, [](int, float, float py) { return py >= 2.0f ? 0.12f : 0.0f; });
  const Marked m(kerb);
  EXPECT_EQ(m.short_cells, 0u);
  for (const uint8_t v : m.cell) EXPECT_EQ(v, 0);
}

TEST(Vegetation, RangeNoiseSeenSteeplyIsNotVegetation) {
  // Heights alternating +-9 mm (second differences of 1.8 cm, over the 1.5 cm floor): vegetation-like at a grazing
  // angle (a ring 8 m out), but range noise where the ring is seen steeply (2 m out, sine of the depression 0.67:
  // threshold 3 x 1 cm x 0.67 = 2 cm), which is not.
  // +-9 mm from one return to the next along the ring (by the return's azimuth, 0.2 degree steps), for y in [0, 0.6).
  const auto alternating = [](float px, float py, float base) {
    const int column = static_cast<int>(std::lround(std::atan2(py, px) * 180.0f / kPi / 0.2f));
    return py >= 0.0f && py < 0.6f ? base + (column % 2 ? 0.009f : -0.009f) : 0.0f;
  };
  const auto noisy_near = [&](int, float px, float py) { return alternating(px, py, 0.0f); };
  const auto noisy = [&](int, float px, float py) { return alternating(px, py, 0.15f); };
  const Marked near(Rings({2.0f}, 200, noisy_near));
  for (const uint8_t v : near.cell) EXPECT_EQ(v, 0);
  // The same pattern far out, on a step 0.15 m up (so that the run has soil at its ends below it): vegetation.
  const Marked far(Rings({8.0f}, 200, noisy));
  int vegetation = 0;
  for (const uint8_t v : far.cell) vegetation += v != 0 ? 1 : 0;
  EXPECT_GT(vegetation, 0);
}

TEST(Vegetation, TheVergeLosesItsStepsAndItsFaceButNotACar) {
  // One short-vegetation cell at (10, 10) with G 0.15 m and top 0.2 m. Its lower neighbour (G 0.0) loses its step,
  // a higher one two cells away (G 0.3) keeps it; an obstacle cell beside it reaching 0.22 m (the strip's face) is
  // cleared, one reaching 1.5 m (a car) is not, nor is anything three cells away.
  const GridShape g{20, 20, 0.2f, 0, 0};
  std::vector<float> ground(g.cells(), 0.1f), top(g.cells(), 0.0f);
  std::vector<uint8_t> vegetation(g.cells(), 0), step(g.cells(), 0), obstacle(g.cells(), 0);
  const auto at = [&](int r, int c) { return static_cast<std::size_t>(g.index(r, c)); };
  vegetation[at(10, 10)] = kShortVegetation;
  ground[at(10, 10)] = 0.15f;
  top[at(10, 10)] = 0.2f;
  ground[at(10, 11)] = 0.0f;
  ground[at(10, 12)] = 0.3f;
  step[at(10, 11)] = step[at(10, 12)] = step[at(10, 13)] = 1;
  obstacle[at(9, 10)] = 1;
  top[at(9, 10)] = 0.22f;
  obstacle[at(11, 10)] = 1;
  top[at(11, 10)] = 1.5f;
  obstacle[at(10, 7)] = 1;
  top[at(10, 7)] = 0.1f;
  const std::vector<int32_t> cells{g.index(10, 10)};
  EXPECT_EQ(drop_vegetation_edges(ground, top, vegetation, cells, g, 0.05f, step, obstacle), 2);
  EXPECT_EQ(step[at(10, 11)], 0);
  EXPECT_EQ(step[at(10, 12)], 1);
  EXPECT_EQ(step[at(10, 13)], 1);
  EXPECT_EQ(obstacle[at(9, 10)], 0);
  EXPECT_EQ(obstacle[at(11, 10)], 1);
  EXPECT_EQ(obstacle[at(10, 7)], 1);
  // Tall vegetation clears nothing.
  step[at(10, 11)] = 1;
  obstacle[at(9, 10)] = 1;
  vegetation[at(10, 10)] = kTallVegetation;
  EXPECT_EQ(drop_vegetation_edges(ground, top, vegetation, cells, g, 0.05f, step, obstacle), 0);
}

}  // namespace
}  // namespace drivable::pipeline

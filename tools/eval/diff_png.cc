#include "tools/eval/diff_png.h"

#include <png.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <vector>

namespace drivable::tools {
namespace {

struct Rgb {
  uint8_t r, g, b;
};

Rgb diff_colour(pipeline::CellClass truth, pipeline::CellClass predicted) {
  using C = pipeline::CellClass;
  const bool t_drive = truth == C::kDrivable, p_drive = predicted == C::kDrivable;
  if (t_drive && p_drive) return {60, 180, 75};
  if (p_drive) return truth == C::kUnknown ? Rgb{110, 20, 20} : Rgb{230, 30, 30};
  if (t_drive) return {40, 90, 230};
  if (truth == C::kObstacle) return predicted == C::kObstacle ? Rgb{255, 255, 255} : Rgb{240, 220, 0};
  if (predicted == C::kObstacle) return truth == C::kUnknown ? Rgb{90, 0, 90} : Rgb{230, 0, 230};
  if (truth == C::kGroundNotDrivable) return {130, 130, 130};
  return {0, 0, 0};
}

std::string write_rgb_png(const std::vector<uint8_t>& rgb, int w, int h, const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return path + ": cannot open for writing";
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    return path + ": PNG encoding failed";
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < h; ++y) png_write_row(png, &rgb[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) * 3u]);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return std::fclose(f) == 0 ? std::string{} : path + ": write failed";
}

// Paints the grid cell by cell (forward up, left to the left), cropped to the cells where `shown` holds plus a
// margin, the vehicle cell orange.
std::string write_cells(const sim::TruthGrid& g, const std::function<bool(std::size_t)>& shown,
                        const std::function<Rgb(std::size_t)>& colour, const std::string& path, int scale) {
  int r0 = g.rows, r1 = -1, c0 = g.cols, c1 = -1;
  const auto index = [&g](int r, int c) {
    return static_cast<std::size_t>(r) * static_cast<std::size_t>(g.cols) + static_cast<std::size_t>(c);
  };
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      if (!shown(index(r, c))) continue;
      r0 = std::min(r0, r), r1 = std::max(r1, r), c0 = std::min(c0, c), c1 = std::max(c1, c);
    }
  if (r1 < 0) r0 = 0, r1 = g.rows - 1, c0 = 0, c1 = g.cols - 1;
  constexpr int kMargin = 5;
  r0 = std::max(0, r0 - kMargin), r1 = std::min(g.rows - 1, r1 + kMargin);
  c0 = std::max(0, c0 - kMargin), c1 = std::min(g.cols - 1, c1 + kMargin);
  const int w = (c1 - c0 + 1) * scale, h = (r1 - r0 + 1) * scale;
  std::vector<uint8_t> rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3u);
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) {
      const Rgb col = (r == g.vehicle_row && c == g.vehicle_col) ? Rgb{255, 140, 0} : colour(index(r, c));
      const int y0 = (r1 - r) * scale, x0 = (c1 - c) * scale;
      for (int dy = 0; dy < scale; ++dy)
        for (int dx = 0; dx < scale; ++dx) {
          uint8_t* p = &rgb[(static_cast<std::size_t>(y0 + dy) * static_cast<std::size_t>(w) +
                             static_cast<std::size_t>(x0 + dx)) * 3u];
          p[0] = col.r, p[1] = col.g, p[2] = col.b;
        }
    }
  return write_rgb_png(rgb, w, h, path);
}

}  // namespace

std::string write_diff_png(const sim::TruthGrid& truth, const pipeline::OutputGrid& predicted, const std::string& path,
                           int scale) {
  if (truth.cls.size() != predicted.cls.size()) return path + ": truth and predicted grids differ in size";
  return write_cells(
      truth, [&](std::size_t i) { return truth.cls[i] != 0 || predicted.cls[i] != 0; },
      [&](std::size_t i) {
        return diff_colour(static_cast<pipeline::CellClass>(truth.cls[i]),
                           static_cast<pipeline::CellClass>(predicted.cls[i]));
      },
      path, scale);
}

std::string write_layers_png(const sim::TruthGrid& truth, const pipeline::PerceptionBuffers& b, const std::string& path,
                             int scale) {
  if (truth.cls.size() != b.road_area.size()) return path + ": truth grid and perception layers differ in size";
  return write_cells(
      truth, [&](std::size_t i) { return truth.cls[i] != 0 || b.cell_points[i] != 0; },
      [&](std::size_t i) {
        if (b.obstacle_cell[i]) return Rgb{255, 255, 255};
        if (b.step_cell[i]) return Rgb{240, 220, 0};
        const Rgb layers{static_cast<uint8_t>(b.road_area[i] ? 220 : 0), static_cast<uint8_t>(b.reachable[i] ? 200 : 0),
                         static_cast<uint8_t>(b.previous_moved[i] ? 230 : 0)};
        if (layers.r == 0 && layers.g == 0 && layers.b == 0 && b.cell_points[i] != 0) return Rgb{70, 70, 70};
        return layers;
      },
      path, scale);
}

}  // namespace drivable::tools

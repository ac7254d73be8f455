#include "tools/listen/grid_png.h"

#include <png.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <vector>

namespace drivable::tools {
namespace {

struct Rgb {
  uint8_t r, g, b;
};

// Indexed by CellClass (pipeline/stages/stage.h).
constexpr std::array<Rgb, 4> kClassColour = {{{150, 150, 150}, {60, 180, 75}, {220, 40, 40}, {200, 160, 60}}};
constexpr std::array<const char*, 4> kClassName = {"UNKNOWN", "DRIVABLE", "OBSTACLE", "GROUND NOT DRIVABLE"};
constexpr Rgb kVehicle{40, 90, 230};
constexpr Rgb kBackground{255, 255, 255};
constexpr Rgb kText{0, 0, 0};

// A 5x7 bitmap font for the legend's capitals (only the letters it uses), rows top to bottom, '#' = ink.
struct Glyph {
  char c;
  const char* rows[7];
};
constexpr Glyph kFont[] = {
    {'A', {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'B', {"####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."}},
    {'C', {".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."}},
    {'D', {"####.", "#...#", "#...#", "#...#", "#...#", "#...#", "####."}},
    {'E', {"#####", "#....", "#....", "####.", "#....", "#....", "#####"}},
    {'G', {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"}},
    {'H', {"#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'I', {".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'K', {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"}},
    {'L', {"#....", "#....", "#....", "#....", "#....", "#....", "#####"}},
    {'N', {"#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#", "#...#"}},
    {'O', {".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'R', {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"}},
    {'S', {".####", "#....", "#....", ".###.", "....#", "....#", "####."}},
    {'T', {"#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
    {'U', {"#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'V', {"#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {'W', {"#...#", "#...#", "#...#", "#.#.#", "#.#.#", "##.##", "#...#"}},
};

class Canvas {
 public:
  Canvas(int w, int h) : w_(w), h_(h), px_(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), kBackground) {}
  void set(int x, int y, Rgb c) {
    if (x >= 0 && y >= 0 && x < w_ && y < h_) px_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) + static_cast<std::size_t>(x)] = c;
  }
  void fill(int x, int y, int w, int h, Rgb c) {
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) set(x + i, y + j, c);
  }
  void text(int x, int y, const char* s, int size) {
    for (; *s != '\0'; ++s, x += 6 * size) {
      for (const auto& g : kFont) {
        if (g.c != *s) continue;
        for (int r = 0; r < 7; ++r)
          for (int c = 0; c < 5; ++c)
            if (g.rows[r][c] == '#') fill(x + c * size, y + r * size, size, size, kText);
      }
    }
  }
  [[nodiscard]] int width() const { return w_; }
  [[nodiscard]] int height() const { return h_; }
  [[nodiscard]] const Rgb* row(int y) const { return &px_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w_)]; }

 private:
  int w_, h_;
  std::vector<Rgb> px_;
};

}  // namespace

std::string write_grid_png(const pipeline::output::GridFrame& frame, const std::string& path, int scale) {
  const auto& h = frame.header;
  const int rows = h.rows, cols = h.cols;
  if (rows == 0 || cols == 0 || frame.cls.size() != h.cells()) return "empty frame";
  scale = std::max(1, scale);
  const int font = std::max(1, std::min(3, cols * scale / 200));
  const int legend_h = 4 * font + 5 * (7 * font + 4 * font);
  Canvas canvas(std::max(cols * scale, 170 * font), rows * scale + legend_h);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const uint8_t v = frame.cls[static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c)];
      // Seen from above: forward (growing row) is up, left (growing column) is to the left.
      canvas.fill((cols - 1 - c) * scale, (rows - 1 - r) * scale, scale, scale, kClassColour[v & 3u]);
    }
  }
  if (h.vehicle_row >= 0 && h.vehicle_row < rows && h.vehicle_col >= 0 && h.vehicle_col < cols) {
    const int m = std::max(3, 2 * scale);
    canvas.fill((cols - 1 - h.vehicle_col) * scale - m / 2, (rows - 1 - h.vehicle_row) * scale - m / 2, m + scale,
                m + scale, kVehicle);
  }
  int y = rows * scale + 4 * font;
  const int line = 7 * font + 4 * font;
  for (std::size_t k = 0; k < kClassColour.size(); ++k, y += line) {
    canvas.fill(4 * font, y, 7 * font, 7 * font, kClassColour[k]);
    canvas.text(14 * font, y, kClassName[k], font);
  }
  canvas.fill(4 * font, y, 7 * font, 7 * font, kVehicle);
  canvas.text(14 * font, y, "VEHICLE", font);

  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return "cannot write " + path + ": " + std::strerror(errno);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    return "libpng initialisation failed";
  }
  if (setjmp(png_jmpbuf(png))) {  // libpng reports errors by longjmp
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    return "libpng error while writing " + path;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, static_cast<png_uint_32>(canvas.width()), static_cast<png_uint_32>(canvas.height()), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  static_assert(sizeof(Rgb) == 3, "rows are written as packed RGB");
  for (int r = 0; r < canvas.height(); ++r) {
    png_write_row(png, reinterpret_cast<png_const_bytep>(canvas.row(r)));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return std::fclose(f) == 0 ? std::string() : "cannot close " + path;
}

}  // namespace drivable::tools

// SemanticKITTI-format input for drivable-eval: .bin scans (float32 x, y, z, reflectance per point, sensor frame
// x forward, y left, z up), .label files (uint32 per point, semantic id in the low 16 bits), KITTI odometry pose
// files (a 3x4 row-major matrix per line), their writers (drivable-sim --kitti-out), and the projection of unordered points into the range-image geometry
// of a model (rows = beams by ascending elevation, columns = clockwise azimuth bins, as the scan assembler does).
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/common/scan.h"
#include "drivers/common/scan_assembler.h"
#include "tools/simcore/file_reading.h"

namespace drivable::sim {

struct KittiPoint {
  float x = 0, y = 0, z = 0, reflectance = 0;  // metres; reflectance 0..1
};
static_assert(sizeof(KittiPoint) == 16);

namespace kitti_detail {
template <typename T>
bool read_array(const std::string& path, std::vector<T>& out, std::string& error) {
  std::ifstream in;
  std::streamoff size = 0;
  if (!open_binary(path, in, size, error)) return false;
  if (size < 0 || size % static_cast<std::streamoff>(sizeof(T)) != 0) {
    error = path + ": size is not a multiple of " + std::to_string(sizeof(T)) + " bytes";
    return false;
  }
  out.resize(static_cast<std::size_t>(size) / sizeof(T));
  if (size > 0 && !in.read(reinterpret_cast<char*>(out.data()), size)) {
    error = path + ": read failed";
    return false;
  }
  return true;
}
}  // namespace kitti_detail

inline bool read_kitti_bin(const std::string& path, std::vector<KittiPoint>& out, std::string& error) {
  return kitti_detail::read_array(path, out, error);
}
inline bool read_kitti_label(const std::string& path, std::vector<uint32_t>& out, std::string& error) {
  return kitti_detail::read_array(path, out, error);
}

// One 3x4 matrix per line (12 numbers, row-major). Returns the poses as isometries.
inline bool read_kitti_poses(const std::string& path, std::vector<Eigen::Isometry3d>& out, std::string& error) {
  return read_text_lines(path, error, [&out](const std::string& line) -> std::string {
    if (line.find_first_not_of(" \t\r") == std::string::npos) return {};
    std::istringstream s(line);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 12; ++i) {
      if (!(s >> m(i / 4, i % 4))) return "expected 12 numbers (a 3x4 matrix, row-major)";
    }
    Eigen::Isometry3d iso;
    iso.matrix() = m;
    out.push_back(iso);
    return {};
  });
}

namespace kitti_detail {
template <typename T>
void write_array(const std::string& path, const std::vector<T>& v) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  if (!out) throw std::runtime_error(path + ": write failed");
}
}  // namespace kitti_detail

// Writers of the two per-scan files (setup-style: throw on I/O errors). Little-endian, as the readers.
inline void write_kitti_bin(const std::string& path, const std::vector<KittiPoint>& points) {
  kitti_detail::write_array(path, points);
}
inline void write_kitti_label(const std::string& path, const std::vector<uint32_t>& labels) {
  kitti_detail::write_array(path, labels);
}

// One line of a KITTI odometry pose file: the top 3x4 of the matrix, row-major, 12 significant digits (enough
// for read_kitti_poses to return the matrix to 1e-9 relative).
inline std::string kitti_pose_line(const Eigen::Isometry3d& m) {
  std::string line;
  char num[32];
  for (int i = 0; i < 12; ++i) {
    std::snprintf(num, sizeof num, "%.12e", m.matrix()(i / 4, i % 4));
    line += (i ? " " : "") + std::string(num);
  }
  return line + "\n";
}

struct ProjectionStats {
  uint64_t points = 0;
  uint64_t projected = 0;
  uint64_t collisions = 0;   // a nearer point took the pixel (the farther one is not scored)
  uint64_t outside_fov = 0;  // more than one beam spacing above the top or below the bottom beam
  uint64_t invalid = 0;      // zero range or not finite
};

// Fills layer 0 of `image` (already allocated with the geometry's rows x cols) from unordered points and sets
// `source[pixel]` to the index of the point kept there (-1 = empty). The point keeps its coordinates; the row is
// the beam with the nearest elevation, the column floor(azimuth * cols / 360) with azimuth clockwise from x.
inline ProjectionStats project_points(const std::vector<KittiPoint>& points, const drivers::ImageGeometry& geo,
                                      drivers::RangeImage& image, std::vector<int32_t>& source) {
  ProjectionStats st;
  image.clear();
  const int rows = geo.rows, cols = geo.cols;
  source.assign(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols), -1);
  for (int r = 0; r < rows && static_cast<std::size_t>(r) < image.row_elevation_deg.size(); ++r) {
    image.row_elevation_deg[static_cast<std::size_t>(r)] = geo.row_elevation_deg[static_cast<std::size_t>(r)];
    image.row_laser[static_cast<std::size_t>(r)] = geo.row_to_laser[static_cast<std::size_t>(r)];
  }
  const double bottom = geo.row_elevation_deg[0], top = geo.row_elevation_deg[static_cast<std::size_t>(rows - 1)];
  const double spacing = rows > 1 ? (top - bottom) / (rows - 1) : 1.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    ++st.points;
    const KittiPoint& p = points[i];
    const double h = std::hypot(p.x, p.y), range = std::hypot(h, static_cast<double>(p.z));
    if (!(range > 0.0) || !std::isfinite(range)) {
      ++st.invalid;
      continue;
    }
    const double elev = std::atan2(p.z, h) * 180.0 / std::numbers::pi;
    if (elev < bottom - spacing || elev > top + spacing) {
      ++st.outside_fov;
      continue;
    }
    // Nearest row by elevation (rows ascend).
    const auto* first = geo.row_elevation_deg.data();
    const auto* it = std::lower_bound(first, first + rows, static_cast<float>(elev));
    int row = static_cast<int>(it - first);
    if (row >= rows || (row > 0 && elev - first[row - 1] < first[row] - elev)) row = std::max(0, row - 1);
    double az = std::atan2(-p.y, p.x) * 180.0 / std::numbers::pi;
    if (az < 0) az += 360.0;
    const int col = std::min(static_cast<int>(az * cols / 360.0), cols - 1);
    const int px = image.index(0, row, col);
    const auto upx = static_cast<std::size_t>(px);
    if (image.range_m[upx] > 0.0f) {
      ++st.collisions;
      if (image.range_m[upx] <= range) continue;
    } else {
      ++st.projected;
    }
    image.range_m[upx] = static_cast<float>(range);
    image.x[upx] = p.x;
    image.y[upx] = p.y;
    image.z[upx] = p.z;
    image.azimuth_deg[upx] = static_cast<float>(az);
    image.time_offset_ns[upx] = 0;
    image.intensity[upx] = static_cast<uint8_t>(std::clamp(p.reflectance, 0.0f, 1.0f) * 255.0f + 0.5f);
    image.return_index[upx] = 0;
    source[upx] = static_cast<int32_t>(i);
  }
  return st;
}

}  // namespace drivable::sim

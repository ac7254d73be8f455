#include "pipeline/stages/deskew.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace drivable::pipeline {
namespace {

Eigen::Isometry3d to_matrix(const EgoPose& p) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translate(Eigen::Vector3d(p.x, p.y, p.z));
  m.rotate(Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p.pitch, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(p.roll, Eigen::Vector3d::UnitX()));
  return m;
}

}  // namespace

EgoPose motion_pose_at(const MotionSamples& motion, int64_t time_ns) noexcept {
  if (motion.count <= 0) return EgoPose{};
  const auto& s = motion.pose;
  const auto last = static_cast<std::size_t>(motion.count - 1);
  if (time_ns <= s[0].time_ns) return s[0];
  if (time_ns >= s[last].time_ns) return s[last];
  std::size_t k = 0;
  while (k + 1 < last && s[k + 1].time_ns <= time_ns) ++k;
  const EgoPose& a = s[k];
  const EgoPose& b = s[k + 1];
  const double span = static_cast<double>(b.time_ns - a.time_ns);
  const double u = span > 0.0 ? static_cast<double>(time_ns - a.time_ns) / span : 0.0;
  const auto lerp = [u](double x, double y) { return x + (y - x) * u; };
  const auto lerp_angle = [u](double x, double y) { return x + std::remainder(y - x, 2.0 * std::numbers::pi) * u; };
  return EgoPose{time_ns,
                 lerp(a.x, b.x),
                 lerp(a.y, b.y),
                 lerp(a.z, b.z),
                 lerp_angle(a.roll, b.roll),
                 lerp_angle(a.pitch, b.pitch),
                 lerp_angle(a.yaw, b.yaw),
                 true};
}

int deskew_image(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                 drivers::RangeImage& image) noexcept {
  if (motion.count <= 0 || !reference.valid) return 0;
  const Eigen::Isometry3d to_reference = to_matrix(reference).inverse();
  const int rows = image.rows, cols = image.cols, layers = image.layers;
  int moved = 0;
  for (int c = 0; c < cols; ++c) {
    int first = -1;
    for (int l = 0; l < layers && first < 0; ++l)
      for (int r = 0; r < rows; ++r)
        if (image.has_return(image.index(l, r, c))) {
          first = image.index(l, r, c);
          break;
        }
    if (first < 0) continue;
    const int64_t t = start_time_ns + static_cast<int64_t>(image.time_offset_ns[static_cast<std::size_t>(first)]);
    const Eigen::Isometry3f m = (to_reference * to_matrix(motion_pose_at(motion, t))).cast<float>();
    for (int l = 0; l < layers; ++l)
      for (int r = 0; r < rows; ++r) {
        const auto i = static_cast<std::size_t>(image.index(l, r, c));
        if (!(image.range_m[i] > 0.0f)) continue;
        const Eigen::Vector3f p = m * Eigen::Vector3f(image.x[i], image.y[i], image.z[i]);
        image.x[i] = p.x();
        image.y[i] = p.y();
        image.z[i] = p.z();
      }
    ++moved;
  }
  return moved;
}

void DeskewStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  b.deskewed = false;
  if (frame.scan.frame != drivers::ScanFrame::kVehicle || frame.motion.count <= 0 || !frame.pose.valid) return;
  auto& image = frame.scan.image;
  const std::size_t n = std::min(static_cast<std::size_t>(image.pixels_per_layer()), b.skewed_x.size());
  std::copy_n(image.x.begin(), n, b.skewed_x.begin());
  std::copy_n(image.y.begin(), n, b.skewed_y.begin());
  std::copy_n(image.z.begin(), n, b.skewed_z.begin());
  b.deskewed = deskew_image(frame.motion, frame.pose, frame.scan.start_time_ns, image) > 0;
}

}  // namespace drivable::pipeline

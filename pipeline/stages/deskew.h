// Motion compensation (extension E10, docs/perception.md). A spinning sensor takes a rotation over ~0.1 s while the
// vehicle moves, rolls and pitches; every return arrives in the vehicle frame *of its own firing time*. This moves
// every return into the vehicle frame at one reference time (the frame's EgoPose), so the scan is one rigid
// snapshot. Needs the vehicle poses over the rotation (Frame::motion) and a scan already in the vehicle frame (a
// configured mount); otherwise it leaves the scan alone.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "drivers/common/scan.h"
#include "pipeline/stages/front_simd.h"
#include "pipeline/stages/stage.h"

namespace drivable::pipeline {

// Pose at `time_ns` from the samples: linear in position and in angle between the two samples around it, clamped to
// the first / last sample. Invalid when count == 0.
[[nodiscard]] EgoPose motion_pose_at(const MotionSamples& motion, int64_t time_ns) noexcept;

// Per-column scratch of deskew_image: the rigid motion (row-major 3 x 3 rotation, then translation) and whether the
// column has a return.
struct ColumnMotion {
  std::array<float, 12> m{};
  bool has_return = false;
};

// Moves every return of `image` (all layers; x, y, z in the vehicle frame at its firing time start_time_ns +
// time_offset_ns) into the vehicle frame at reference.time_ns. One transform per column, from the column's first
// return in row order (the rows of a column fire within microseconds). `columns` has image.cols entries. Returns
// the columns moved; 0 when motion or reference is invalid.
int deskew_image(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                 drivers::RangeImage& image, std::span<ColumnMotion> columns) noexcept;

// deskew_image with the per-column motions also laid out by element (`by_element`: 12 * image.cols floats, element
// k of column c at k * cols + c), so the points are moved four columns at a time (SSE2; per point the operations of
// deskew_image in the same order, so the same coordinates bit for bit). Falls back to deskew_image when
// by_element is too small.
int deskew_image(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                 drivers::RangeImage& image, std::span<ColumnMotion> columns, std::span<float> by_element) noexcept;

// Where deskew_image writes layer 0 as it was before the move (PerceptionBuffers::skewed_*): image.rows * image.cols
// floats each.
struct SkewedCopy {
  std::span<float> x, y, z;
};

// The by_element deskew_image that also writes layer 0 before the move into `skewed` in the same pass over the
// points, with the kernel `simd` (front_simd.h; every kernel gives the same coordinates bit for bit). `skewed` is
// written whenever it is large enough, also when nothing moves (returns 0). Falls back to a copy and the by_element
// overload when `skewed` or `by_element` is too small.
int deskew_image(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                 drivers::RangeImage& image, std::span<ColumnMotion> columns, std::span<float> by_element,
                 const SkewedCopy& skewed, FrontSimd simd) noexcept;

// The stage: deskew_image on the frame when the scan is in the vehicle frame and poses are there.
class DeskewStage final : public Stage {
 public:
  explicit DeskewStage(int image_cols);
  [[nodiscard]] std::string_view name() const noexcept override { return "deskew"; }
  void process(Frame& frame) noexcept override;

 private:
  std::vector<ColumnMotion> columns_;
  std::vector<float> by_element_;  // 12 per column, deskew_image's vector path
  FrontSimd simd_ = front_simd_best();
};

}  // namespace drivable::pipeline

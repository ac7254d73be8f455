// The contract between the runtime (pipeline/runtime) and the perception stages (pipeline/stages).
//
// A Frame is one slot of the preallocated pool: the scan from the assembler plus every stage's output buffers.
// A Stage is a named step that reads and writes a Frame; process() runs on the hot path (noexcept, no allocation,
// no locks, no blocking I/O, no logging), everything else is setup. The runtime owns the order and the threads:
// the stage list is data (make_perception_stages returns it), so adding a stage never touches the runtime.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "config/config.h"
#include "drivers/common/scan.h"
#include "pipeline/stages/perception_buffers.h"

namespace drivable::pipeline {

// Classes of the drivable grid as sent on the wire (docs/grid-protocol.md); values are part of the protocol.
enum class CellClass : uint8_t {
  kUnknown = 0,          // not observed
  kDrivable = 1,         // ground, road or open area reachable from the vehicle
  kObstacle = 2,         // positive or negative obstacle
  kGroundNotDrivable = 3 // observed ground the vehicle cannot or should not reach
};

// Vehicle pose in the odometry frame at the scan time: metres and radians, x forward, y left, z up.
struct EgoPose {
  int64_t time_ns = 0;
  double x = 0.0, y = 0.0, z = 0.0;
  double roll = 0.0, pitch = 0.0, yaw = 0.0;
  bool valid = false;  // false: no pose source; stages assume the vehicle is still
};

// Vehicle poses spread evenly over one rotation, for motion compensation (pipeline/stages/deskew.h): pose[0] at
// Scan::start_time_ns, pose[count - 1] at Scan::end_time_ns. count 0: no pose source.
inline constexpr int kMotionSamples = 5;
struct MotionSamples {
  std::array<EgoPose, kMotionSamples> pose{};
  int count = 0;
};

// Fills `motion` with kMotionSamples poses from `pose_at` spread over [start_ns, end_ns]; count 0 when any of them is
// invalid. `pose_at` is any callable int64_t -> EgoPose (a pose provider, poses of a replay).
template <class PoseAt>
void sample_motion(PoseAt&& pose_at, int64_t start_ns, int64_t end_ns, MotionSamples& motion) {
  motion.count = 0;
  for (int k = 0; k < kMotionSamples; ++k) {
    const int64_t t = start_ns + (end_ns - start_ns) * k / (kMotionSamples - 1);
    motion.pose[static_cast<std::size_t>(k)] = pose_at(t);
    if (!motion.pose[static_cast<std::size_t>(k)].valid) return;
  }
  motion.count = kMotionSamples;
}

// The grid that leaves the daemon. Row index runs along x (forward), column along y (left); cell (r, c)
// covers x in [(r - vehicle_row) * cell_m, +cell_m), y in [(c - vehicle_col) * cell_m, +cell_m).
struct OutputGrid {
  int rows = 0, cols = 0;
  float cell_m = 0.0f;
  int vehicle_row = 0, vehicle_col = 0;
  std::vector<uint8_t> cls;        // CellClass per cell, row-major
  std::vector<float> height_m;     // ground height per cell, vehicle frame; NaN where unknown
  std::vector<float> confidence;   // drivable probability 0..1 per cell

  void allocate(const config::GridConfig& g);
  [[nodiscard]] std::size_t cells() const noexcept { return cls.size(); }
};

// Monotonic timestamps (ns) the runtime records for the latency report.
struct FrameTimes {
  int64_t completed_ns = 0;   // last packet of the rotation arrived (Scan::completed_arrival_ns, host clock)
  int64_t dequeued_ns = 0;    // perception took the frame
  int64_t perceived_ns = 0;   // last perception stage done
  int64_t sent_ns = 0;        // last datagram handed to the kernel
};

struct Frame {
  drivers::Scan scan;
  EgoPose pose;
  MotionSamples motion;
  FrameTimes times;
  PerceptionBuffers perception;  // every perception stage's outputs (pipeline/stages/perception_buffers.h)
  OutputGrid grid;

  // Sizes every buffer from the configuration; called once per frame at start-up.
  void allocate(const config::Config& config, int image_rows, int image_cols, int image_layers);
};

class Stage {
 public:
  virtual ~Stage() = default;
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  // Hot path. Reads and writes `frame` only (and the stage's own preallocated state).
  virtual void process(Frame& frame) noexcept = 0;
  // Applies live-changeable thresholds; called by the runtime between two scans, never during process().
  virtual void reconfigure(const config::PerceptionConfig& perception) noexcept { (void)perception; }
};

using StageList = std::vector<std::unique_ptr<Stage>>;

}  // namespace drivable::pipeline

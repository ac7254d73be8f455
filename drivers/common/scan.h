// The unit every driver produces and every pipeline stage reads: one rotation of one sensor as a range image.
//
// Rows are the lasers sorted by ascending elevation (row 0 = lowest beam); columns are azimuth bins of a fixed
// count per model and spin rate; layers are returns (layer 0 = the return the configuration chose for the
// pipeline, layer 1 = the other return in dual mode). Storage is structure-of-arrays, index = (layer*rows+row)*cols+col,
// allocated once by allocate() at start-up and then only overwritten (clear() does not free).
#pragma once

#include <cstdint>
#include <vector>

namespace drivable::drivers {

struct RangeImage {
  int rows = 0;
  int cols = 0;
  int layers = 1;

  std::vector<float> range_m;          // metres along the beam, 0 = no return
  std::vector<float> x, y, z;          // metres, in the frame named by Scan::frame (x forward, y left, z up)
  std::vector<float> azimuth_deg;      // measured azimuth of the return, degrees [0, 360), sensor frame
  std::vector<uint32_t> time_offset_ns;  // from Scan::start_time_ns
  std::vector<uint8_t> intensity;      // vendor reflectivity, 0..255
  std::vector<uint8_t> return_index;   // 0 = strongest/first, 1 = last/second, vendor semantics per Scan::return_mode

  std::vector<float> row_elevation_deg;  // nominal elevation of each row (after calibration)
  std::vector<int> row_laser;            // laser id (position in the block) of each row

  void allocate(int rows_, int cols_, int layers_);
  // Marks every pixel empty (range 0) without freeing memory. Cost: one pass over range_m.
  void clear() noexcept;

  [[nodiscard]] int index(int layer, int row, int col) const noexcept { return (layer * rows + row) * cols + col; }
  [[nodiscard]] int pixels_per_layer() const noexcept { return rows * cols; }
  [[nodiscard]] bool has_return(int i) const noexcept { return range_m[static_cast<std::size_t>(i)] > 0.0f; }
};

enum class ScanFrame : uint8_t { kSensor, kVehicle };

struct Scan {
  uint32_t sensor_id = 0;   // index of the sensor in the configuration
  uint64_t sequence = 0;    // per sensor, rotation index from 0; a step > 1 means rotations were lost or dropped
  int64_t start_time_ns = 0;  // time of the earliest point (policy: sensor or host clock), ns since epoch
  int64_t end_time_ns = 0;    // time of the latest point
  // Host monotonic clock (CLOCK_MONOTONIC, ns) when the packet that completed the rotation arrived;
  // in replay, the capture time of that packet. Start of the end-to-end latency measurement.
  int64_t completed_arrival_ns = 0;

  // Packet counts are firing groups divided by the groups in one packet (see docs/drivers.md), so a packet
  // that straddles the cut counts in the two scans by the share it gave each.
  uint32_t expected_packets = 0;  // packets a full rotation should contain at the measured spin rate
  uint32_t received_packets = 0;
  uint32_t gaps = 0;              // runs of missing firing groups longer than 1.5 nominal steps
  uint32_t points = 0;            // pixels with a return, all layers
  float first_azimuth_deg = 0.0f; // raw azimuth of the firing group nearest after the cut
  float last_azimuth_deg = 0.0f;  // raw azimuth of the firing group nearest before the next cut
  // Began at a cut crossing and ended at the next one (false: the first partial rotation after start-up or a
  // flush, or a rotation flushed at end of input or after a stall). Loss inside it shows in coverage and gaps.
  bool complete = false;
  bool nominal_calibration = false;  // decoded with the built-in table while a calibration was expected
  ScanFrame frame = ScanFrame::kSensor;

  RangeImage image;

  [[nodiscard]] double coverage() const noexcept {
    return expected_packets == 0 ? 0.0 : static_cast<double>(received_packets) / expected_packets;
  }
};

}  // namespace drivable::drivers

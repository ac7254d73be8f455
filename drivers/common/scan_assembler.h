// Cuts the stream of firing groups into rotations and writes returns into the range image of a Scan that the
// pipeline handed over (ScanSink). Family-independent: decoders call begin_group / add / end_packet.
// No allocation after construction; all methods on the packet path are noexcept.
//
// The rules (docs/drivers.md): a group's position is its azimuth relative to the cut; the rotation changes when
// that position passes the cut going forward. Each return is then placed by its OWN azimuth, so lasers whose
// corrected azimuth lies across the cut from their group's land in the rotation the azimuth says. A rotation is
// published at the end of the packet in which the stream has moved `margin` past the cut (margin = the largest
// per-laser azimuth offset plus two group steps), so late returns of the old rotation still reach it.
// Groups that run backwards stay in the rotation their azimuth says (out-of-order packets fill their own
// columns) and never move the cut state.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "drivers/common/scan.h"
#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

// Where finished scans go and where empty ones come from (the pipeline's frame pool).
class ScanSink {
 public:
  virtual ~ScanSink() = default;
  // An empty scan whose image was allocated with the assembler's geometry, or nullptr when none is free
  // (the assembler then drops the rotation whole and counts it).
  virtual Scan* acquire() noexcept = 0;
  // A finished rotation (complete or flushed); ownership returns to the pipeline.
  virtual void publish(Scan& scan) noexcept = 0;
};

// Range-image layout derived from a calibration: rows sorted by ascending elevation (ties by laser id).
struct ImageGeometry {
  int rows = 0;
  int cols = 0;
  int layers = 1;
  std::array<int, kMaxLasers> laser_to_row{};
  std::array<int, kMaxLasers> row_to_laser{};
  std::array<float, kMaxLasers> row_elevation_deg{};
  // Largest |azimuth_offset_deg| of the calibration: how far a return's azimuth can lie from its group's.
  float max_azimuth_offset_deg = 0.0f;
};

// rows = calibration.lasers (clamped to 0..kMaxLasers); columns and layers at least 1.
ImageGeometry make_geometry(const Calibration& calibration, int columns, int layers);

// A return as decoded: the laser's own (corrected) azimuth and its point in the sensor frame.
struct Return {
  float azimuth_deg = 0.0f;  // [0, 360), sensor frame, clockwise as the vendor counts
  float range_m = 0.0f;
  float x = 0.0f, y = 0.0f, z = 0.0f;  // metres, sensor frame as the vendor's ROS driver publishes (x fwd, y left, z up)
  int64_t time_ns = 0;       // absolute point time
  uint16_t laser = 0;        // laser id (position in the group)
  uint8_t intensity = 0;
  uint8_t layer = 0;         // 0 = the return chosen for the pipeline, 1 = the other (dual mode)
  uint8_t return_index = 0;  // stored in RangeImage::return_index: 0 = strongest/first, 1 = last/second
};

// Returns of one firing group as structure of arrays, the form a lane loop computes them in (the Velodyne
// decoder's): lane i is laser first_laser + i and is a return only where keep[i] != 0. Metres, degrees and the
// sensor frame as in Return; intensity of lane i at intensity[i * intensity_stride] (the packet's records);
// time of lane i = time_ns + firing_ns[first_laser + i]. The arrays hold at least `count` lanes rounded up to a
// multiple of 4 (the assembler reads whole groups of four; lanes past `count` are ignored).
struct ReturnLanes {
  int first_laser = 0;
  int count = 0;
  const float* azimuth_deg = nullptr;
  const float* range_m = nullptr;
  const float* x = nullptr;
  const float* y = nullptr;
  const float* z = nullptr;
  const uint8_t* keep = nullptr;
  const uint8_t* intensity = nullptr;
  int intensity_stride = 1;
  int64_t time_ns = 0;
  const int64_t* firing_ns = nullptr;  // indexed by laser id
  // Bounds of firing_ns over lanes first_laser .. first_laser + count - 1 (loose bounds are fine).
  int64_t firing_min_ns = 0;
  int64_t firing_max_ns = 0;
  uint8_t layer = 0;
  uint8_t return_index = 0;
};

struct AssemblerOptions {
  std::optional<float> cut_azimuth_deg;  // rotation boundary; absent = azimuth wrap (360 -> 0)
  // Applied to every point before it is stored: identity keeps the sensor frame, the mounting pose gives the
  // vehicle frame (Scan::frame says which).
  std::optional<Eigen::Isometry3f> sensor_to_vehicle;
  uint32_t sensor_id = 0;
  // Groups in one data packet, for the expected-packet count until the assembler has measured it (it counts the
  // begin_group calls of each packet, so dual-return packets with half the groups are handled).
  int groups_per_packet = 1;
  // Copied into every Scan (Scan::nominal_calibration); change later with set_nominal_calibration().
  bool nominal_calibration = false;
};

struct AssemblerCounters {
  uint64_t scans_published = 0;
  uint64_t scans_dropped_no_frame = 0;  // no free frame when a rotation began
  uint64_t scans_incomplete = 0;        // published with complete == false
  uint64_t packets = 0;
  uint64_t groups = 0;                  // begin_group calls
  uint64_t groups_backward = 0;         // group azimuth behind the stream (out-of-order packet): placed, state kept
  uint64_t groups_late = 0;             // group of a rotation already published: its returns dropped
  uint64_t groups_invalid = 0;          // azimuth not finite or outside [0, 720): its returns dropped
  uint64_t rotations_skipped = 0;       // whole rotations without a single group (long loss or pause)
  uint64_t returns_late = 0;            // returns of a rotation already published (or not yet begun), dropped
  uint64_t returns_invalid = 0;         // laser id or layer outside the image, or azimuth not finite, dropped
  uint64_t pixel_collisions = 0;        // a return found its pixel and the near neighbour taken, dropped
  uint64_t frame_mismatch = 0;          // acquired scan's image not allocated with this geometry: rotation dropped
  uint64_t time_offset_clamped = 0;     // point more than 4.29 s from the scan start: offset clamped
};

class ScanAssembler {
 public:
  ScanAssembler(const ImageGeometry& geometry, const AssemblerOptions& options, ScanSink& sink);

  // Start of a firing group at `azimuth_deg` (the group's raw azimuth) and time. May finish the current rotation
  // (publish) and start the next one (acquire) when the group crosses the cut.
  void begin_group(float azimuth_deg, int64_t time_ns) noexcept;
  // A return of the current group.
  void add(const Return& r) noexcept;
  // Several returns of the current group: the same as add() for each, with less overhead per return.
  void add(std::span<const Return> returns) noexcept;
  // Returns of the current group in lanes: the same as add() of each kept lane's Return in lane order. Lanes that
  // all land inside the current rotation, away from the cut and the 0/360 wrap (nearly every group), take a path
  // that places four at a time; any other group goes through add(span).
  void add(const ReturnLanes& lanes) noexcept;
  // End of one data packet; `arrival_ns` is its host monotonic arrival time (capture time in replay).
  void end_packet(int64_t arrival_ns) noexcept;
  // End of input or a stall: publishes the rotation in progress as incomplete.
  void flush(int64_t arrival_ns) noexcept;

  // Applies from the next rotation on (e.g. when a RoboSense DIFOP replaced the nominal table).
  void set_nominal_calibration(bool nominal) noexcept { options_.nominal_calibration = nominal; }
  // A new row order from a new calibration (rows, cols and layers must match the current geometry, otherwise
  // it is ignored and false returned). Applies from the next rotation on.
  bool set_geometry(const ImageGeometry& geometry) noexcept;

  [[nodiscard]] const AssemblerCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const ImageGeometry& geometry() const noexcept { return geometry_; }
  // Measured azimuth step between firing groups (degrees) and spin rate (degrees per second); 0 until measured.
  [[nodiscard]] double measured_step_deg() const noexcept { return step_deg_; }
  [[nodiscard]] double measured_rate_deg_per_s() const noexcept { return rate_deg_per_ns_ * 1e9; }

 private:
  // One rotation being filled. At most two are open: the newest, and the previous one until the stream is
  // `margin` past the cut (or the next one, opened early by a return whose azimuth is already past the cut).
  // The image's arrays, taken once when the scan is opened.
  struct Pixels {
    float* range = nullptr;
    float* x = nullptr;
    float* y = nullptr;
    float* z = nullptr;
    float* azimuth = nullptr;
    uint32_t* time = nullptr;
    uint8_t* intensity = nullptr;
    uint8_t* return_index = nullptr;
    int cols = 1;
    int layer_stride = 0;
  };
  struct OpenScan {
    bool active = false;
    bool dropped = false;       // no frame (or a wrong one): returns are discarded
    bool began_at_cut = false;
    bool closing = false;       // no more returns can belong to it: publish at end_packet
    bool ended_at_cut = false;
    int64_t rotation = 0;
    Scan* scan = nullptr;
    uint32_t groups = 0;
    bool have_time = false;
    int64_t base_time_ns = 0;   // time_offset_ns origin while filling
    int64_t min_time_ns = 0;
    int64_t max_time_ns = 0;
    float min_phase = 0.0f, max_phase = 0.0f;
    float first_azimuth = 0.0f, last_azimuth = 0.0f;
    uint32_t early_count = 0;   // returns before base_time_ns, fixed up at publish
    Pixels px;
  };
  struct EarlyReturn {
    int index = 0;
    int64_t time_ns = 0;
  };

  // One return, with or without the mounting transform (both add() overloads of Returns).
  template <bool kTransform>
  void add_one(const Return& r) noexcept;
  // add(ReturnLanes) when every kept lane passes its checks (returns false, having changed nothing, otherwise).
  template <bool kTransform>
  bool add_lanes_fast(const ReturnLanes& lanes) noexcept;
  // The mounting transform as scalars. Each row sum is grouped as Eigen 3.4's 3x3 product reduces it,
  // m0 x + (m1 y + m2 z), so that the points are the same floats as `rotation * p + translation`.
  struct Transform {
    std::array<float, 9> m{1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};  // row-major
    std::array<float, 3> t{};
    void apply(float x, float y, float z, float& ox, float& oy, float& oz) const noexcept {
      ox = (m[0] * x + (m[1] * y + m[2] * z)) + t[0];
      oy = (m[3] * x + (m[4] * y + m[5] * z)) + t[1];
      oz = (m[6] * x + (m[7] * y + m[8] * z)) + t[2];
    }
  };
  // The other free pixel of a collision at idx (same row), or -1.
  static int free_neighbour(const Pixels& px, int idx, float fcol, int col) noexcept;
  // Time offset of the pixel and the scan's time range (early returns remembered for publish).
  void store_time(OpenScan& s, const Pixels& px, int idx, int64_t t) noexcept;
  void start_fresh(float phase) noexcept;
  OpenScan* find(int64_t rotation) noexcept;
  OpenScan* open(int64_t rotation, bool began_at_cut) noexcept;
  void mark_closing() noexcept;
  void publish(OpenScan& s, int64_t arrival_ns, bool complete) noexcept;
  void update_rate(float step_deg, int64_t dt_ns, bool within_packet) noexcept;
  [[nodiscard]] uint32_t count_gaps(std::size_t slot) noexcept;
  [[nodiscard]] int slot_of(const OpenScan& s) const noexcept { return static_cast<int>(&s - open_.data()); }
  [[nodiscard]] double margin_deg() const noexcept;

  ImageGeometry geometry_;
  AssemblerOptions options_;
  ScanSink& sink_;
  AssemblerCounters counters_;
  Scan* current_ = nullptr;  // the newest open rotation's scan (kept for the header's contract; may be null)
  // Implementation state is the implementer's (drivers/common/scan_assembler.cc); add members below.
  std::optional<ImageGeometry> pending_geometry_;
  float cut_deg_ = 0.0f;
  float cols_per_deg_ = 0.0f;
  Eigen::Matrix3f rotation_matrix_ = Eigen::Matrix3f::Identity();
  Eigen::Vector3f translation_ = Eigen::Vector3f::Zero();
  bool transform_ = false;
  Transform tf_;  // rotation_matrix_ and translation_, for the return loops

  // Stream position: the newest rotation index and the phase (degrees past the cut, [0, 360)) of the group that
  // advanced it last.
  bool have_position_ = false;
  int64_t rotation_ = -1;
  float phase_ = 0.0f;
  int64_t last_time_ns_ = 0;
  // The group being decoded (may be behind the stream position when it came from an out-of-order packet).
  bool group_valid_ = false;
  int64_t group_rotation_ = 0;
  float group_phase_ = 0.0f;
  OpenScan* group_scan_ = nullptr;  // the scan the current group's rotation is in

  // Within-packet measurement of the group step and the spin rate.
  bool have_packet_group_ = false;
  float packet_prev_phase_ = 0.0f;
  int64_t packet_prev_time_ns_ = 0;
  int packet_groups_ = 0;
  int groups_per_packet_ = 1;
  double step_deg_ = 0.0;
  double rate_deg_per_ns_ = 0.0;
  int64_t last_arrival_ns_ = 0;

  std::array<OpenScan, 2> open_{};
  std::array<std::vector<float>, 2> group_phases_;  // phases of each open scan's groups, for the gap count
  std::array<std::vector<EarlyReturn>, 2> early_;
  std::vector<uint8_t> gap_slots_;
};

}  // namespace drivable::drivers

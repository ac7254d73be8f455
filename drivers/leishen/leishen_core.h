// The Leishen family loop: one MSOP decoder for C16/C32 (V3.0, V4.0) and C32W, driven by LsLayout and
// Calibration. Like RoboSenseCore it writes to any sink with the ScanAssembler calls; LeishenDecoder
// (leishen_decoder.cc) plugs in the real assembler. Per packet: no allocation, no exceptions, no locks;
// a packet is validated whole before any return is emitted.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include "drivers/common/angle_table.h"
#include "drivers/common/decoder.h"
#include "drivers/common/packet_order.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/common/sensor_model.h"
#include "drivers/leishen/leishen_layout.h"
#include "drivers/leishen/leishen_packet.h"

namespace drivable::drivers {

class LeishenCore {
 public:
  LeishenCore(const SensorModel& model, const Calibration& calibration, const DecoderOptions& options);

  template <class Out>
  [[nodiscard]] PacketError decode(std::span<const uint8_t> payload, int64_t host_time_ns, Out& out) noexcept;
  // DIFOP: rpm, V3.0 date and vertical angles (used when within tolerance of the nominal table), V4.0 time mode.
  [[nodiscard]] PacketError decode_difop(std::span<const uint8_t> payload, int64_t host_time_ns) noexcept;

  [[nodiscard]] const SensorModel& model() const noexcept { return model_; }
  [[nodiscard]] const Calibration& calibration() const noexcept { return calibration_; }
  [[nodiscard]] const DecodeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] ReturnMode return_mode() const noexcept { return return_mode_; }

 private:
  void apply_angles() noexcept;
  [[nodiscard]] PacketError validate(std::span<const uint8_t> payload) noexcept;
  [[nodiscard]] PacketError reject(PacketError e) noexcept {
    ++counters_.rejected[static_cast<std::size_t>(e)];
    return e;
  }

  const SensorModel& model_;
  const LsLayout& layout_;
  Calibration calibration_;
  DecoderOptions options_;
  DecodeCounters counters_;
  ReturnMode return_mode_ = ReturnMode::kUnknown;
  const std::array<CentidegreeTrig, kCentidegreesPerTurn>& trig_;  // shared, built once

  LaserAngleTerms angles_;
  std::array<uint8_t, kLsRecords> record_laser_{};
  std::array<uint8_t, kLsRecords> record_sequence_{};
  std::array<float, kLsRecords> single_fraction_{};  // firing time / block duration
  std::array<int32_t, kLsRecords> record_time_ns_{};
  int64_t group_period_ns_ = 0;
  float lens_cos_ = 1.0f;  // R cos(theta0), R sin(theta0)
  float lens_sin_ = 0.0f;
  double rpm_ = 600.0;
  bool file_calibration_ = false;

  LsSubsecond subsecond_ = LsSubsecond::kNanoseconds;
  bool have_difop_date_ = false;
  int64_t difop_date_ns_ = 0;  // DIFOP date (whole second) + half a second
  int64_t difop_host_ns_ = 0;  // host time the DIFOP arrived

  static constexpr int64_t kTrackWindowNs = 400'000'000;  // carry a V3.0 second forward at most this long
  bool have_track_ = false;
  int64_t track_sensor_ns_ = 0;
  int64_t track_host_ns_ = 0;

  PacketOrder order_;
  int last_delta_centi_ = -1;
};

// ---- implementation of the template loop ----

template <class Out>
PacketError LeishenCore::decode(std::span<const uint8_t> payload, int64_t host_time_ns, Out& out) noexcept {
  const PacketError invalid = validate(payload);
  if (invalid != PacketError::kNone) return reject(invalid);
  const uint8_t* p = payload.data();
  const LsLayout& l = layout_;

  // V3.0 sends only the microseconds: the second comes from the previous packet carried forward by the host
  // clock, else from the DIFOP date, else from the host clock itself.
  int64_t reference = host_time_ns;
  if (have_track_ && host_time_ns - track_host_ns_ < kTrackWindowNs && host_time_ns >= track_host_ns_) {
    reference = track_sensor_ns_ + (host_time_ns - track_host_ns_);
  } else if (have_difop_date_) {
    reference = difop_date_ns_ + (host_time_ns - difop_host_ns_);
  }
  int64_t sensor_ns = 0;
  const bool sensor_time_ok = ls_trailer_time(l, p, subsecond_, reference, sensor_ns);
  const int first_azimuth = ls_le16(p + 2) % 36000;

  const PacketError order = order_.accept(first_azimuth, sensor_ns, sensor_time_ok, counters_);
  if (order != PacketError::kNone) return reject(order);
  if (sensor_time_ok) {
    have_track_ = true;
    track_sensor_ns_ = sensor_ns;
    track_host_ns_ = host_time_ns;
  }

  const bool dual = p[l.return_mode_offset] == kLsDualCode;
  return_mode_ = dual ? ReturnMode::kDual : ReturnMode::kStrongest;
  const int sequences = l.sequences_per_block;
  const int groups_in_packet = dual ? kLsBlocks / 2 * sequences : kLsBlocks * sequences;
  const int64_t packet_ns = options_.sensor_time && sensor_time_ok
                                ? sensor_ns
                                : host_time_ns - groups_in_packet * group_period_ns_;  // sent after its last group
  const auto unit_m = static_cast<float>(model_.distance_unit_m);
  const float min_range = options_.min_range_m;
  const auto max_range = static_cast<float>(model_.max_range_m);
  const int nominal_delta = static_cast<int>(std::lround(rpm_ / 60.0 * 36000.0 * l.group_period_us * sequences * 1e-6));
  const int block_step = dual ? 2 : 1;

  int group_started = -1;
  uint64_t points = 0;
  for (int b = 0; b < kLsBlocks; ++b) {
    const uint8_t* block = p + b * kLsBlockBytes;
    const int azimuth = ls_le16(block + 2) % 36000;
    // Step to the next firing's block (two ahead in dual mode); the last one reuses the previous step (§4.3).
    int delta = -1;
    if (b + block_step < kLsBlocks)
      delta = (ls_le16(block + block_step * kLsBlockBytes + 2) % 36000 - azimuth + 36000) % 36000;
    if (delta > 100) delta = -1;  // more than 1 deg per block: a gap, not the spin
    if (delta >= 0)
      last_delta_centi_ = delta;
    else
      delta = last_delta_centi_ >= 0 ? last_delta_centi_ : nominal_delta;

    const int firing = dual ? b / 2 : b;
    const int slot = dual ? b % 2 : 0;  // odd (1-based) block = first echo (§4.3)
    uint8_t layer = 0;
    if (dual) {
      layer = (slot == 0) != options_.prefer_last ? 0 : 1;
      if (layer == 1 && !options_.dual_layers) continue;
    }
    const int64_t block_ns = packet_ns + firing * sequences * group_period_ns_;
    for (int k = 0; k < kLsRecords; ++k) {
      const auto ki = static_cast<std::size_t>(k);
      const int group = firing * sequences + record_sequence_[ki];
      const int record_azimuth = azimuth + static_cast<int>(static_cast<float>(delta) * single_fraction_[ki]);
      if (group != group_started) {
        group_started = group;
        out.begin_group(static_cast<float>(record_azimuth % 36000) * 0.01f, block_ns + record_time_ns_[ki]);
      }
      const uint8_t* rec = block + 4 + 3 * k;
      const uint16_t raw = ls_le16(rec);
      if (raw == 0) continue;
      const float range = static_cast<float>(raw) * unit_m;
      if (range < min_range || range > max_range) {
        ++counters_.out_of_range;
        continue;
      }
      const auto li = static_cast<std::size_t>(record_laser_[ki]);
      const int centi = (record_azimuth + angles_.azimuth_offset_centi[li] + 36000) % 36000;
      const CentidegreeTrig& t = trig_[static_cast<std::size_t>(centi)];
      const float horizontal = range * angles_.cos_elevation[li];
      Return r;
      r.azimuth_deg = static_cast<float>(centi) * 0.01f;
      r.range_m = range;
      // REP-103 (x forward, y left, z up): the vendor's Y-forward frame turned as in LS2's coordinate_opt, with
      // the optical-centre term R cos(theta0 - theta), R sin(theta0 - theta) (spec §4.5, §5.3).
      r.x = horizontal * t.cos + (lens_cos_ * t.cos + lens_sin_ * t.sin);
      r.y = -horizontal * t.sin + (lens_sin_ * t.cos - lens_cos_ * t.sin);
      r.z = range * angles_.sin_elevation[li];
      r.time_ns = block_ns + record_time_ns_[ki];
      r.laser = record_laser_[ki];
      r.intensity = rec[2];
      r.layer = layer;
      out.add(r);
      ++points;
    }
  }
  out.end_packet(host_time_ns);
  counters_.points += points;
  ++counters_.data_packets;
  return PacketError::kNone;
}

}  // namespace drivable::drivers

// The RoboSense family loop: one MSOP decoder for every RoboSense model, driven by its RsLayout and Calibration.
// It is written against any sink with the ScanAssembler calls (begin_group, add, end_packet) so that tests and
// benchmarks can count returns without an assembler; RoboSenseDecoder (robosense_decoder.cc) plugs in the real one.
//
// Per packet: no allocation, no exceptions, no locks. Validation happens before any return is emitted, so a
// rejected packet leaves the sink untouched.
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
#include "drivers/robosense/robosense_layout.h"
#include "drivers/robosense/robosense_packet.h"

namespace drivable::drivers {

class RoboSenseCore {
 public:
  RoboSenseCore(const SensorModel& model, const Calibration& calibration, const DecoderOptions& options);

  template <class Out>
  [[nodiscard]] PacketError decode(std::span<const uint8_t> payload, int64_t host_time_ns, Out& out) noexcept;
  // DIFOP: updates rpm, return mode and (when programmed) the angle table.
  [[nodiscard]] PacketError decode_difop(std::span<const uint8_t> payload) noexcept;

  [[nodiscard]] const SensorModel& model() const noexcept { return model_; }
  [[nodiscard]] const Calibration& calibration() const noexcept { return calibration_; }
  [[nodiscard]] const DecodeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] ReturnMode return_mode() const noexcept { return return_mode_; }

 private:
  // Where record k of a block goes, for one return mode.
  struct RecordMap {
    std::array<uint8_t, kMaxLasers> laser{};
    std::array<uint8_t, kMaxLasers> sequence{};  // firing group inside the block
    std::array<uint8_t, kMaxLasers> slot{};      // 0 = return A, 1 = return B (record-halves dual only)
    std::array<float, kMaxLasers> fraction{};    // firing time / block duration, for azimuth interpolation
    std::array<int32_t, kMaxLasers> time_ns{};   // sequence start + laser firing offset
  };

  void use_layout(const RsLayout& layout) noexcept;
  void apply_angles() noexcept;
  [[nodiscard]] PacketError validate(std::span<const uint8_t> payload) noexcept;
  [[nodiscard]] bool packet_is_dual(const uint8_t* p) const noexcept;
  [[nodiscard]] PacketError reject(PacketError e) noexcept {
    ++counters_.rejected[static_cast<std::size_t>(e)];
    return e;
  }

  const SensorModel& model_;
  const RsLayout* base_layout_;
  const RsLayout* layout_;
  Calibration calibration_;
  DecoderOptions options_;
  DecodeCounters counters_;
  ReturnMode return_mode_ = ReturnMode::kUnknown;
  ReturnMode difop_mode_ = ReturnMode::kUnknown;
  const std::array<CentidegreeTrig, kCentidegreesPerTurn>& trig_;  // shared, built once

  LaserAngleTerms angles_;
  RecordMap single_{};
  RecordMap dual_{};
  int64_t group_period_ns_ = 0;
  double rpm_ = 600.0;  // until a DIFOP says otherwise (nominal spin rate of every model here)
  bool reversed_ = false;
  bool file_calibration_ = false;  // angles from angle.csv: DIFOP angles are ignored, as rs_driver does

  PacketOrder order_;
  int last_delta_centi_ = -1;  // last usable block-to-block azimuth step
};

// ---- implementation of the template loop ----

template <class Out>
PacketError RoboSenseCore::decode(std::span<const uint8_t> payload, int64_t host_time_ns, Out& out) noexcept {
  const PacketError invalid = validate(payload);
  if (invalid != PacketError::kNone) return reject(invalid);
  const uint8_t* p = payload.data();
  const RsLayout& l = *layout_;

  int64_t sensor_ns = 0;
  const bool sensor_time_ok = rs_header_time(l, p, sensor_ns);
  const int first_azimuth = rs_be16(p + l.header_bytes + 2) % 36000;  // 36000 means 0 (spec notes)

  // Duplicate and out-of-order checks against the previous accepted packet.
  const PacketError order = order_.accept(first_azimuth, sensor_ns, sensor_time_ok, counters_);
  if (order != PacketError::kNone) return reject(order);

  const bool dual = packet_is_dual(p);
  return_mode_ = dual ? ReturnMode::kDual : (difop_mode_ == ReturnMode::kDual ? ReturnMode::kUnknown : difop_mode_);
  const RecordMap& map = dual ? dual_ : single_;
  const int sequences = dual ? 1 : l.sequences_per_block;
  const int groups_in_packet = dual && l.dual_style == RsDualStyle::kBlockPairs ? l.blocks / 2 : l.blocks * sequences;
  const int64_t packet_ns = options_.sensor_time && sensor_time_ok
                                ? sensor_ns
                                : host_time_ns - groups_in_packet * group_period_ns_;  // sent after its last group

  double unit = l.distance_unit_m;
  if (l.resolution_byte >= 0) unit = p[l.resolution_byte] == 0 ? 0.005 : 0.0025;
  const float unit_m = static_cast<float>(unit);
  const float min_range = options_.min_range_m;
  const auto max_range = static_cast<float>(model_.max_range_m);
  const float rx = calibration_.optical_centre_offset_m;
  const float rz = l.lens_rz_m;
  const int block_duration_us = static_cast<int>(std::lround(l.group_period_us * sequences));
  const int nominal_delta =
      static_cast<int>(std::lround(rpm_ / 60.0 * 36000.0 * block_duration_us * 1e-6));  // 0.01 deg per block

  int firing = -1;  // firing group inside this packet
  int group_started = -1;
  uint64_t points = 0;
  for (int b = 0; b < l.blocks; ++b) {
    const uint8_t* block = p + l.header_bytes + b * l.block_bytes;
    const int azimuth = rs_be16(block + 2) % 36000;

    // Block-to-block step towards the next firing (the next block with another azimuth), wrapped.
    int delta = -1;
    for (int j = b + 1; j < l.blocks; ++j) {
      const int next = rs_be16(p + l.header_bytes + j * l.block_bytes + 2) % 36000;
      if (next != azimuth) {
        delta = (next - azimuth + 36000) % 36000;
        break;
      }
    }
    if (delta > 100) delta = -1;  // more than 1 deg: a FOV blind zone, not the spin (rs_driver rule)
    if (delta >= 0)
      last_delta_centi_ = delta;
    else
      delta = last_delta_centi_ >= 0 ? last_delta_centi_ : nominal_delta;

    int slot_of_block = 0;
    int base_group = b * sequences;
    if (dual) {
      switch (l.dual_style) {
        case RsDualStyle::kRecordHalves: base_group = b; break;
        case RsDualStyle::kBlockPairs:
          base_group = b / 2;
          slot_of_block = b % 2;
          break;
        case RsDualStyle::kRetId: {
          const bool same_firing = b > 0 && rs_be16(block - l.block_bytes + 2) % 36000 == azimuth;
          if (!same_firing) ++firing;
          base_group = firing < 0 ? 0 : firing;
          slot_of_block = block[1] == 2 ? 1 : 0;
          break;
        }
      }
    }
    const int64_t block_ns = packet_ns + base_group * group_period_ns_;

    for (int k = 0; k < l.records; ++k) {
      const auto ki = static_cast<std::size_t>(k);
      const int group = base_group + map.sequence[ki];
      const int record_azimuth = azimuth + static_cast<int>(static_cast<float>(delta) * map.fraction[ki]);
      if (group != group_started) {
        group_started = group;
        const int group_azimuth = k == 0 ? azimuth : record_azimuth;
        out.begin_group(static_cast<float>(group_azimuth % 36000) * 0.01f, block_ns + map.time_ns[ki]);
      }
      const uint8_t* rec = block + 4 + 3 * k;
      const uint16_t raw = rs_be16(rec);
      if (raw == 0) continue;  // no return
      const float range = static_cast<float>(raw) * unit_m;
      if (range < min_range || range > max_range) {
        ++counters_.out_of_range;
        continue;
      }
      uint8_t layer = 0;
      if (dual) {
        const int slot = l.dual_style == RsDualStyle::kRecordHalves ? map.slot[ki] : slot_of_block;
        const bool strongest = (slot == 0) == l.dual_first_is_strongest;
        layer = strongest != options_.prefer_last ? 0 : 1;
        if (layer == 1 && !options_.dual_layers) continue;
      }
      const int laser = map.laser[ki];
      const auto li = static_cast<std::size_t>(laser);
      int rec_centi = record_azimuth % 36000;
      int final_centi = (record_azimuth + angles_.azimuth_offset_centi[li] + 36000) % 36000;
      if (reversed_) {
        rec_centi = (36000 - rec_centi) % 36000;
        final_centi = (36000 - final_centi) % 36000;
      }
      const CentidegreeTrig& tf = trig_[static_cast<std::size_t>(final_centi)];
      const CentidegreeTrig& tr = trig_[static_cast<std::size_t>(rec_centi)];
      const float horizontal = range * angles_.cos_elevation[li];
      Return r;
      r.azimuth_deg = static_cast<float>(final_centi) * 0.01f;
      r.range_m = range;
      // REP-103 as rs_driver publishes it (spec §3.1, §5.3): x forward, y left, z up, lens term on the raw azimuth.
      r.x = horizontal * tf.cos + rx * tr.cos;
      r.y = -horizontal * tf.sin - rx * tr.sin;
      r.z = range * angles_.sin_elevation[li] + rz;
      r.time_ns = block_ns + map.time_ns[ki];
      r.laser = static_cast<uint16_t>(laser);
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

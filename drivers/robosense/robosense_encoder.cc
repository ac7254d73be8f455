// RoboSense MSOP/DIFOP encoder: the inverse of the family loop, for round-trip tests, fuzz corpora and the
// simulator. GroupReturns::range_m is the strongest return, second_range_m the last (dual mode).
#include <algorithm>
#include <cmath>
#include <memory>

#include "drivers/common/encoder_support.h"
#include "drivers/robosense/robosense.h"
#include "drivers/robosense/robosense_layout.h"
#include "drivers/robosense/robosense_packet.h"

namespace drivable::drivers {
namespace {

class RoboSenseEncoder final : public PacketEncoder {
 public:
  RoboSenseEncoder(const SensorModel& model, const Calibration& calibration, bool dual)
      : model_(model), layout_(robosense_layout(model)), calibration_(calibration), dual_(dual) {
    packet_.assign(kRsPacketBytes, 0);
  }

  void add_group(const GroupReturns& group, std::vector<EncodedPacket>& out) override {
    const int azimuth = spin_.observe(group.azimuth_deg, group.time_ns);
    const int per_sequence = layout_.records / layout_.sequences_per_block;
    if (!dual_) {
      if (sequence_ == 0) start_block(azimuth, group.time_ns, 0);
      for (int laser = 0; laser < per_sequence; ++laser) {
        put_record(block_, sequence_ * per_sequence + laser, group.range_m, group.intensity, laser);
      }
      if (++sequence_ == layout_.sequences_per_block) end_block(out);
      return;
    }
    const bool strongest_first = layout_.dual_first_is_strongest;
    const auto first_range = strongest_first ? group.range_m : group.second_range_m;
    const auto first_intensity = strongest_first ? group.intensity : group.second_intensity;
    const auto second_range = strongest_first ? group.second_range_m : group.range_m;
    const auto second_intensity = strongest_first ? group.second_intensity : group.intensity;
    switch (layout_.dual_style) {
      case RsDualStyle::kRecordHalves:
        start_block(azimuth, group.time_ns, 0);
        for (int laser = 0; laser < per_sequence; ++laser) {
          put_record(block_, laser, first_range, first_intensity, laser);
          put_record(block_, per_sequence + laser, second_range, second_intensity, laser);
        }
        end_block(out);
        return;
      case RsDualStyle::kBlockPairs:
      case RsDualStyle::kRetId:
        start_block(azimuth, group.time_ns, 1);
        for (int laser = 0; laser < layout_.records; ++laser)
          put_record(block_, laser, first_range, first_intensity, laser);
        end_block(out);
        start_block(azimuth, group.time_ns, 2);
        for (int laser = 0; laser < layout_.records; ++laser) {
          put_record(block_, laser, second_range, second_intensity, laser);
        }
        end_block(out);
        return;
    }
  }

  void finish(std::vector<EncodedPacket>& out) override {
    // A sensor never sends part of a packet: fill the rest with empty blocks that keep the azimuth advancing
    // (in pairs where the dual layout pairs blocks, so the packet still reads as dual).
    const int step = (spin_.step_centi > 0 ? spin_.step_centi : 20) * (dual_ ? 1 : layout_.sequences_per_block);
    const bool pairs = dual_ && layout_.dual_style != RsDualStyle::kRecordHalves;
    while (block_ != 0 || sequence_ != 0) {
      if (sequence_ != 0) {  // a half-filled two-sequence block
        end_block(out);
        continue;
      }
      spin_.last_azimuth_centi = (block_azimuth_ + step) % 36000;
      start_block(spin_.last_azimuth_centi, spin_.last_time_ns, 1);
      end_block(out);
      if (pairs && block_ != 0) {
        start_block(spin_.last_azimuth_centi, spin_.last_time_ns, 2);
        end_block(out);
      }
    }
  }

  void aux_packets(int64_t time_ns, std::vector<EncodedPacket>& out) override {
    const uint8_t mode = dual_ ? layout_.mode_dual : layout_.mode_strongest;
    const auto rpm = static_cast<uint16_t>(std::lround(spin_.rpm));
    const auto difop = make_robosense_difop(layout_, calibration_, rpm, mode);
    append_packet(difop, time_ns, model_.aux_port, out);
  }

 private:
  void start_block(int azimuth_centi, int64_t time_ns, uint8_t return_id) {
    if (block_ == 0) {
      std::fill(packet_.begin(), packet_.end(), uint8_t{0});
      packet_time_ns_ = time_ns;
    }
    uint8_t* b = packet_.data() + layout_.header_bytes + block_ * layout_.block_bytes;
    b[0] = layout_.flag0;
    b[1] = layout_.dual_style == RsDualStyle::kRetId ? return_id : layout_.flag1;
    rs_put_be16(b + 2, static_cast<uint32_t>(azimuth_centi));
    block_azimuth_ = azimuth_centi;
  }

  void put_record(int block, int record, std::span<const float> range, std::span<const uint8_t> intensity, int laser) {
    const auto i = static_cast<std::size_t>(laser);
    if (i >= range.size()) return;
    uint8_t* r = packet_.data() + layout_.header_bytes + block * layout_.block_bytes + 4 + 3 * record;
    const double raw = std::round(range[i] / layout_.distance_unit_m);
    rs_put_be16(r, static_cast<uint32_t>(std::clamp(raw, 0.0, 65535.0)));
    r[2] = i < intensity.size() ? intensity[i] : 0;
  }

  void end_block(std::vector<EncodedPacket>& out) {
    sequence_ = 0;
    if (++block_ < layout_.blocks) return;
    block_ = 0;
    uint8_t* p = packet_.data();
    std::copy(layout_.msop_id.begin(), layout_.msop_id.begin() + layout_.msop_id_bytes, p);
    if (layout_.msop_id_bytes == 4 && layout_.header_bytes == 42) {  // Helios header (§3.4)
      p[5] = 0x01;                                                   // protocol version 00 01
      const uint32_t count = packet_count_;
      p[12] = static_cast<uint8_t>(count >> 24);
      p[13] = static_cast<uint8_t>(count >> 16);
      p[14] = static_cast<uint8_t>(count >> 8);
      p[15] = static_cast<uint8_t>(count);
      p[17] = 0x01;  // 2.5 mm
      if (layout_.type_byte >= 0) p[layout_.type_byte] = 0x06;
    }
    if (layout_.header_bytes == 42) p[kRsPacketBytes - 1] = 0xFF;  // tail 00 FF (§3.1)
    rs_write_header_time(layout_, packet_time_ns_, p);
    ++packet_count_;
    append_packet(packet_, packet_time_ns_, model_.data_port, out);
  }

  const SensorModel& model_;
  const RsLayout& layout_;
  Calibration calibration_;
  bool dual_;
  std::vector<uint8_t> packet_;
  int block_ = 0;
  int sequence_ = 0;
  int64_t packet_time_ns_ = 0;
  uint32_t packet_count_ = 0;
  GroupSpin spin_;
  int block_azimuth_ = 0;  // azimuth written into the newest block (0.01 deg)
};

}  // namespace

std::unique_ptr<PacketEncoder> make_robosense_encoder(const SensorModel& model, const Calibration& calibration,
                                                      bool dual) {
  return std::make_unique<RoboSenseEncoder>(model, calibration, dual);
}

}  // namespace drivable::drivers

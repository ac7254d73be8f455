// Leishen MSOP/DIFOP encoder: the inverse of the family loop, for round-trip tests, fuzz corpora and the
// simulator. GroupReturns::range_m is the first echo, second_range_m the second (dual mode).
#include <algorithm>
#include <cmath>
#include <memory>

#include "drivers/common/encoder_support.h"
#include "drivers/leishen/leishen.h"
#include "drivers/leishen/leishen_layout.h"
#include "drivers/leishen/leishen_packet.h"

namespace drivable::drivers {
namespace {

class LeishenEncoder final : public PacketEncoder {
 public:
  LeishenEncoder(const SensorModel& model, const Calibration& calibration, bool dual)
      : model_(model), layout_(leishen_layout(model)), calibration_(calibration), dual_(dual) {
    packet_.assign(static_cast<std::size_t>(layout_.packet_bytes), 0);
  }

  void add_group(const GroupReturns& group, std::vector<EncodedPacket>& out) override {
    const int azimuth = spin_.observe(group.azimuth_deg, group.time_ns);
    const int per_sequence = kLsRecords / layout_.sequences_per_block;
    if (sequence_ == 0) {
      start_block(block_, azimuth, group.time_ns);
      if (dual_) start_block(block_ + 1, azimuth, group.time_ns);
    }
    for (int laser = 0; laser < per_sequence; ++laser) {
      const int record = sequence_ * per_sequence + laser;
      put_record(block_, record, group.range_m, group.intensity, laser);
      if (dual_) put_record(block_ + 1, record, group.second_range_m, group.second_intensity, laser);
    }
    if (++sequence_ == layout_.sequences_per_block) end_block(out);
  }

  void finish(std::vector<EncodedPacket>& out) override {
    // A sensor never sends part of a packet: fill the rest with empty blocks that keep the azimuth advancing.
    const int step = (spin_.step_centi > 0 ? spin_.step_centi : 18) * layout_.sequences_per_block;
    while (block_ != 0 || sequence_ != 0) {
      if (sequence_ == 0) {
        spin_.last_azimuth_centi = (block_azimuth_ + step) % 36000;
        start_block(block_, spin_.last_azimuth_centi, spin_.last_time_ns);
        if (dual_) start_block(block_ + 1, spin_.last_azimuth_centi, spin_.last_time_ns);
      }
      end_block(out);
    }
  }

  void aux_packets(int64_t time_ns, std::vector<EncodedPacket>& out) override {
    const auto rpm = static_cast<uint16_t>(std::lround(spin_.rpm));
    const auto difop = make_leishen_difop(layout_, calibration_, rpm, time_ns);
    append_packet(difop, time_ns, model_.aux_port, out);
  }

 private:
  void start_block(int block, int azimuth_centi, int64_t time_ns) {
    if (block == 0) {
      std::fill(packet_.begin(), packet_.end(), uint8_t{0});
      packet_time_ns_ = time_ns;
    }
    uint8_t* b = packet_.data() + block * kLsBlockBytes;
    b[0] = 0xFF;
    b[1] = 0xEE;
    ls_put_le16(b + 2, static_cast<uint32_t>(azimuth_centi));
    block_azimuth_ = azimuth_centi;
  }

  void put_record(int block, int record, std::span<const float> range, std::span<const uint8_t> intensity, int laser) {
    const auto i = static_cast<std::size_t>(laser);
    if (i >= range.size()) return;
    uint8_t* r = packet_.data() + block * kLsBlockBytes + 4 + 3 * record;
    const double raw = std::round(range[i] / model_.distance_unit_m);
    ls_put_le16(r, static_cast<uint32_t>(std::clamp(raw, 0.0, 65535.0)));
    r[2] = i < intensity.size() ? intensity[i] : 0;
  }

  void end_block(std::vector<EncodedPacket>& out) {
    sequence_ = 0;
    block_ += dual_ ? 2 : 1;
    if (block_ < kLsBlocks) return;
    block_ = 0;
    uint8_t* p = packet_.data();
    ls_write_trailer_time(layout_, packet_time_ns_, p);
    p[layout_.return_mode_offset] = dual_ ? kLsDualCode : kLsSingleCode;
    p[layout_.model_offset] = layout_.model_byte;
    append_packet(packet_, packet_time_ns_, model_.data_port, out);
  }

  const SensorModel& model_;
  const LsLayout& layout_;
  Calibration calibration_;
  bool dual_;
  std::vector<uint8_t> packet_;
  int block_ = 0;
  int sequence_ = 0;
  int64_t packet_time_ns_ = 0;
  GroupSpin spin_;
  int block_azimuth_ = 0;  // azimuth written into the newest block (0.01 deg)
};

}  // namespace

std::unique_ptr<PacketEncoder> make_leishen_encoder(const SensorModel& model, const Calibration& calibration,
                                                    bool dual) {
  return std::make_unique<LeishenEncoder>(model, calibration, dual);
}

}  // namespace drivable::drivers

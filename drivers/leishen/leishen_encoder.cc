// Leishen MSOP/DIFOP encoder: the inverse of the family loop, for round-trip tests, fuzz corpora and the
// simulator. GroupReturns::range_m is the first echo, second_range_m the second (dual mode).
#include <algorithm>
#include <cmath>
#include <memory>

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
    const int azimuth = static_cast<int>(std::lround(group.azimuth_deg * 100.0f)) % 36000;
    if (have_group_) {
      step_centi_ = (azimuth - last_azimuth_ + 36000) % 36000;
      const double dt_us = static_cast<double>(group.time_ns - last_time_ns_) * 1e-3;
      if (step_centi_ > 0 && dt_us > 0.0) rpm_ = step_centi_ / 36000.0 / dt_us * 60e6;
    }
    have_group_ = true;
    last_azimuth_ = azimuth;
    last_time_ns_ = group.time_ns;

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
    const int step = (step_centi_ > 0 ? step_centi_ : 18) * layout_.sequences_per_block;
    while (block_ != 0 || sequence_ != 0) {
      if (sequence_ == 0) {
        last_azimuth_ = (block_azimuth_ + step) % 36000;
        start_block(block_, last_azimuth_, last_time_ns_);
        if (dual_) start_block(block_ + 1, last_azimuth_, last_time_ns_);
      }
      end_block(out);
    }
  }

  void aux_packets(int64_t time_ns, std::vector<EncodedPacket>& out) override {
    const auto difop = make_leishen_difop(layout_, calibration_, static_cast<uint16_t>(std::lround(rpm_)), time_ns);
    EncodedPacket packet;
    packet.payload.assign(difop.begin(), difop.end());
    packet.time_ns = time_ns;
    packet.port = model_.aux_port;
    out.push_back(std::move(packet));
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
    EncodedPacket packet;
    packet.payload = packet_;
    packet.time_ns = packet_time_ns_;
    packet.port = model_.data_port;
    out.push_back(std::move(packet));
  }

  const SensorModel& model_;
  const LsLayout& layout_;
  Calibration calibration_;
  bool dual_;
  std::vector<uint8_t> packet_;
  int block_ = 0;
  int sequence_ = 0;
  int64_t packet_time_ns_ = 0;
  bool have_group_ = false;
  int last_azimuth_ = 0;
  int block_azimuth_ = 0;  // azimuth written into the newest block (0.01 deg)
  int64_t last_time_ns_ = 0;
  int step_centi_ = 0;
  double rpm_ = 600.0;
};

}  // namespace

std::unique_ptr<PacketEncoder> make_leishen_encoder(const SensorModel& model, const Calibration& calibration,
                                                    bool dual) {
  return std::make_unique<LeishenEncoder>(model, calibration, dual);
}

}  // namespace drivable::drivers

#include "drivers/leishen/leishen_core.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "drivers/common/calibration_limits.h"

namespace drivable::drivers {

LeishenCore::LeishenCore(const SensorModel& model, const Calibration& calibration, const DecoderOptions& options)
    : model_(model),
      layout_(leishen_layout(model)),
      calibration_(calibration),
      options_(options),
      trig_(centidegree_trig_table()) {
  calibration_.lasers = std::clamp(calibration_.lasers, 0, model.lasers);
  if (calibration_.lasers == 0) calibration_ = model.nominal;
  clamp_calibration(calibration_);
  file_calibration_ = !calibration_.nominal && calibration_.source != "difop";
  group_period_ns_ = std::llround(layout_.group_period_us * 1000.0);
  const int per_sequence = kLsRecords / layout_.sequences_per_block;
  const double block_us = layout_.group_period_us * layout_.sequences_per_block;
  for (int k = 0; k < kLsRecords; ++k) {
    const auto ki = static_cast<std::size_t>(k);
    const int laser = (k % per_sequence) % std::max(1, model.lasers);
    const int sequence = k / per_sequence;
    const double t_us =
        sequence * layout_.group_period_us + calibration_.laser[static_cast<std::size_t>(laser)].firing_offset_us;
    record_laser_[ki] = static_cast<uint8_t>(laser);
    record_sequence_[ki] = static_cast<uint8_t>(sequence);
    single_fraction_[ki] = static_cast<float>(std::clamp(t_us / block_us, 0.0, 2.0));
    record_time_ns_[ki] = static_cast<int32_t>(std::lround(t_us * 1000.0));
  }
  const double theta0 = layout_.lens_theta0_deg * std::numbers::pi / 180.0;
  lens_cos_ = static_cast<float>(layout_.lens_r_m * std::cos(theta0));
  lens_sin_ = static_cast<float>(layout_.lens_r_m * std::sin(theta0));
  apply_angles();
}

void LeishenCore::apply_angles() noexcept { angles_.set(calibration_); }

PacketError LeishenCore::validate(std::span<const uint8_t> payload) noexcept {
  const auto size = static_cast<int>(std::min<std::size_t>(payload.size(), 1 << 20));
  const uint8_t* p = payload.data();
  const LsLayout& l = layout_;
  if (size != l.packet_bytes) {
    // A V3.0 packet (1206 bytes, a C16/C32 model byte) on a V4.0 port, or anything longer, is another model.
    const bool v3_packet = size == 1206 && (p[1205] == 0x10 || p[1205] == 0x20);
    if (size > l.packet_bytes || (l.v4 && v3_packet)) return PacketError::kWrongModel;
    return PacketError::kTruncated;
  }
  for (int b = 0; b < kLsBlocks; ++b) {
    const uint8_t* block = p + b * kLsBlockBytes;
    if (block[0] != 0xFF || block[1] != 0xEE) return PacketError::kBadBlockFlag;
    if (ls_le16(block + 2) > 36000) return PacketError::kBadAzimuth;
  }
  // The model byte decides the layout (C16: two sequences per block, C32: one), so a C16 byte on a C32 decoder
  // is another model. The C32W relatives (0x45, 0x47, 0x48) share the layout: only counted as a mismatch.
  const uint8_t byte = p[l.model_offset];
  if (byte != l.model_byte) {
    const bool c32w_family = l.model_byte == 0x46 && (byte == 0x45 || byte == 0x47 || byte == 0x48);
    if (!c32w_family) return PacketError::kWrongModel;
    ++counters_.model_byte_mismatch;
  }
  return PacketError::kNone;
}

PacketError LeishenCore::decode_difop(std::span<const uint8_t> payload, int64_t host_time_ns) noexcept {
  LsDifop difop;
  const PacketError e = parse_leishen_difop(layout_, model_.lasers, payload, difop);
  if (e != PacketError::kNone) return reject(e);
  ++counters_.aux_packets;
  if (difop.rpm >= 60 && difop.rpm <= 1500) rpm_ = difop.rpm;
  subsecond_ = difop.subsecond;
  if (difop.has_date) {
    have_difop_date_ = true;
    difop_date_ns_ = difop.date_seconds * 1'000'000'000 + 500'000'000;  // the DIFOP was sent within that second
    difop_host_ns_ = host_time_ns;
  }
  if (difop.has_angles && !file_calibration_) {
    // The vendor driver keeps the nominal table when any DIFOP angle is too far from it (§4.1).
    bool plausible = true;
    for (int k = 0; k < model_.lasers; ++k) {
      const auto i = static_cast<std::size_t>(k);
      plausible = plausible && std::fabs(difop.elevation_deg[i] - model_.nominal.laser[i].elevation_deg) <=
                                   layout_.difop_tolerance_deg;
    }
    if (plausible) {
      for (int k = 0; k < model_.lasers; ++k) {
        const auto i = static_cast<std::size_t>(k);
        calibration_.laser[i].elevation_deg = difop.elevation_deg[i];
      }
      calibration_.nominal = false;
      calibration_.source = "difop";
      apply_angles();
    }
  }
  return PacketError::kNone;
}

}  // namespace drivable::drivers

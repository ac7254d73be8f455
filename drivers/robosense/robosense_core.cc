#include "drivers/robosense/robosense_core.h"

#include <algorithm>
#include <cmath>

#include "drivers/common/calibration_limits.h"

namespace drivable::drivers {
namespace {

bool matches(const uint8_t* p, const std::array<uint8_t, 8>& id, int bytes) noexcept {
  return std::equal(id.begin(), id.begin() + bytes, p);
}

}  // namespace

RoboSenseCore::RoboSenseCore(const SensorModel& model, const Calibration& calibration, const DecoderOptions& options)
    : model_(model),
      base_layout_(&robosense_layout(model)),
      layout_(base_layout_),
      calibration_(calibration),
      options_(options),
      trig_(centidegree_trig_table()) {
  file_calibration_ = !calibration.nominal && calibration.source != "difop";
  calibration_.lasers = std::clamp(calibration_.lasers, 0, model.lasers);
  if (calibration_.lasers == 0) calibration_ = model.nominal;
  clamp_calibration(calibration_);
  use_layout(*base_layout_);
  apply_angles();
}

void RoboSenseCore::use_layout(const RsLayout& layout) noexcept {
  layout_ = &layout;
  group_period_ns_ = std::llround(layout.group_period_us * 1000.0);
  // Firing offsets: the calibration's for the model's own layout, the alternate layout's table otherwise
  // (Bpearl V4 detected in the stream).
  const bool own = &layout == base_layout_;
  auto firing_us = [&](int laser) {
    const auto i = static_cast<std::size_t>(laser);
    return own ? calibration_.laser[i].firing_offset_us : layout.firing_us[i];
  };
  const int lasers = std::max(1, model_.lasers);
  const int per_sequence = layout.records / layout.sequences_per_block;
  for (int k = 0; k < layout.records && k < kMaxLasers; ++k) {
    const auto ki = static_cast<std::size_t>(k);
    // Single return: sequences of `per_sequence` lasers one after the other.
    const int laser = (k % per_sequence) % lasers;
    const int sequence = k / per_sequence;
    const double t_us = sequence * layout.group_period_us + firing_us(laser);
    single_.laser[ki] = static_cast<uint8_t>(laser);
    single_.sequence[ki] = static_cast<uint8_t>(sequence);
    single_.slot[ki] = 0;
    single_.fraction[ki] =
        static_cast<float>(std::clamp(t_us / (layout.group_period_us * layout.sequences_per_block), 0.0, 2.0));
    single_.time_ns[ki] = static_cast<int32_t>(std::lround(t_us * 1000.0));
    // Dual return: one sequence per block; record halves carry the two returns of the same lasers.
    const bool halves = layout.dual_style == RsDualStyle::kRecordHalves;
    const int dual_laser = halves ? k % per_sequence : k % lasers;
    const double dual_us = firing_us(dual_laser);
    dual_.laser[ki] = static_cast<uint8_t>(dual_laser);
    dual_.sequence[ki] = 0;
    dual_.slot[ki] = static_cast<uint8_t>(halves ? k / per_sequence : 0);
    dual_.fraction[ki] = static_cast<float>(std::clamp(dual_us / layout.group_period_us, 0.0, 2.0));
    dual_.time_ns[ki] = static_cast<int32_t>(std::lround(dual_us * 1000.0));
  }
}

void RoboSenseCore::apply_angles() noexcept { angles_.set(calibration_); }

PacketError RoboSenseCore::validate(std::span<const uint8_t> payload) noexcept {
  if (payload.size() < static_cast<std::size_t>(kRsPacketBytes)) return PacketError::kTruncated;
  if (payload.size() > static_cast<std::size_t>(kRsPacketBytes)) return PacketError::kWrongModel;
  const uint8_t* p = payload.data();
  const RsLayout& base = *base_layout_;
  if (!matches(p, base.msop_id, base.msop_id_bytes)) {
    // Another RoboSense header id means another model on the port; anything else is not MSOP at all.
    const RsLayout& v1 = robosense_layout(RsVariant::kRs16);
    const RsLayout& v2 = robosense_layout(RsVariant::kHelios);
    return matches(p, v1.msop_id, v1.msop_id_bytes) || matches(p, v2.msop_id, v2.msop_id_bytes)
               ? PacketError::kWrongModel
               : PacketError::kBadMagic;
  }
  // Bpearl V4 announces itself in the header (§3.6); the same bytes on another V1-id model mean a Bpearl V4.
  const bool bpearl_v4 = p[31] == 0x03 && p[32] == 0x04;
  if (base.variant == RsVariant::kBpearlV3) {
    const RsLayout& want = robosense_layout(bpearl_v4 ? RsVariant::kBpearlV4 : RsVariant::kBpearlV3);
    if (&want != layout_) use_layout(want);
  } else if (bpearl_v4 && base.msop_id_bytes == 8) {
    return PacketError::kWrongModel;
  }
  const RsLayout& l = *layout_;
  for (int b = 0; b < l.blocks; ++b) {
    const uint8_t* block = p + l.header_bytes + b * l.block_bytes;
    const bool flag_ok = block[0] == l.flag0 && (l.dual_style == RsDualStyle::kRetId || block[1] == l.flag1);
    if (!flag_ok) {
      // Helios and Ruby share the 4-byte id; their block positions tell them apart.
      const bool ruby_layout = p[80] == 0xFE;
      const bool helios_layout = p[42] == 0xFF && p[43] == 0xEE;
      const bool other = l.variant == RsVariant::kRuby ? helios_layout : (base.msop_id_bytes == 4 && ruby_layout);
      return b == 0 && other ? PacketError::kWrongModel : PacketError::kBadBlockFlag;
    }
    if (rs_be16(block + 2) > 36000) return PacketError::kBadAzimuth;
  }
  if (l.type_byte >= 0) {
    const uint8_t type = p[l.type_byte];
    if (type != 0 && type != 0x06 && type != 0x07) ++counters_.model_byte_mismatch;  // warning only (MANIFEST)
  }
  return PacketError::kNone;
}

bool RoboSenseCore::packet_is_dual(const uint8_t* p) const noexcept {
  const RsLayout& l = *layout_;
  auto azimuth = [&](int b) { return rs_be16(p + l.header_bytes + b * l.block_bytes + 2); };
  switch (l.dual_style) {
    case RsDualStyle::kRecordHalves: return difop_mode_ == ReturnMode::kDual;  // the blocks do not show it
    case RsDualStyle::kBlockPairs: return azimuth(0) == azimuth(1) && azimuth(2) == azimuth(3);
    case RsDualStyle::kRetId:
      for (int b = 1; b < l.blocks; ++b) {
        if (azimuth(b) == azimuth(b - 1)) return true;
      }
      return false;
  }
  return false;
}

PacketError RoboSenseCore::decode_difop(std::span<const uint8_t> payload) noexcept {
  RsDifop difop;
  const PacketError e = parse_robosense_difop(*base_layout_, model_.lasers, payload, difop);
  if (e != PacketError::kNone) return reject(e);
  ++counters_.aux_packets;
  if (difop.rpm >= 60 && difop.rpm <= 1500) rpm_ = difop.rpm;
  difop_mode_ = rs_return_mode(*layout_, difop.return_mode_code);
  reversed_ = difop.reversed;
  if (difop.angles_valid && !file_calibration_) {
    calibration_.lasers = model_.lasers;
    for (int k = 0; k < model_.lasers; ++k) {
      const auto i = static_cast<std::size_t>(k);
      calibration_.laser[i].elevation_deg = difop.elevation_deg[i];
      calibration_.laser[i].azimuth_offset_deg = difop.azimuth_offset_deg[i];
    }
    calibration_.nominal = false;
    calibration_.source = "difop";  // short: stays in the string's own buffer, no allocation
    clamp_calibration(calibration_);
    apply_angles();
  }
  return PacketError::kNone;
}

}  // namespace drivable::drivers

// The inverse of the Velodyne decoder: firing groups -> real 1206-byte data packets (and position packets).
// Layout facts from ../shared/specs/lidar-packets.md §2.1-§2.6. Setup/test code, not hot path.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "drivers/velodyne/velodyne.h"
#include "drivers/velodyne/velodyne_models.h"

namespace drivable::drivers {
namespace {

using velodyne::Facts;
using velodyne::Layout;

constexpr int64_t kHourUs = 3'600'000'000LL;

void put16(std::vector<uint8_t>& b, std::size_t at, uint16_t v) {
  b[at] = static_cast<uint8_t>(v & 0xFF);
  b[at + 1] = static_cast<uint8_t>(v >> 8);
}
void put32(std::vector<uint8_t>& b, std::size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<uint8_t>((v >> (8 * i)) & 0xFF);
}

constexpr std::array<uint16_t, 4> kBankFlags = {velodyne::kBank0, velodyne::kBank1, velodyne::kBank2,
                                                velodyne::kBank3};

// One firing group as stored until its packet is full (the spans of GroupReturns are not kept).
struct StoredGroup {
  float azimuth_deg = 0.0f;
  int64_t time_ns = 0;
  std::array<float, kMaxLasers> range{};
  std::array<uint8_t, kMaxLasers> intensity{};
  std::array<float, kMaxLasers> second_range{};
  std::array<uint8_t, kMaxLasers> second_intensity{};
};

class VelodyneEncoder final : public PacketEncoder {
 public:
  VelodyneEncoder(const SensorModel& model, const Calibration& calibration, bool dual)
      : model_(model), calibration_(calibration), facts_(velodyne::facts(model)), dual_(dual && facts_.has_dual) {
    const int columns = dual_ ? facts_.columns_dual() : facts_.columns_single();
    groups_per_packet_ = columns * facts_.groups_per_block;
    pending_.reserve(static_cast<std::size_t>(groups_per_packet_));
  }

  void add_group(const GroupReturns& group, std::vector<EncodedPacket>& out) override {
    StoredGroup g;
    g.azimuth_deg = group.azimuth_deg;
    g.time_ns = group.time_ns;
    const auto n = static_cast<std::size_t>(std::min(model_.lasers, kMaxLasers));
    for (std::size_t l = 0; l < n; ++l) {
      g.range[l] = l < group.range_m.size() ? group.range_m[l] : 0.0f;
      g.intensity[l] = l < group.intensity.size() ? group.intensity[l] : 0;
      // A single detected return is sent in both blocks of the pair (§2.1 dual return).
      g.second_range[l] = l < group.second_range_m.size() ? group.second_range_m[l] : g.range[l];
      g.second_intensity[l] = l < group.second_intensity.size() ? group.second_intensity[l] : g.intensity[l];
    }
    if (!pending_.empty()) {
      last_step_deg_ = std::fmod(g.azimuth_deg - pending_.back().azimuth_deg + 360.0f, 360.0f);
      last_step_ns_ = g.time_ns - pending_.back().time_ns;
    }
    pending_.push_back(g);
    if (static_cast<int>(pending_.size()) == groups_per_packet_) emit(out);
  }

  void finish(std::vector<EncodedPacket>& out) override {
    if (pending_.empty()) return;
    // A sensor sends only full packets: the rest of the packet is groups without returns that keep turning.
    while (static_cast<int>(pending_.size()) < groups_per_packet_) {
      StoredGroup g;
      g.azimuth_deg = std::fmod(pending_.back().azimuth_deg + last_step_deg_, 360.0f);
      g.time_ns = pending_.back().time_ns + last_step_ns_;
      pending_.push_back(g);
    }
    emit(out);
  }

  void aux_packets(int64_t time_ns, std::vector<EncodedPacket>& out) override {
    if (model_.aux_port == 0) return;
    // Position packet (§2.1): microseconds past the hour @198, PPS status @202 (2 = locked), NMEA @206.
    EncodedPacket pkt;
    pkt.payload.assign(static_cast<std::size_t>(velodyne::kPositionBytes), 0);
    const int64_t us = time_ns / 1000;
    const auto toh = static_cast<uint32_t>(((us % kHourUs) + kHourUs) % kHourUs);
    put32(pkt.payload, 198, toh);
    pkt.payload[202] = 2;
    const int64_t day_s = ((time_ns / 1'000'000'000) % 86400 + 86400) % 86400;
    char nmea[96];
    const int len = std::snprintf(nmea, sizeof nmea, "$GPRMC,%02d%02d%02d,A,0000.0000,N,00000.0000,E,0.0,0.0,010100,,,A",
                                  static_cast<int>(day_s / 3600), static_cast<int>(day_s / 60 % 60),
                                  static_cast<int>(day_s % 60));
    unsigned checksum = 0;
    for (int i = 1; i < len; ++i) checksum ^= static_cast<unsigned char>(nmea[i]);
    char tail[8];
    std::snprintf(tail, sizeof tail, "*%02X\r\n", checksum & 0xFFu);
    std::size_t at = 206;
    for (int i = 0; i < len && at < pkt.payload.size(); ++i) pkt.payload[at++] = static_cast<uint8_t>(nmea[i]);
    for (const char* c = tail; *c != 0 && at < pkt.payload.size(); ++c) pkt.payload[at++] = static_cast<uint8_t>(*c);
    pkt.time_ns = time_ns;
    pkt.port = model_.aux_port;
    out.push_back(std::move(pkt));
  }

 private:
  [[nodiscard]] uint16_t raw_distance(int laser, float range_m) const {
    if (!(range_m > 0.0f)) return 0;
    const double raw = (range_m - calibration_.laser[static_cast<std::size_t>(laser)].distance_offset_m) /
                       model_.distance_unit_m;
    return static_cast<uint16_t>(std::clamp<long>(std::lround(raw), 1, 65535));
  }

  static uint16_t raw_azimuth(float deg) {
    const long a = std::lround(static_cast<double>(deg) * 100.0);
    return static_cast<uint16_t>(((a % 36000) + 36000) % 36000);
  }

  void emit(std::vector<EncodedPacket>& out) {
    using namespace velodyne;
    EncodedPacket pkt;
    std::vector<uint8_t>& b = pkt.payload;
    b.assign(static_cast<std::size_t>(kPacketBytes), 0);
    const int gpb = facts_.groups_per_block;
    const int rpg = facts_.records_per_group;
    const int bpc = facts_.blocks_per_column;
    const bool vls = facts_.layout == Layout::kVls128;
    const int columns = dual_ ? facts_.columns_dual() : facts_.columns_single();
    const int blocks_per_col = dual_ ? (vls ? 8 : 2 * bpc) : bpc;
    for (int c = 0; c < columns; ++c) {
      const uint16_t az = raw_azimuth(pending_[static_cast<std::size_t>(c * gpb)].azimuth_deg);
      for (int j = 0; j < blocks_per_col; ++j) {
        const int block = c * blocks_per_col + j;
        // Bank and role of each block, mirroring the decoder (§2.1 dual, §2.5, §2.6).
        int bank = 0;
        int role = 0;  // 0 = strongest (or the single return), 1 = last
        switch (facts_.layout) {
          case Layout::kVlp16:
          case Layout::kSingle32:
            role = dual_ ? (j % 2 == 0 ? 1 : 0) : 0;
            break;
          case Layout::kHdl64:
            bank = j % 2;
            role = dual_ ? (j < 2 ? 0 : 1) : 0;
            break;
          case Layout::kVls128:
            bank = dual_ ? j / 2 : j;
            role = dual_ ? (j % 2 == 0 ? 1 : 0) : 0;
            break;
        }
        const auto at = static_cast<std::size_t>(kBlockBytes * block);
        put16(b, at, kBankFlags[static_cast<std::size_t>(bank)]);
        put16(b, at + 2, az);
        for (int s = 0; s < gpb; ++s) {
          const StoredGroup& g = pending_[static_cast<std::size_t>(c * gpb + s)];
          for (int k = 0; k < rpg; ++k) {
            const int laser = 32 * bank + k;
            if (laser >= model_.lasers) continue;
            const auto li = static_cast<std::size_t>(laser);
            const float range = role == 1 ? g.second_range[li] : g.range[li];
            const uint8_t intensity = role == 1 ? g.second_intensity[li] : g.intensity[li];
            const std::size_t rec = at + 4 + 3 * static_cast<std::size_t>(s * rpg + k);
            put16(b, rec, raw_distance(laser, range));
            b[rec + 2] = intensity;
          }
        }
      }
    }
    // Trailer: microseconds past the hour of the first firing, minus the model's top-of-hour offset.
    const int64_t first_ns = pending_.front().time_ns;
    const int64_t us = static_cast<int64_t>(std::llround(static_cast<double>(first_ns) / 1000.0 - facts_.packet_time_offset_us));
    put32(b, kTimestampOffset, static_cast<uint32_t>(((us % kHourUs) + kHourUs) % kHourUs));
    if (facts_.has_mode_byte) {
      b[kModeOffset] = dual_ ? kModeDual : kModeStrongest;
      b[kProductOffset] = facts_.product_id;
    }
    pkt.time_ns = first_ns;
    pkt.port = model_.data_port;
    out.push_back(std::move(pkt));
    pending_.clear();
  }

  const SensorModel& model_;
  Calibration calibration_;
  const Facts& facts_;
  bool dual_ = false;
  int groups_per_packet_ = 12;
  std::vector<StoredGroup> pending_;
  float last_step_deg_ = 0.2f;
  int64_t last_step_ns_ = 55'296;
};

}  // namespace

std::unique_ptr<PacketEncoder> make_velodyne_encoder(const SensorModel& model, const Calibration& calibration,
                                                     bool dual) {
  if (model.family != Family::kVelodyne) return nullptr;
  return std::make_unique<VelodyneEncoder>(model, calibration, dual);
}

}  // namespace drivable::drivers

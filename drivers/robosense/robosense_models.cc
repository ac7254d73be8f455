// RoboSense model tables. Every number is a fact from ../shared/specs/lidar-packets.md (section named beside
// it) or a documented choice (docs/drivers-robosense-leishen.md); no code per model.
#include <array>
#include <span>

#include "drivers/robosense/robosense.h"
#include "drivers/robosense/robosense_layout.h"

namespace drivable::drivers {
namespace {

constexpr std::array<uint8_t, 8> kIdV1 = {0x55, 0xAA, 0x05, 0x0A, 0x5A, 0xA5, 0x50, 0xA0};  // §3.2
constexpr std::array<uint8_t, 8> kIdV2 = {0x55, 0xAA, 0x05, 0x5A, 0, 0, 0, 0};              // §3.4, §3.5

// §3.2 example unit (ros_rslidar rs_lidar_16/angle.csv), degrees.
constexpr std::array<float, 16> kRs16Elevation = {-14.9994f, -12.9766f, -10.9894f, -8.975f, -6.9734f, -4.99f,
                                                  -2.9946f,  -0.9918f,  14.986f,   12.963f, 10.9756f, 8.996f,
                                                  6.9945f,   5.0113f,   2.9803f,   1.0133f};
// §3.3 example unit (ros_rslidar rs_lidar_32/angle.csv): elevation, horizontal offset (added), degrees.
constexpr std::array<float, 32> kRs32Elevation = {
    -10.2637f, 0.2972f,  -6.4063f, -0.0179f, 2.2794f,  -0.333f, 3.2973f,  -0.667f,  4.6136f,  1.6849f, 7.0176f,
    1.2972f,   10.2983f, 1.0f,     15.0167f, 0.7028f,  -25.0f,  -2.2794f, -14.638f, -2.667f,  -7.91f,  -3.0179f,
    -5.407f,   -3.2973f, -3.6492f, -1.0179f, -4.0534f, -1.333f, -4.3864f, -1.6312f, -4.6492f, -1.9821f};
constexpr std::array<float, 32> kRs32Horizontal = {
    9.1205f,  -7.1203f, 8.9109f,  -1.7781f, 9.1205f,  3.5716f,  -6.838f,  8.7856f,  9.1205f, -7.1555f, -6.7674f,
    -1.8139f, 9.0507f,  3.4859f,  -6.9439f, 8.9007f,  -6.6968f, -7.3317f, -6.6614f, -2.0f,   -6.7674f, 3.3932f,
    -6.838f,  8.806f,   -7.1908f, -7.2965f, -1.8643f, -1.8139f, 3.4932f,  3.5716f,  8.806f,  8.7308f};
// §3.3 rs_driver firing table, microseconds.
constexpr std::array<float, 32> kRs32Firing = {0.00f,  2.88f,  5.76f,  8.64f,  11.52f, 14.40f, 17.28f, 20.16f,
                                               23.04f, 25.92f, 28.80f, 31.68f, 34.56f, 37.44f, 40.32f, 44.64f,
                                               1.44f,  4.32f,  7.20f,  10.08f, 12.96f, 15.84f, 18.72f, 21.60f,
                                               24.48f, 27.36f, 30.24f, 33.12f, 36.00f, 38.88f, 41.76f, 46.08f};
// RS-Helios 32-beam: the DIFOP table of the one unit we have (robosense-helios capture, DIFOP @468/@564 read as
// 0.01 deg), as an example-unit table like §3.2/§3.3; the sensor's own DIFOP replaces it at run time.
constexpr std::array<float, 32> kHeliosElevation = {
    14.94f,  13.03f,  10.92f,  8.90f,   6.96f,   5.46f,   3.98f,   2.67f,   1.33f,   0.0f,    -1.33f,
    -2.67f,  -3.96f,  -5.23f,  -6.63f,  -8.01f,  -9.94f,  -15.97f, -12.90f, -18.98f, -21.92f, -27.87f,
    -24.96f, -30.95f, -33.89f, -37.09f, -39.95f, -43.11f, -46.10f, -49.13f, -51.90f, -53.70f};
constexpr std::array<float, 32> kHeliosHorizontal = {-4.05f, 3.61f, -4.00f, 3.58f, -3.97f, 3.56f, -3.96f, 3.55f,
                                                     -3.95f, 3.55f, -3.95f, 3.55f, -3.96f, 3.56f, -3.97f, 3.57f,
                                                     -3.99f, 3.64f, -4.02f, 3.68f, -4.17f, 3.86f, -4.24f, 3.95f,
                                                     -4.50f, 4.12f, -4.74f, 4.36f, -5.01f, 4.59f, -5.30f, 4.78f};

struct RsModelFacts {
  std::string_view id;
  std::string_view description;
  RsVariant variant;
  int lasers;
  int groups_per_packet;  // single-return firing groups per MSOP packet
  double max_range_m;
};

// §3.2-§3.6 (ranges: rs_driver's valid range; see the doc for the choices).
constexpr std::array<RsModelFacts, 6> kFacts = {{
    {"rs16", "RoboSense RS-LiDAR-16", RsVariant::kRs16, 16, 24, 230.0},
    {"rs32", "RoboSense RS-LiDAR-32", RsVariant::kRs32, 32, 12, 230.0},
    {"rs-helios", "RoboSense RS-Helios (32 beams)", RsVariant::kHelios, 32, 12, 180.0},
    {"rs-helios-16p", "RoboSense RS-Helios-16P", RsVariant::kHelios16P, 16, 24, 180.0},
    {"rs-ruby", "RoboSense RS-Ruby (RS128)", RsVariant::kRuby, 128, 3, 250.0},
    {"rs-bpearl", "RoboSense RS-Bpearl (V3; V4 detected per packet)", RsVariant::kBpearlV3, 32, 12, 150.0},
}};

std::array<RsLayout, static_cast<std::size_t>(RsVariant::kCount)> make_layouts() {
  std::array<RsLayout, static_cast<std::size_t>(RsVariant::kCount)> all{};
  auto at = [&](RsVariant v) -> RsLayout& {
    RsLayout& l = all[static_cast<std::size_t>(v)];
    l.variant = v;
    return l;
  };
  {  // §3.2 RS-LiDAR-16: 2 x 16 per block, 2.8 us between lasers, 55.5 us per sequence, 5 mm.
    RsLayout& l = at(RsVariant::kRs16);
    l.msop_id = kIdV1;
    l.sequences_per_block = 2;
    l.dual_style = RsDualStyle::kRecordHalves;
    l.group_period_us = 55.5;
    for (int k = 0; k < 16; ++k) l.firing_us[static_cast<std::size_t>(k)] = 2.8f * static_cast<float>(k);
    l.angle_format = RsAngleFormat::kRs16Pitch;
    l.vertical_offset = 1165;
    l.horizontal_offset = -1;
    l.lens_rx_m = 0.03825f;
  }
  {  // §3.3 RS-LiDAR-32: one 32-laser sequence per block, 55.52 us, 5 mm, angles in 0.001 deg.
    RsLayout& l = at(RsVariant::kRs32);
    l.msop_id = kIdV1;
    l.group_period_us = 55.52;
    for (std::size_t k = 0; k < 32; ++k) l.firing_us[k] = kRs32Firing[k];
    l.angle_format = RsAngleFormat::kSignMilli;
    l.lens_rx_m = 0.03997f;
  }
  {  // §3.4 RS-Helios (32): 4-byte id, seconds + us at 20, byte 17 selects 2.5/5 mm, 1.73 us per laser (rs_driver).
    RsLayout& l = at(RsVariant::kHelios);
    l.msop_id = kIdV2;
    l.msop_id_bytes = 4;
    l.time_format = RsTimeFormat::kSecondsMicros;
    l.resolution_byte = 17;
    l.distance_unit_m = 0.0025;
    l.group_period_us = 55.555;  // measured on the real capture: 666.66 us per 12-block packet (§3.4)
    for (int k = 0; k < 32; ++k) l.firing_us[static_cast<std::size_t>(k)] = 1.73f * static_cast<float>(k);
    l.mode_strongest = 0x04;
    l.mode_last = 0x05;
    l.lens_rx_m = 0.03498f;
    l.type_byte = 30;  // rs_driver's layout, confirmed on the real capture (§7 item 8)
  }
  {  // §3.4 RS-Helios-16P: 2 x 16 per block; second sequence 55.56 us after the first (manual; see doc).
    RsLayout& l = at(RsVariant::kHelios16P);
    l = all[static_cast<std::size_t>(RsVariant::kHelios)];
    l.variant = RsVariant::kHelios16P;
    l.sequences_per_block = 2;
    l.dual_style = RsDualStyle::kRecordHalves;
    l.group_period_us = 55.56;
    l.firing_us = {};
    for (int k = 0; k < 16; ++k) l.firing_us[static_cast<std::size_t>(k)] = 1.73f * static_cast<float>(k);
  }
  {  // §3.5 RS-Ruby: 80-byte header, 3 blocks of 388 bytes (FE, ret_id, azimuth, 128 records), 5 mm.
    RsLayout& l = at(RsVariant::kRuby);
    l.msop_id = kIdV2;
    l.msop_id_bytes = 4;
    l.header_bytes = 80;
    l.blocks = 3;
    l.block_bytes = 388;
    l.records = 128;
    l.flag0 = 0xFE;
    l.flag1 = 0x00;
    l.dual_style = RsDualStyle::kRetId;
    l.dual_first_is_strongest = false;  // Ruby Plus manual: first block of a pair = last return
    l.time_offset = 10;
    l.time_format = RsTimeFormat::kSecondsMicros;
    l.group_period_us = 55.55;
    for (int k = 0; k < 128; ++k) l.firing_us[static_cast<std::size_t>(k)] = 3.236f * static_cast<float>((k % 64) / 4);
    l.vertical_offset = 468;
    l.horizontal_offset = 852;
    l.mode_dual = 0x03;  // single-mode codes 0x01 strongest / 0x02 last: Ruby Lite manual (§7 item 11)
    l.lens_rx_m = 0.03615f;
  }
  {  // §3.6 RS-Bpearl V3: RS-16 style header, 5 mm, 55.52 us, irregular firing table (rs_driver).
    RsLayout& l = at(RsVariant::kBpearlV3);
    l.msop_id = kIdV1;
    l.group_period_us = 55.52;
    for (int k = 0; k < 32; ++k) {
      const int eighth = k / 8;
      const float base = eighth == 0 ? 0.0f : eighth == 1 ? 25.68f : eighth == 2 ? 1.28f : 26.96f;
      l.firing_us[static_cast<std::size_t>(k)] = base + 2.56f * static_cast<float>(k % 8);
    }
    l.difop_reversal_byte = 337;
    l.lens_rx_m = 0.01473f;
    l.lens_rz_m = 0.09427f;
  }
  {  // §3.6 RS-Bpearl V4 (MSOP bytes 31 = 0x03, 32 = 0x04): seconds + us, 2.5 mm, 1.667 us per laser.
    RsLayout& l = at(RsVariant::kBpearlV4);
    l = all[static_cast<std::size_t>(RsVariant::kBpearlV3)];
    l.variant = RsVariant::kBpearlV4;
    l.time_format = RsTimeFormat::kSecondsMicros;
    l.distance_unit_m = 0.0025;
    l.group_period_us = 55.56;
    for (int k = 0; k < 32; ++k) l.firing_us[static_cast<std::size_t>(k)] = 1.667f * static_cast<float>(k);
    l.mode_strongest = 0x04;
    l.mode_last = 0x05;
    l.lens_rx_m = 0.01619f;
    l.lens_rz_m = 0.09571f;
  }
  return all;
}

const std::array<RsLayout, static_cast<std::size_t>(RsVariant::kCount)>& layouts() {
  static const auto all = make_layouts();
  return all;
}

Calibration nominal_calibration(const RsModelFacts& f, const RsLayout& l) {
  Calibration c;
  c.lasers = f.lasers;
  c.optical_centre_offset_m = l.lens_rx_m;
  c.nominal = true;
  c.source = "built-in";
  for (int k = 0; k < f.lasers; ++k) {
    const auto i = static_cast<std::size_t>(k);
    LaserCalibration& laser = c.laser[i];
    laser.firing_offset_us = l.firing_us[i];
    switch (f.variant) {
      case RsVariant::kRs16: laser.elevation_deg = kRs16Elevation[i]; break;
      case RsVariant::kRs32:
        laser.elevation_deg = kRs32Elevation[i];
        laser.azimuth_offset_deg = kRs32Horizontal[i];
        break;
      case RsVariant::kHelios:
        laser.elevation_deg = kHeliosElevation[i];
        laser.azimuth_offset_deg = kHeliosHorizontal[i];
        break;
      // Helios-16P: +15 deg (channel 1 = top beam, §3.4) down to -15 deg in 2 deg steps; no offsets (choice).
      case RsVariant::kHelios16P: laser.elevation_deg = 15.0f - 2.0f * static_cast<float>(k); break;
      // Ruby: 40 deg FOV, -25 .. +15 deg, evenly spread by laser id (choice; the DIFOP replaces it).
      case RsVariant::kRuby: laser.elevation_deg = -25.0f + 40.0f * static_cast<float>(k) / 127.0f; break;
      // Bpearl: §3.6 example file, 89.5 deg down in 2.8125 deg steps, zero horizontal offsets.
      case RsVariant::kBpearlV3:
      case RsVariant::kBpearlV4: laser.elevation_deg = 89.5f - 2.8125f * static_cast<float>(k); break;
      case RsVariant::kCount: break;
    }
  }
  return c;
}

struct RsModels {
  std::array<SensorModel, kFacts.size()> models;
  std::array<const SensorModel*, kFacts.size()> pointers{};
};

RsModels make_models() {
  RsModels out;
  for (std::size_t i = 0; i < kFacts.size(); ++i) {
    const RsModelFacts& f = kFacts[i];
    const RsLayout& l = layouts()[static_cast<std::size_t>(f.variant)];
    SensorModel& m = out.models[i];
    m.id = f.id;
    m.description = f.description;
    m.family = Family::kRoboSense;
    m.variant = static_cast<int>(f.variant);
    m.lasers = f.lasers;
    m.data_port = 6699;  // §3.1
    m.aux_port = 7788;
    m.packet_bytes = kRsPacketBytes;
    m.groups_per_packet = f.groups_per_packet;
    m.group_period_us = l.group_period_us;
    m.distance_unit_m = l.distance_unit_m;
    m.max_range_m = f.max_range_m;
    m.nominal = nominal_calibration(f, l);
    out.pointers[i] = &out.models[i];
  }
  return out;
}

}  // namespace

const RsLayout& robosense_layout(RsVariant variant) noexcept {
  const auto i = static_cast<std::size_t>(variant);
  return layouts()[i < layouts().size() ? i : 0];
}

std::span<const SensorModel* const> robosense_models() {
  static const RsModels models = make_models();
  return models.pointers;
}

}  // namespace drivable::drivers

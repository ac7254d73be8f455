// Velodyne model tables. Every number is a fact from ../shared/specs/lidar-packets.md (section named beside
// it) or a choice written down in docs/drivers.md; no code per model.
#include <array>
#include <span>

#include "drivers/velodyne/velodyne.h"
#include "drivers/velodyne/velodyne_models.h"

namespace drivable::drivers {
namespace {

using velodyne::Facts;
using velodyne::Layout;

enum Variant : int { kVlp16 = 0, kVlp16Hires, kVlp32c, kHdl32e, kHdl64eS2, kHdl64eS3, kVls128, kVariants };

// §2.2 VLP16db.yaml, degrees by laser id.
constexpr std::array<float, 16> kVlp16Elevation = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
// §2.2 VLP16_hires_db.yaml.
constexpr std::array<float, 16> kVlp16HiresElevation = {-10.0f,  0.667f, -8.667f, 2.0f,   -7.333f, 3.333f,
                                                        -6.0f,   4.667f, -4.667f, 6.0f,   -3.333f, 7.333f,
                                                        -2.0f,   8.667f, -0.667f, 10.0f};
// §2.3 VeloView-VLP-32C.yaml: elevation and rot_correction (subtracted from the azimuth), degrees.
constexpr std::array<float, 32> kVlp32cElevation = {
    -25.0f,  -1.0f,   -1.667f, -15.639f, -11.31f, 0.0f,   -0.667f, -8.843f, -7.254f, 0.333f, -0.333f,
    -6.148f, -5.333f, 1.333f,  0.667f,   -4.0f,   -4.667f, 1.667f, 1.0f,    -3.667f, -3.333f, 3.333f,
    2.333f,  -2.667f, -3.0f,   7.0f,     4.667f,  -2.333f, -2.0f,  15.0f,   10.333f, -1.333f};
constexpr std::array<float, 32> kVlp32cRotCorrection = {
    -1.4f, 4.2f, -1.4f, 1.4f, -1.4f, 1.4f, -4.2f, 1.4f, -1.4f, 4.2f, -1.4f, 1.4f, -4.2f, 1.4f, -4.2f, 1.4f,
    -1.4f, 4.2f, -1.4f, 4.2f, -4.2f, 1.4f, -1.4f, 1.4f, -1.4f, 1.4f, -1.4f, 4.2f, -4.2f, 1.4f, -1.4f, 1.4f};
// §2.4 32db.yaml.
constexpr std::array<float, 32> kHdl32eElevation = {
    -30.67f, -9.33f, -29.33f, -8.0f,  -28.0f,  -6.67f, -26.67f, -5.33f, -25.33f, -4.0f, -24.0f,
    -2.67f,  -22.67f, -1.33f, -21.33f, 0.0f,   -20.0f,  1.33f,  -18.67f, 2.67f,  -17.33f, 4.0f,
    -16.0f,  5.33f,  -14.67f, 6.67f,  -13.33f, 8.0f,   -12.0f,  9.33f,  -10.67f, 10.67f};
// §2.5 HDL-64E S3 example unit (64e_s3-xiesc.yaml): one particular unit, used as the nominal table only so that
// the model decodes at all; a unit calibration is expected (Scan::nominal_calibration tells).
constexpr std::array<float, 64> kHdl64Elevation = {
    -7.23f,   -6.849f,  0.204f,   0.591f,   -6.56f,   -6.19f,   -8.563f,  -8.219f,  -5.889f,  -5.483f,  -7.943f,
    -7.552f,  -3.119f,  -2.792f,  -5.135f,  -4.809f,  -2.488f,  -2.091f,  -4.53f,   -4.157f,  -1.81f,   -1.459f,
    -3.819f,  -3.469f,  0.895f,   1.293f,   -1.143f,  -0.756f,  1.562f,   1.96f,    -0.452f,  -0.089f,  -22.358f,
    -21.976f, -11.295f, -10.754f, -21.491f, -21.064f, -24.555f, -24.147f, -20.429f, -19.892f, -23.549f, -22.966f,
    -16.274f, -15.906f, -19.247f, -18.923f, -15.385f, -14.927f, -18.429f, -17.964f, -14.291f, -13.806f, -17.368f,
    -16.801f, -10.176f, -9.744f,  -13.163f, -12.83f,  -9.3f,    -8.775f,  -12.294f, -11.913f};
constexpr std::array<float, 64> kHdl64RotCorrection = {
    -4.382f, -2.253f, 3.441f,  5.683f,  -0.055f, 2.191f,  -0.876f, 1.39f,   4.214f,  6.485f,  3.412f,
    5.676f,  -4.34f,  -2.123f, -5.133f, -2.907f, -0.107f, 2.147f,  -0.871f, 1.371f,  4.162f,  6.385f,
    3.405f,  5.613f,  -4.388f, -2.172f, -5.184f, -2.94f,  -0.11f,  2.109f,  -0.89f,  1.334f,  -7.326f,
    -3.812f, 5.073f,  8.335f,  -0.291f, 3.11f,   -1.613f, 1.818f,  6.538f,  9.944f,  5.48f,   8.903f,
    -7.112f, -3.675f, -8.521f, -4.989f, -0.39f,  3.004f,  -1.626f, 1.824f,  6.277f,  9.67f,   5.178f,
    8.521f,  -6.933f, -3.685f, -8.3f,   -4.884f, -0.342f, 2.899f,  -1.572f, 1.664f};
// §2.6 VLS128.yaml.
constexpr std::array<float, 128> kVls128Elevation = {
    -11.742f, -1.99f,  3.4f,    -5.29f,  -0.78f,  4.61f,    -4.08f,  1.31f,   -6.5f,   -1.11f,  4.28f,   -4.41f,
    0.1f,     6.48f,   -3.2f,   2.19f,   -3.86f,  1.53f,    -9.244f, -1.77f,  2.74f,   -5.95f,  -0.56f,  4.83f,
    -2.98f,   2.41f,   -6.28f,  -0.89f,  3.62f,   -5.07f,   0.32f,   7.58f,   -0.34f,  5.18f,   -3.64f,  1.75f,
    -25.0f,   -2.43f,  2.96f,   -5.73f,  0.54f,   9.7f,     -2.76f,  2.63f,   -7.65f,  -1.55f,  3.84f,   -4.85f,
    3.18f,    -5.51f,  -0.12f,  5.73f,   -4.3f,   1.09f,    -16.042f, -2.21f, 4.06f,   -4.63f,  0.76f,   15.0f,
    -3.42f,   1.97f,   -6.85f,  -1.33f,  -5.62f,  -0.23f,   5.43f,   -3.53f,  0.98f,   -19.582f, -2.32f, 3.07f,
    -4.74f,   0.65f,   11.75f,  -2.65f,  1.86f,   -7.15f,   -1.44f,  3.95f,   -2.1f,   3.29f,   -5.4f,   -0.01f,
    4.5f,     -4.19f,  1.2f,    -13.565f, -1.22f, 4.17f,    -4.52f,  0.87f,   6.08f,   -3.31f,  2.08f,   -6.65f,
    1.42f,    -10.346f, -1.88f, 3.51f,   -6.06f,  -0.67f,   4.72f,   -3.97f,  2.3f,    -6.39f,  -1.0f,   4.39f,
    -5.18f,   0.21f,   6.98f,   -3.09f,  4.98f,   -3.75f,   1.64f,   -8.352f, -2.54f,  2.85f,   -5.84f,  -0.45f,
    8.43f,    -2.87f,  2.52f,   -6.17f,  -1.66f,  3.73f,    -4.96f,  0.43f};
// §2.6: rot_correction repeats every 8 lasers.
constexpr std::array<float, 8> kVls128RotCorrection = {-6.354f, -4.548f, -2.732f, -0.911f,
                                                       0.911f,  2.732f,  4.548f,  6.354f};

// Firing time of a laser after the start of its group, microseconds.
float firing_us(Variant v, int laser) {
  switch (v) {
    case kVlp16:
    case kVlp16Hires: return 2.304f * static_cast<float>(laser);             // §2.2
    case kVlp32c: return 2.304f * static_cast<float>(laser / 2);             // §2.3, lasers fire in pairs
    case kHdl32e: return 1.152f * static_cast<float>(laser);                 // §2.4
    case kHdl64eS2: {                                                        // §2.5 valgur S2
      constexpr std::array<float, 4> kSub = {0.0f, 1.26f, 2.46f, 3.66f};
      const int k = laser % 32;
      return 6.0f * static_cast<float>(k / 4) + kSub[static_cast<std::size_t>(k % 4)];
    }
    case kHdl64eS3: {                                                        // §2.5 valgur S3
      constexpr std::array<float, 4> kSub = {0.0f, 1.3f, 2.5f, 3.7f};
      const int k = laser % 32;
      return 7.2f * static_cast<float>(k / 4) + kSub[static_cast<std::size_t>(k % 4)];
    }
    case kVls128: return 2.665f * static_cast<float>(laser / 8 + laser / 64);  // §2.6 ROS: one maintenance slot
    case kVariants: break;
  }
  return 0.0f;
}

Calibration nominal_table(Variant v, std::span<const float> elevation, std::span<const float> rot_correction) {
  Calibration c;
  c.lasers = static_cast<int>(elevation.size());
  for (std::size_t i = 0; i < elevation.size(); ++i) {
    LaserCalibration& l = c.laser[i];
    l.elevation_deg = elevation[i];
    // Calibration offsets are added to the azimuth; Velodyne's rot_correction is subtracted (§2.1 step 1).
    if (!rot_correction.empty()) l.azimuth_offset_deg = -rot_correction[i % rot_correction.size()];
    l.firing_offset_us = firing_us(v, static_cast<int>(i));
  }
  c.nominal = true;
  c.source = "built-in";
  return c;
}

struct Entry {
  SensorModel model;
  Facts facts;
};

std::array<Entry, kVariants> make_entries() {
  std::array<Entry, kVariants> e{};
  auto base = [](std::string_view id, std::string_view desc, Variant v, int lasers, double unit, double max_range,
                 uint16_t aux) {
    SensorModel m;
    m.id = id;
    m.description = desc;
    m.family = Family::kVelodyne;
    m.variant = v;
    m.lasers = lasers;
    m.data_port = 2368;  // §1
    m.aux_port = aux;    // §1 position packets on 8308; HDL-64E position port unconfirmed (§7)
    m.packet_bytes = velodyne::kPacketBytes;
    m.distance_unit_m = unit;
    m.max_range_m = max_range;
    return m;
  };
  // §2.2: 2 sequences of 55.296 us per block, 24 groups per packet, 2 mm.
  Facts vlp16{Layout::kVlp16, 1, 2, 16, 55.296, 0.0, 0x22, 0, true, true};
  e[kVlp16] = {base("vlp16", "Velodyne VLP-16 / Puck LITE", kVlp16, 16, 0.002, 100.0, 8308), vlp16};
  e[kVlp16].model.nominal = nominal_table(kVlp16, kVlp16Elevation, {});
  Facts hires = vlp16;
  hires.product_id = 0x24;
  e[kVlp16Hires] = {base("vlp16-hires", "Velodyne Puck Hi-Res", kVlp16Hires, 16, 0.002, 100.0, 8308), hires};
  e[kVlp16Hires].model.nominal = nominal_table(kVlp16Hires, kVlp16HiresElevation, {});
  // §2.3: one 32-laser sequence of 55.296 us per block, 4 mm.
  e[kVlp32c] = {base("vlp32c", "Velodyne VLP-32C", kVlp32c, 32, 0.004, 200.0, 8308),
                Facts{Layout::kSingle32, 1, 1, 32, 55.296, 0.0, 0x28, 0, true, true}};
  e[kVlp32c].model.nominal = nominal_table(kVlp32c, kVlp32cElevation, kVlp32cRotCorrection);
  // §2.4: 46.08 us per block, 2 mm.
  e[kHdl32e] = {base("hdl32e", "Velodyne HDL-32E", kHdl32e, 32, 0.002, 100.0, 8308),
                Facts{Layout::kSingle32, 1, 1, 32, 46.08, 0.0, 0x21, 0, true, true}};
  e[kHdl32e].model.nominal = nominal_table(kHdl32e, kHdl32eElevation, {});
  // §2.5: upper+lower block pair = one firing; S2 48 us, S3 57.6 us (valgur timing); S3 only has dual return.
  e[kHdl64eS2] = {base("hdl64e-s2", "Velodyne HDL-64E S2/S2.1", kHdl64eS2, 64, 0.002, 120.0, 0),
                  Facts{Layout::kHdl64, 2, 1, 32, 48.0, 0.0, 0, 0, false, false}};
  e[kHdl64eS2].model.nominal = nominal_table(kHdl64eS2, kHdl64Elevation, kHdl64RotCorrection);
  e[kHdl64eS3] = {base("hdl64e-s3", "Velodyne HDL-64E S3", kHdl64eS3, 64, 0.002, 120.0, 0),
                  Facts{Layout::kHdl64, 2, 1, 32, 57.6, 0.0, 0, 0, false, true}};
  e[kHdl64eS3].model.nominal = nominal_table(kHdl64eS3, kHdl64Elevation, kHdl64RotCorrection);
  // §2.6: four banks, 3 sequences per packet, sequence period 55.28 us as measured on the real capture
  // (the ROS 53.3 us drifts behind it), top of hour 8.7 us after the first firing (ROS/nebula), 4 mm;
  // product id 0xA1 as sent by the real unit, 0x63 as the manual's table says (§7 item 1).
  e[kVls128] = {base("vls128", "Velodyne VLS-128 (Alpha Prime)", kVls128, 128, 0.004, 245.0, 8308),
                Facts{Layout::kVls128, 4, 1, 32, 55.28, -8.7, 0xA1, 0x63, true, true}};
  e[kVls128].model.nominal = nominal_table(kVls128, kVls128Elevation, kVls128RotCorrection);
  for (auto& entry : e) {
    const int columns = entry.facts.columns_single();
    entry.model.groups_per_packet = columns * entry.facts.groups_per_block;
    entry.model.group_period_us = entry.facts.group_period_us;
  }
  return e;
}

const std::array<Entry, kVariants>& entries() {
  static const std::array<Entry, kVariants> kEntries = make_entries();
  return kEntries;
}

}  // namespace

namespace velodyne {

const Facts& facts(const SensorModel& model) noexcept {
  const int v = model.variant >= 0 && model.variant < kVariants ? model.variant : 0;
  return entries()[static_cast<std::size_t>(v)].facts;
}

bool is_velodyne_product_id(uint8_t id) noexcept {
  // §2.1 factory-byte table plus 0x63 (VLS-128 in the manual's table).
  switch (id) {
    case 0x21: case 0x22: case 0x23: case 0x24: case 0x28: case 0x31: case 0xA1: case 0x63: return true;
    default: return false;
  }
}

}  // namespace velodyne

std::span<const SensorModel* const> velodyne_models() {
  static const std::array<const SensorModel*, kVariants> kModels = [] {
    std::array<const SensorModel*, kVariants> m{};
    for (std::size_t i = 0; i < m.size(); ++i) m[i] = &entries()[i].model;
    return m;
  }();
  return kModels;
}

}  // namespace drivable::drivers

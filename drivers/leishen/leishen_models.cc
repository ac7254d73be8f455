// Leishen model tables; every number is a fact from ../shared/specs/lidar-packets.md §4 (section beside it)
// or a documented choice (docs/drivers-robosense-leishen.md).
#include <array>
#include <span>

#include "drivers/leishen/leishen.h"
#include "drivers/leishen/leishen_layout.h"

namespace drivable::drivers {
namespace {

// §4.6 vertical tables by laser id, degrees.
constexpr std::array<float, 16> kC16V4 = {-16, 0, -14, 2, -12, 4, -10, 6, -8, 8, -6, 10, -4, 12, -2, 14};
constexpr std::array<float, 16> kC16V3 = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
constexpr std::array<float, 32> kC32V4 = {-16, -8, 0, 8,  -15, -7, 1, 9,  -14, -6, 2, 10, -13, -5, 3, 11,
                                          -12, -4, 4, 12, -11, -3, 5, 13, -10, -2, 6, 14, -9,  -1, 7, 15};
constexpr std::array<float, 32> kC32V3 = {-16, 0, -15, 1, -14, 2,  -13, 3,  -12, 4,  -11, 5,  -10, 6,  -9, 7,
                                          -8,  8, -7,  9, -6,  10, -5,  11, -4,  12, -3,  13, -2,  14, -1, 15};
constexpr std::array<float, 32> kC32W = {-54,    -31, -8,  2.66f, -51.5f, -28, -6.66f, 4,      -49,   -25, -5.33f,
                                         5.5f,   -46, -22, -4,    7,      -43, -18.5f, -2.66f, 9,     -40, -15,
                                         -1.33f, 11,  -37, -12,   0,      13,  -34,    -10,    1.33f, 15};

struct LsModelFacts {
  std::string_view id;
  std::string_view description;
  LsVariant variant;
  int lasers;
  double distance_unit_m;
  double max_range_m;
};

// §4.1 units: C16 V3.0 2.5 mm, C32 V3.0 4 mm (the driver default; unconfirmed), V4.0 4 mm.
constexpr std::array<LsModelFacts, 5> kFacts = {{
    {"c16-v3", "Leishen C16 (protocol V3.0)", LsVariant::kC16V3, 16, 0.0025, 150.0},
    {"c16-v4", "Leishen C16 (protocol V4.0)", LsVariant::kC16V4, 16, 0.004, 200.0},
    {"c32-v3", "Leishen C32 (protocol V3.0)", LsVariant::kC32V3, 32, 0.004, 200.0},
    {"c32-v4", "Leishen C32 (protocol V4.0)", LsVariant::kC32V4, 32, 0.004, 200.0},
    {"c32w", "Leishen C32W (protocol V4.0, model byte 0x46)", LsVariant::kC32W, 32, 0.004, 200.0},
}};

std::array<LsLayout, static_cast<std::size_t>(LsVariant::kCount)> make_layouts() {
  std::array<LsLayout, static_cast<std::size_t>(LsVariant::kCount)> all{};
  auto set = [&](LsVariant v, bool v4, int sequences, uint8_t model_byte, float r, float theta0) -> LsLayout& {
    LsLayout& l = all[static_cast<std::size_t>(v)];
    l.variant = v;
    l.v4 = v4;
    l.packet_bytes = v4 ? 1212 : 1206;
    l.sequences_per_block = sequences;
    l.return_mode_offset = v4 ? 1210 : 1204;
    l.model_offset = v4 ? 1211 : 1205;
    l.model_byte = model_byte;
    l.lens_r_m = r;
    l.lens_theta0_deg = theta0;
    return l;
  };
  // Optical-centre constants (R, theta0), §4.5.
  LsLayout& c16v3 = set(LsVariant::kC16V3, false, 2, 0x10, 0.0431f, 14.68f);
  c16v3.difop_angles = true;
  c16v3.difop_tolerance_deg = 1.5f;
  LsLayout& c32v3 = set(LsVariant::kC32V3, false, 1, 0x20, 0.0494f, 12.98f);
  c32v3.difop_angles = true;
  c32v3.difop_tolerance_deg = 3.0f;
  c32v3.difop_c32_order = true;
  set(LsVariant::kC16V4, true, 2, 0x10, 0.0361f, 20.25f);
  set(LsVariant::kC32V4, true, 1, 0x20, 0.0361f, 20.25f);
  set(LsVariant::kC32W, true, 1, 0x46, 0.03416f, 20.25f);
  return all;
}

const std::array<LsLayout, static_cast<std::size_t>(LsVariant::kCount)>& layouts() {
  static const auto all = make_layouts();
  return all;
}

float elevation_of(LsVariant v, std::size_t laser) {
  switch (v) {
    case LsVariant::kC16V3: return kC16V3[laser];
    case LsVariant::kC16V4: return kC16V4[laser];
    case LsVariant::kC32V3: return kC32V3[laser];
    case LsVariant::kC32V4: return kC32V4[laser];
    case LsVariant::kC32W: return kC32W[laser];
    case LsVariant::kCount: break;
  }
  return 0.0f;
}

Calibration nominal_calibration(const LsModelFacts& f, const LsLayout& l) {
  Calibration c;
  c.lasers = f.lasers;
  c.optical_centre_offset_m = 0.0f;  // Leishen's offset is (R, theta0), kept in LsLayout
  c.nominal = true;
  c.source = "built-in";
  const int per_sequence = kLsRecords / l.sequences_per_block;
  for (int k = 0; k < f.lasers; ++k) {
    const auto i = static_cast<std::size_t>(k);
    c.laser[i].elevation_deg = elevation_of(f.variant, i);
    // Records spread evenly over the sequence, as the vendor drivers interpolate (§4.3, §4.4).
    c.laser[i].firing_offset_us = static_cast<float>(l.group_period_us / per_sequence * k);
  }
  if (f.variant == LsVariant::kC32W) {
    // §4.3: +3.89 deg on records k mod 32 in {6, 7, 14, 15, 22, 23, 29, 30}; C32W has one laser per record.
    for (const int k : {6, 7, 14, 15, 22, 23, 29, 30}) c.laser[static_cast<std::size_t>(k)].azimuth_offset_deg = 3.89f;
  }
  return c;
}

struct LsModels {
  std::array<SensorModel, kFacts.size()> models;
  std::array<const SensorModel*, kFacts.size()> pointers{};
};

LsModels make_models() {
  LsModels out;
  for (std::size_t i = 0; i < kFacts.size(); ++i) {
    const LsModelFacts& f = kFacts[i];
    const LsLayout& l = layouts()[static_cast<std::size_t>(f.variant)];
    SensorModel& m = out.models[i];
    m.id = f.id;
    m.description = f.description;
    m.family = Family::kLeishen;
    m.variant = static_cast<int>(f.variant);
    m.lasers = f.lasers;
    m.data_port = 2368;  // §4.2
    m.aux_port = 2369;
    m.packet_bytes = static_cast<uint16_t>(l.packet_bytes);
    m.groups_per_packet = kLsBlocks * l.sequences_per_block;
    m.group_period_us = l.group_period_us;
    m.distance_unit_m = f.distance_unit_m;
    m.max_range_m = f.max_range_m;
    m.nominal = nominal_calibration(f, l);
    out.pointers[i] = &out.models[i];
  }
  return out;
}

}  // namespace

const LsLayout& leishen_layout(LsVariant variant) noexcept {
  const auto i = static_cast<std::size_t>(variant);
  return layouts()[i < layouts().size() ? i : 0];
}

std::span<const SensorModel* const> leishen_models() {
  static const LsModels models = make_models();
  return models.pointers;
}

}  // namespace drivable::drivers

// The one decoder loop of the Velodyne family: validation, firing columns, per-laser calibration, time.
// Facts from ../shared/specs/lidar-packets.md §2 (named beside each step); choices in docs/drivers.md.
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>

#include "drivers/common/scan_assembler.h"
#include "drivers/velodyne/velodyne.h"
#include "drivers/velodyne/velodyne_models.h"

namespace drivable::drivers {
namespace {

using velodyne::Facts;
using velodyne::Layout;

constexpr int kCentiTurn = 36000;
// Largest believable step between two firing columns, 0.01 degrees: a VLP-16 block at 1200 rpm is 0.8 degrees.
// Larger steps (a FOV-limited stream's blind zone, §2.3, or loss) fall back to the last good step.
constexpr int kMaxColumnStepCenti = 200;
constexpr int kResyncAfter = 8;                    // consecutive out-of-order packets before we follow them
constexpr int64_t kHourUs = 3'600'000'000LL;       // the timestamp counts microseconds past the hour (§2.1)
constexpr int64_t kHourNs = kHourUs * 1000;
constexpr int64_t kTimeJumpUs = 1'000'000;         // a step of more than one second is a jump
constexpr float kDegToRad = static_cast<float>(std::numbers::pi / 180.0);
// HDL-64E two-point correction reference distances, metres (§2.1 step 6).
constexpr float kNearX = 2.4f, kNearY = 1.93f, kFar = 25.04f;

inline uint16_t u16(const uint8_t* p) noexcept { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
inline uint32_t u32(const uint8_t* p) noexcept {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}

inline int bank_of(uint16_t flag) noexcept {
  switch (flag) {
    case velodyne::kBank0: return 0;
    case velodyne::kBank1: return 1;
    case velodyne::kBank2: return 2;
    case velodyne::kBank3: return 3;
    default: return -1;
  }
}

inline float wrap_deg(float a) noexcept {
  if (a >= 360.0f) a -= 360.0f;
  if (a < 0.0f) a += 360.0f;
  return a >= 360.0f ? 0.0f : a;
}

// Per-laser terms computed once from the calibration.
struct LaserTerms {
  float cos_elev = 1.0f, sin_elev = 0.0f;
  float cos_off = 1.0f, sin_off = 0.0f;  // of azimuth_offset_deg (added)
  float offset_deg = 0.0f;
  float dist_offset = 0.0f, vert = 0.0f, horiz = 0.0f;
  float dist_x = 0.0f, dist_y = 0.0f;
  bool two_point = false;
  float frac = 0.0f;      // firing offset / column period: share of the column's azimuth step
  int64_t firing_ns = 0;
};

class VelodyneDecoder final : public Decoder {
 public:
  VelodyneDecoder(const SensorModel& model, const Calibration& calibration, const DecoderOptions& options)
      : model_(model), calibration_(calibration), options_(options), facts_(velodyne::facts(model)) {
    lsb_ = static_cast<float>(model.distance_unit_m);
    min_range_ = options.min_range_m;
    max_range_ = static_cast<float>(model.max_range_m);
    column_period_us_ = facts_.column_period_us();
    const int lasers = std::min(calibration.lasers, kMaxLasers);
    for (int i = 0; i < lasers; ++i) {
      const LaserCalibration& c = calibration.laser[static_cast<std::size_t>(i)];
      LaserTerms& t = terms_[static_cast<std::size_t>(i)];
      const double elev = c.elevation_deg * std::numbers::pi / 180.0;
      const double off = c.azimuth_offset_deg * std::numbers::pi / 180.0;
      t.cos_elev = static_cast<float>(std::cos(elev));
      t.sin_elev = static_cast<float>(std::sin(elev));
      t.cos_off = static_cast<float>(std::cos(off));
      t.sin_off = static_cast<float>(std::sin(off));
      t.offset_deg = c.azimuth_offset_deg;
      t.dist_offset = c.distance_offset_m;
      t.vert = c.vert_offset_m;
      t.horiz = c.horiz_offset_m;
      t.dist_x = c.dist_correction_x_m;
      t.dist_y = c.dist_correction_y_m;
      t.two_point = c.two_point;
      t.frac = static_cast<float>(c.firing_offset_us / column_period_us_);
      t.firing_ns = std::llround(static_cast<double>(c.firing_offset_us) * 1000.0);
    }
    lasers_ = lasers;
    // Until a packet shows the step: the column step at 600 rpm.
    last_delta_ = static_cast<int>(std::lround(column_period_us_ * 360.0 / 100000.0 * 100.0));
    packet_time_offset_ns_ = std::llround(facts_.packet_time_offset_us * 1000.0);
  }

  PacketError decode(std::span<const uint8_t> payload, int64_t host_time_ns, ScanAssembler& out) noexcept override;
  PacketError decode_aux(std::span<const uint8_t> payload, int64_t host_time_ns) noexcept override {
    (void)host_time_ns;
    if (payload.size() < static_cast<std::size_t>(velodyne::kPositionBytes)) return reject(PacketError::kTruncated);
    if (payload.size() != static_cast<std::size_t>(velodyne::kPositionBytes)) return reject(PacketError::kWrongModel);
    ++counters_.aux_packets;
    return PacketError::kNone;
  }
  [[nodiscard]] const SensorModel& model() const noexcept override { return model_; }
  [[nodiscard]] const Calibration& calibration() const noexcept override { return calibration_; }
  [[nodiscard]] const DecodeCounters& counters() const noexcept override { return counters_; }
  [[nodiscard]] ReturnMode return_mode() const noexcept override { return mode_; }

 private:
  PacketError reject(PacketError e) noexcept {
    ++counters_.rejected[static_cast<std::size_t>(e)];
    return e;
  }
  PacketError check_flags(const std::array<uint16_t, velodyne::kBlocks>& flag, int used_blocks) const noexcept;

  // Column context for emit(): azimuth of the column (radians, sin/cos) and its step.
  struct Column {
    float sin_a = 0.0f, cos_a = 1.0f;
    float az_deg = 0.0f;
    float delta_deg = 0.0f;
    float delta_rad = 0.0f;
  };
  // Appends the return to batch_; flush_batch() hands the group's returns to the assembler at once.
  inline void emit(const Column& col, float sub_frac, int64_t group_ns, int laser, uint16_t raw, uint8_t intensity,
                   uint8_t layer, uint8_t return_index, ScanAssembler& out) noexcept;
  inline void flush_batch(ScanAssembler& out) noexcept;

  const SensorModel& model_;
  Calibration calibration_;
  DecoderOptions options_;
  const Facts& facts_;
  std::array<LaserTerms, kMaxLasers> terms_{};
  int lasers_ = 0;
  float lsb_ = 0.002f;
  float min_range_ = 0.3f;
  float max_range_ = 100.0f;
  double column_period_us_ = 55.296;
  int64_t packet_time_offset_ns_ = 0;
  DecodeCounters counters_;
  ReturnMode mode_ = ReturnMode::kUnknown;

  bool have_prev_ = false;
  uint16_t prev_az_ = 0;        // first block azimuth of the last accepted packet, 0.01 degrees
  uint16_t prev_last_col_az_ = 0;
  uint32_t prev_toh_ = 0;
  int last_delta_ = 20;         // last good column step, 0.01 degrees
  int out_of_order_run_ = 0;

  // Dual return: both returns of each laser of one firing group, by role (0 = strongest, 1 = last).
  std::array<std::array<uint16_t, kMaxLasers>, 2> dual_raw_{};
  std::array<std::array<uint8_t, kMaxLasers>, 2> dual_intensity_{};
  // The returns of one firing group (at most two per laser).
  std::array<Return, 2 * kMaxLasers> batch_{};
  std::size_t batch_size_ = 0;
};

PacketError VelodyneDecoder::check_flags(const std::array<uint16_t, velodyne::kBlocks>& flag,
                                         int used_blocks) const noexcept {
  bool all_bank0 = true;
  for (int b = 0; b < used_blocks; ++b) {
    const uint16_t f = flag[static_cast<std::size_t>(b)];
    const int bank = bank_of(f);
    if (bank < 0) return PacketError::kBadBlockFlag;
    all_bank0 = all_bank0 && bank == 0;
    switch (facts_.layout) {
      case Layout::kVlp16:
      case Layout::kSingle32:
        if (bank != 0) return PacketError::kWrongModel;  // a multi-bank (HDL-64E / VLS-128) packet
        break;
      case Layout::kHdl64:
        if (bank != (b % 2)) return bank > 1 ? PacketError::kWrongModel : PacketError::kBadBlockFlag;
        break;
      case Layout::kVls128: break;
    }
  }
  if (facts_.layout != Layout::kVlp16 && facts_.layout != Layout::kSingle32 && all_bank0) {
    return PacketError::kWrongModel;  // a single-bank packet on a multi-bank model
  }
  return PacketError::kNone;
}

[[gnu::always_inline]] inline void VelodyneDecoder::emit(const Column& col, float sub_frac, int64_t group_ns, int laser, uint16_t raw,
                                  uint8_t intensity, uint8_t layer, uint8_t return_index,
                                  ScanAssembler& out) noexcept {
  const LaserTerms& t = terms_[static_cast<std::size_t>(laser)];
  const float d = static_cast<float>(raw) * lsb_ + t.dist_offset;  // §2.1 step 2
  if (d < min_range_ || d > max_range_) {
    ++counters_.out_of_range;
    return;
  }
  // Azimuth of this firing: column azimuth + its share of the column step (§2.2-§2.6 interpolation), then the
  // laser's offset (§2.1 step 1). sin/cos from the column's by a short series (the share is below 2 degrees).
  const float share = sub_frac + t.frac;
  const float dl = col.delta_rad * share;
  const float dl2 = dl * dl;
  const float cd = 1.0f - dl2 * (0.5f - dl2 * (1.0f / 24.0f));
  const float sd = dl * (1.0f - dl2 * (1.0f / 6.0f));
  const float sx = col.sin_a * cd + col.cos_a * sd;
  const float cx = col.cos_a * cd - col.sin_a * sd;
  const float sa = sx * t.cos_off + cx * t.sin_off;
  const float ca = cx * t.cos_off - sx * t.sin_off;

  // Velodyne native frame (X right, Y forward), §2.1 steps 3-6, then REP-103: x = Y, y = -X (§2.1, §5.3).
  float nx, ny, nz;
  if (!t.two_point) {
    const float xy = d * t.cos_elev - t.vert * t.sin_elev;
    nx = xy * sa - t.horiz * ca;
    ny = xy * ca + t.horiz * sa;
    nz = d * t.sin_elev + t.vert * t.cos_elev;
  } else {
    const float xy = d * t.cos_elev - t.vert * t.sin_elev;
    const float xx = std::fabs(xy * sa - t.horiz * ca);
    const float yy = std::fabs(xy * ca + t.horiz * sa);
    const float corr_x = (t.dist_offset - t.dist_x) * (xx - kNearX) / (kFar - kNearX) + t.dist_x - t.dist_offset;
    const float corr_y = (t.dist_offset - t.dist_y) * (yy - kNearY) / (kFar - kNearY) + t.dist_y - t.dist_offset;
    const float dx = d + corr_x;
    const float dy = d + corr_y;
    nx = (dx * t.cos_elev - t.vert * t.sin_elev) * sa - t.horiz * ca;
    ny = (dy * t.cos_elev - t.vert * t.sin_elev) * ca + t.horiz * sa;
    nz = dy * t.sin_elev + t.vert * t.cos_elev;
  }
  Return& r = batch_[batch_size_++];
  r.azimuth_deg = wrap_deg(col.az_deg + col.delta_deg * share + t.offset_deg);
  r.range_m = d;
  r.x = ny;
  r.y = -nx;
  r.z = nz;
  r.time_ns = group_ns + t.firing_ns;
  r.laser = static_cast<uint16_t>(laser);
  r.intensity = intensity;
  r.layer = layer;
  r.return_index = return_index;
  ++counters_.points;
  (void)out;
}

inline void VelodyneDecoder::flush_batch(ScanAssembler& out) noexcept {
  out.add(std::span<const Return>(batch_.data(), batch_size_));
  batch_size_ = 0;
}

PacketError VelodyneDecoder::decode(std::span<const uint8_t> payload, int64_t host_time_ns,
                                    ScanAssembler& out) noexcept {
  using namespace velodyne;
  if (payload.size() < static_cast<std::size_t>(kPacketBytes)) return reject(PacketError::kTruncated);
  if (payload.size() != static_cast<std::size_t>(kPacketBytes)) return reject(PacketError::kWrongModel);
  const uint8_t* p = payload.data();

  std::array<uint16_t, kBlocks> flag{};
  std::array<uint16_t, kBlocks> az{};
  for (int b = 0; b < kBlocks; ++b) {
    flag[static_cast<std::size_t>(b)] = u16(p + kBlockBytes * b);
    az[static_cast<std::size_t>(b)] = u16(p + kBlockBytes * b + 2);
  }
  const int bpc = facts_.blocks_per_column;

  // Return mode (§2.1, §2.2 dual detection; HDL-64E has a status stream there instead, §2.5).
  const uint8_t mode_byte = p[kModeOffset];
  const uint8_t product = p[kProductOffset];
  bool dual = false;
  bool last = false;
  if (facts_.has_mode_byte) {
    if (mode_byte == kModeDual) {
      dual = true;
    } else if (mode_byte == kModeStrongest || mode_byte == kModeLast) {
      last = mode_byte == kModeLast;
    } else if (mode_byte == 0) {
      dual = az[0] == az[static_cast<std::size_t>(bpc)];  // firmware without the mode byte
    } else {
      return reject(PacketError::kWrongModel);  // triple / confidence modes or another vendor's byte
    }
    if (product != 0 && product != facts_.product_id && product != facts_.product_id_alt) {
      // Real VLP-16 units send the HDL-32E id (MANIFEST caveats): a warning, unless it is no Velodyne id at all.
      if (!is_velodyne_product_id(product)) return reject(PacketError::kWrongModel);
      ++counters_.model_byte_mismatch;
    }
  } else {
    dual = facts_.has_dual && az[0] == az[2];  // §2.2: HDL-64E dual shows as block 0 azimuth == block 2
  }
  const bool vls = facts_.layout == Layout::kVls128;
  const int used_blocks = dual && vls ? 8 : kBlocks;  // VLS-128 dual: last 4 blocks are padding (§2.6)
  if (const PacketError e = check_flags(flag, used_blocks); e != PacketError::kNone) return reject(e);
  for (int b = 0; b < used_blocks; ++b) {
    if (az[static_cast<std::size_t>(b)] > kCentiTurn) return reject(PacketError::kBadAzimuth);
    if (az[static_cast<std::size_t>(b)] == kCentiTurn) az[static_cast<std::size_t>(b)] = 0;  // 36000 means 0 (§2.1)
  }

  // Duplicates and out-of-order packets, judged by the first azimuth and the sensor clock.
  const uint32_t toh = u32(p + kTimestampOffset);
  int64_t toh_diff = 0;
  if (have_prev_) {
    toh_diff = static_cast<int64_t>(toh) - static_cast<int64_t>(prev_toh_);
    if (toh_diff < -kHourUs / 2) toh_diff += kHourUs;
    if (toh_diff > kHourUs / 2) toh_diff -= kHourUs;
    if (az[0] == prev_az_ && toh == prev_toh_) return reject(PacketError::kDuplicate);
    const int forward = (az[0] - prev_az_ + kCentiTurn) % kCentiTurn;
    if (forward > kCentiTurn / 2 && toh_diff < 0) {
      if (++out_of_order_run_ < kResyncAfter) return reject(PacketError::kOutOfOrder);
    }
    if (toh_diff == 0) {
      ++counters_.time_stalls;
    } else if (toh_diff < 0 || toh_diff > kTimeJumpUs) {
      ++counters_.time_jumps;
    }
  }
  out_of_order_run_ = 0;
  const bool toh_valid = static_cast<int64_t>(toh) < kHourUs;
  if (!toh_valid) ++counters_.time_jumps;

  // Packet time: host receive time, or the sensor's microseconds past the hour placed in the hour of the host
  // clock nearest to it (§2.1 "Time stamps": ROS/valgur rule).
  int64_t packet_ns = host_time_ns;
  if (options_.sensor_time && toh_valid) {
    const int64_t hour_start = (host_time_ns >= 0 ? host_time_ns / kHourNs : (host_time_ns - kHourNs + 1) / kHourNs) * kHourNs;
    int64_t t = hour_start + static_cast<int64_t>(toh) * 1000;
    if (t - host_time_ns > kHourNs / 2) t -= kHourNs;
    if (host_time_ns - t > kHourNs / 2) t += kHourNs;
    packet_ns = t + packet_time_offset_ns_;
  }

  mode_ = dual ? ReturnMode::kDual : (last ? ReturnMode::kLast : ReturnMode::kStrongest);
  const int columns = dual ? facts_.columns_dual() : facts_.columns_single();
  const int blocks_per_col = dual ? (vls ? 8 : 2 * bpc) : bpc;

  // Column azimuths and steps, 0.01 degrees; the last column reuses the step before it (§2.2), a packet with a
  // single column the step from the previous packet.
  std::array<int, kBlocks> col_az{};
  std::array<int, kBlocks> col_delta{};
  for (int c = 0; c < columns; ++c) col_az[static_cast<std::size_t>(c)] = az[static_cast<std::size_t>(c * blocks_per_col)];
  auto plausible = [](int d) { return d > 0 && d <= kMaxColumnStepCenti; };
  for (int c = 0; c < columns; ++c) {
    int d = -1;
    if (c + 1 < columns) {
      d = (col_az[static_cast<std::size_t>(c + 1)] - col_az[static_cast<std::size_t>(c)] + kCentiTurn) % kCentiTurn;
    } else if (columns > 1) {
      d = col_delta[static_cast<std::size_t>(c - 1)];
    } else if (have_prev_) {
      d = (col_az[0] - prev_last_col_az_ + kCentiTurn) % kCentiTurn;
    }
    if (plausible(d)) {
      last_delta_ = d;
    } else {
      d = last_delta_;
    }
    col_delta[static_cast<std::size_t>(c)] = d;
  }
  have_prev_ = true;
  prev_az_ = az[0];
  prev_toh_ = toh;
  prev_last_col_az_ = static_cast<uint16_t>(col_az[static_cast<std::size_t>(columns - 1)]);
  ++counters_.data_packets;

  const int gpb = facts_.groups_per_block;
  const int rpg = facts_.records_per_group;
  const double group_us = facts_.group_period_us;
  const bool prefer_last = options_.prefer_last;
  for (int c = 0; c < columns; ++c) {
    Column col;
    const int a = col_az[static_cast<std::size_t>(c)];
    const double a_rad = a * (std::numbers::pi / 18000.0);
    col.sin_a = static_cast<float>(std::sin(a_rad));
    col.cos_a = static_cast<float>(std::cos(a_rad));
    col.az_deg = static_cast<float>(a) * 0.01f;
    col.delta_deg = static_cast<float>(col_delta[static_cast<std::size_t>(c)]) * 0.01f;
    col.delta_rad = col.delta_deg * kDegToRad;
    const int first_block = c * blocks_per_col;
    for (int s = 0; s < gpb; ++s) {
      const auto sub_frac = static_cast<float>(s * group_us / column_period_us_);
      const int64_t group_ns = packet_ns + std::llround((c * column_period_us_ + s * group_us) * 1000.0);
      out.begin_group(wrap_deg(col.az_deg + col.delta_deg * sub_frac), group_ns);
      if (!dual) {
        const uint8_t return_index = last ? 1 : 0;
        for (int b = first_block; b < first_block + blocks_per_col; ++b) {
          const int bank_base = 32 * bank_of(flag[static_cast<std::size_t>(b)]);
          const uint8_t* rec = p + kBlockBytes * b + 4 + 3 * (s * rpg);
          for (int k = 0; k < rpg; ++k, rec += 3) {
            const uint16_t raw = u16(rec);
            if (raw == 0) continue;  // no return (§5.4)
            const int laser = bank_base + k;
            if (laser >= lasers_) continue;
            emit(col, sub_frac, group_ns, laser, raw, rec[2], 0, return_index, out);
          }
        }
        flush_batch(out);
        continue;
      }
      // Dual: gather both returns of each laser, then choose the layers (§2.1 dual, §2.5, §2.6 block roles).
      for (int l = 0; l < lasers_; ++l) {
        dual_raw_[0][static_cast<std::size_t>(l)] = 0;
        dual_raw_[1][static_cast<std::size_t>(l)] = 0;
      }
      for (int j = 0; j < blocks_per_col; ++j) {
        const int b = first_block + j;
        // HDL-64E: (upper, lower) strongest then (upper, lower) last; VLP/HDL-32E pairs and VLS-128: even block
        // last, odd strongest.
        const int role = facts_.layout == Layout::kHdl64 ? (j < 2 ? 0 : 1) : (j % 2 == 0 ? 1 : 0);
        const int bank_base = 32 * bank_of(flag[static_cast<std::size_t>(b)]);
        const uint8_t* rec = p + kBlockBytes * b + 4 + 3 * (s * rpg);
        for (int k = 0; k < rpg; ++k, rec += 3) {
          const int laser = bank_base + k;
          if (laser >= lasers_) continue;
          dual_raw_[static_cast<std::size_t>(role)][static_cast<std::size_t>(laser)] = u16(rec);
          dual_intensity_[static_cast<std::size_t>(role)][static_cast<std::size_t>(laser)] = rec[2];
        }
      }
      const std::size_t pref = prefer_last ? 1 : 0;
      const std::size_t other = 1 - pref;
      for (int l = 0; l < lasers_; ++l) {
        const auto li = static_cast<std::size_t>(l);
        const uint16_t rp = dual_raw_[pref][li];
        const uint16_t ro = dual_raw_[other][li];
        if (rp != 0) {
          emit(col, sub_frac, group_ns, l, rp, dual_intensity_[pref][li], 0, static_cast<uint8_t>(pref), out);
          if (options_.dual_layers && ro != 0 && (ro != rp || dual_intensity_[other][li] != dual_intensity_[pref][li])) {
            emit(col, sub_frac, group_ns, l, ro, dual_intensity_[other][li], 1, static_cast<uint8_t>(other), out);
          }
        } else if (ro != 0) {
          emit(col, sub_frac, group_ns, l, ro, dual_intensity_[other][li], 0, static_cast<uint8_t>(other), out);
        }
      }
      flush_batch(out);
    }
  }
  out.end_packet(host_time_ns);
  return PacketError::kNone;
}

}  // namespace

std::unique_ptr<Decoder> make_velodyne_decoder(const SensorModel& model, const Calibration& calibration,
                                               const DecoderOptions& options) {
  if (model.family != Family::kVelodyne) return nullptr;
  return std::make_unique<VelodyneDecoder>(model, calibration, options);
}

}  // namespace drivable::drivers

// The one decoder loop of the Velodyne family: validation, firing columns, per-laser calibration, time.
// Facts from ../shared/specs/lidar-packets.md §2 (named beside each step); choices in docs/drivers.md.
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

// [-360, 720) -> [0, 360); written as selects so that lane loops vectorise.
inline float wrap_deg(float a) noexcept {
  const float below = a - 360.0f;
  a = a >= 360.0f ? below : a;
  const float above = a + 360.0f;
  a = a < 0.0f ? above : a;
  return a >= 360.0f ? 0.0f : a;
}

// Per-laser terms computed once from the calibration, as structure of arrays so that the lane loops below
// run four lasers per SSE2 step. Products of two calibration terms are formed here once; the per-return
// arithmetic keeps the order of §2.1 steps 1-6 so that every result is the same float as a per-return loop's.
struct LaserTable {
  std::array<float, kMaxLasers> cos_elev{}, sin_elev{};
  std::array<float, kMaxLasers> cos_off{}, sin_off{};  // of azimuth_offset_deg (added)
  std::array<float, kMaxLasers> offset_deg{};
  std::array<float, kMaxLasers> dist_offset{}, horiz{};
  std::array<float, kMaxLasers> vert_sin{}, vert_cos{};  // vert_offset * sin / cos(elevation)
  std::array<float, kMaxLasers> frac{};                  // firing offset / column period: share of the column's step
  // Two-point correction (§2.1 step 6): dist_offset - dist_x / dist_y, and the targets themselves.
  std::array<float, kMaxLasers> two_ax{}, two_ay{}, dist_x{}, dist_y{};
  std::array<uint32_t, kMaxLasers> two_point_mask{};  // all ones where the laser uses the two-point correction
  std::array<int64_t, kMaxLasers> firing_ns{};
  int64_t firing_min_ns = 0, firing_max_ns = 0;  // over all lasers
  bool any_two_point = false;
};

// Everything one return needs from the lane loop, by lane (laser or record position).
struct Lanes {
  std::array<float, kMaxLasers> range{}, x{}, y{}, z{}, azimuth{};
};

// Column context for the lane loop: azimuth of the column (sin/cos) and its step.
struct Column {
  float sin_a = 0.0f, cos_a = 1.0f;
  float az_deg = 0.0f;
  float delta_deg = 0.0f;
  float delta_rad = 0.0f;
};

// Range, point and azimuth of `count` records of lasers first..first+count-1 fired at `sub_frac` of the column
// (raw: the distance counts as floats). Lanes without a return are computed too and ignored by the caller.
// The SSE2 form (x86-64 baseline) does four lasers per step with the very same float operations in the same
// order as the scalar form, so both give the same bits; it may compute up to three lanes past `count` (the
// tables and lane arrays are kMaxLasers long and first + count rounded up to 4 stays within them).
#if defined(__SSE2__)
template <bool kTwoPoint>
void compute_lanes(const LaserTable& t, const Column& col, float sub_frac, float lsb, int first, int count,
                   const float* raw, Lanes& out) noexcept {
  const __m128 sin_a = _mm_set1_ps(col.sin_a), cos_a = _mm_set1_ps(col.cos_a);
  const __m128 az_deg = _mm_set1_ps(col.az_deg), delta_deg = _mm_set1_ps(col.delta_deg);
  const __m128 delta_rad = _mm_set1_ps(col.delta_rad), sub = _mm_set1_ps(sub_frac), unit = _mm_set1_ps(lsb);
  const __m128 one = _mm_set1_ps(1.0f), half = _mm_set1_ps(0.5f);
  const __m128 k24 = _mm_set1_ps(1.0f / 24.0f), k6 = _mm_set1_ps(1.0f / 6.0f);
  const __m128 full = _mm_set1_ps(360.0f), zero = _mm_setzero_ps(), sign = _mm_set1_ps(-0.0f);
  auto select = [](__m128 mask, __m128 yes, __m128 no) { return _mm_or_ps(_mm_and_ps(mask, yes), _mm_andnot_ps(mask, no)); };
  for (int i = 0; i < count; i += 4) {
    const auto l = static_cast<std::size_t>(first + i);
    const __m128 dist_offset = _mm_loadu_ps(&t.dist_offset[l]);
    const __m128 cos_elev = _mm_loadu_ps(&t.cos_elev[l]), sin_elev = _mm_loadu_ps(&t.sin_elev[l]);
    const __m128 cos_off = _mm_loadu_ps(&t.cos_off[l]), sin_off = _mm_loadu_ps(&t.sin_off[l]);
    const __m128 vert_sin = _mm_loadu_ps(&t.vert_sin[l]), vert_cos = _mm_loadu_ps(&t.vert_cos[l]);
    const __m128 horiz = _mm_loadu_ps(&t.horiz[l]);
    const __m128 d = _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(raw + i), unit), dist_offset);
    const __m128 share = _mm_add_ps(sub, _mm_loadu_ps(&t.frac[l]));
    const __m128 dl = _mm_mul_ps(delta_rad, share);
    const __m128 dl2 = _mm_mul_ps(dl, dl);
    const __m128 cd = _mm_sub_ps(one, _mm_mul_ps(dl2, _mm_sub_ps(half, _mm_mul_ps(dl2, k24))));
    const __m128 sd = _mm_mul_ps(dl, _mm_sub_ps(one, _mm_mul_ps(dl2, k6)));
    const __m128 sx = _mm_add_ps(_mm_mul_ps(sin_a, cd), _mm_mul_ps(cos_a, sd));
    const __m128 cx = _mm_sub_ps(_mm_mul_ps(cos_a, cd), _mm_mul_ps(sin_a, sd));
    const __m128 sa = _mm_add_ps(_mm_mul_ps(sx, cos_off), _mm_mul_ps(cx, sin_off));
    const __m128 ca = _mm_sub_ps(_mm_mul_ps(cx, cos_off), _mm_mul_ps(sx, sin_off));
    const __m128 xy = _mm_sub_ps(_mm_mul_ps(d, cos_elev), vert_sin);
    __m128 nx = _mm_sub_ps(_mm_mul_ps(xy, sa), _mm_mul_ps(horiz, ca));
    __m128 ny = _mm_add_ps(_mm_mul_ps(xy, ca), _mm_mul_ps(horiz, sa));
    __m128 nz = _mm_add_ps(_mm_mul_ps(d, sin_elev), vert_cos);
    if constexpr (kTwoPoint) {
      const __m128 xx = _mm_andnot_ps(sign, nx);
      const __m128 yy = _mm_andnot_ps(sign, ny);
      const __m128 corr_x = _mm_sub_ps(
          _mm_add_ps(_mm_div_ps(_mm_mul_ps(_mm_loadu_ps(&t.two_ax[l]), _mm_sub_ps(xx, _mm_set1_ps(kNearX))),
                                _mm_set1_ps(kFar - kNearX)),
                     _mm_loadu_ps(&t.dist_x[l])),
          dist_offset);
      const __m128 corr_y = _mm_sub_ps(
          _mm_add_ps(_mm_div_ps(_mm_mul_ps(_mm_loadu_ps(&t.two_ay[l]), _mm_sub_ps(yy, _mm_set1_ps(kNearY))),
                                _mm_set1_ps(kFar - kNearY)),
                     _mm_loadu_ps(&t.dist_y[l])),
          dist_offset);
      const __m128 dx = _mm_add_ps(d, corr_x);
      const __m128 dy = _mm_add_ps(d, corr_y);
      const __m128 tx = _mm_sub_ps(_mm_mul_ps(_mm_sub_ps(_mm_mul_ps(dx, cos_elev), vert_sin), sa), _mm_mul_ps(horiz, ca));
      const __m128 ty = _mm_add_ps(_mm_mul_ps(_mm_sub_ps(_mm_mul_ps(dy, cos_elev), vert_sin), ca), _mm_mul_ps(horiz, sa));
      const __m128 tz = _mm_add_ps(_mm_mul_ps(dy, sin_elev), vert_cos);
      const __m128 two = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(&t.two_point_mask[l])));
      nx = select(two, tx, nx);
      ny = select(two, ty, ny);
      nz = select(two, tz, nz);
    }
    _mm_storeu_ps(&out.range[static_cast<std::size_t>(i)], d);
    _mm_storeu_ps(&out.x[static_cast<std::size_t>(i)], ny);
    _mm_storeu_ps(&out.y[static_cast<std::size_t>(i)], _mm_xor_ps(nx, sign));
    _mm_storeu_ps(&out.z[static_cast<std::size_t>(i)], nz);
    // wrap_deg, lane by lane.
    __m128 a = _mm_add_ps(_mm_add_ps(az_deg, _mm_mul_ps(delta_deg, share)), _mm_loadu_ps(&t.offset_deg[l]));
    a = select(_mm_cmpge_ps(a, full), _mm_sub_ps(a, full), a);
    a = select(_mm_cmplt_ps(a, zero), _mm_add_ps(a, full), a);
    a = _mm_andnot_ps(_mm_cmpge_ps(a, full), a);
    _mm_storeu_ps(&out.azimuth[static_cast<std::size_t>(i)], a);
  }
}
#else
template <bool kTwoPoint>
void compute_lanes(const LaserTable& t, const Column& col, float sub_frac, float lsb, int first, int count,
                   const float* raw, Lanes& out) noexcept {
  for (int i = 0; i < count; ++i) {
    const auto l = static_cast<std::size_t>(first + i);
    const auto o = static_cast<std::size_t>(i);
    const float d = raw[i] * lsb + t.dist_offset[l];  // §2.1 step 2
    // Azimuth of this firing: column azimuth + its share of the column step (§2.2-§2.6 interpolation), then the
    // laser's offset (§2.1 step 1). sin/cos from the column's by a short series (the share is below 2 degrees).
    const float share = sub_frac + t.frac[l];
    const float dl = col.delta_rad * share;
    const float dl2 = dl * dl;
    const float cd = 1.0f - dl2 * (0.5f - dl2 * (1.0f / 24.0f));
    const float sd = dl * (1.0f - dl2 * (1.0f / 6.0f));
    const float sx = col.sin_a * cd + col.cos_a * sd;
    const float cx = col.cos_a * cd - col.sin_a * sd;
    const float sa = sx * t.cos_off[l] + cx * t.sin_off[l];
    const float ca = cx * t.cos_off[l] - sx * t.sin_off[l];
    // Velodyne native frame (X right, Y forward), §2.1 steps 3-6, then REP-103: x = Y, y = -X (§2.1, §5.3).
    const float xy = d * t.cos_elev[l] - t.vert_sin[l];
    float nx = xy * sa - t.horiz[l] * ca;
    float ny = xy * ca + t.horiz[l] * sa;
    float nz = d * t.sin_elev[l] + t.vert_cos[l];
    if (kTwoPoint && t.two_point_mask[l] != 0) {
      const float xx = std::fabs(nx);
      const float yy = std::fabs(ny);
      const float corr_x = t.two_ax[l] * (xx - kNearX) / (kFar - kNearX) + t.dist_x[l] - t.dist_offset[l];
      const float corr_y = t.two_ay[l] * (yy - kNearY) / (kFar - kNearY) + t.dist_y[l] - t.dist_offset[l];
      const float dx = d + corr_x;
      const float dy = d + corr_y;
      nx = (dx * t.cos_elev[l] - t.vert_sin[l]) * sa - t.horiz[l] * ca;
      ny = (dy * t.cos_elev[l] - t.vert_sin[l]) * ca + t.horiz[l] * sa;
      nz = dy * t.sin_elev[l] + t.vert_cos[l];
    }
    out.range[o] = d;
    out.x[o] = ny;
    out.y[o] = -nx;
    out.z[o] = nz;
    out.azimuth[o] = wrap_deg(col.az_deg + col.delta_deg * share + t.offset_deg[l]);
  }
}
#endif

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
      const auto li = static_cast<std::size_t>(i);
      const LaserCalibration& c = calibration.laser[li];
      const double elev = c.elevation_deg * std::numbers::pi / 180.0;
      const double off = c.azimuth_offset_deg * std::numbers::pi / 180.0;
      LaserTable& t = table_;
      t.cos_elev[li] = static_cast<float>(std::cos(elev));
      t.sin_elev[li] = static_cast<float>(std::sin(elev));
      t.cos_off[li] = static_cast<float>(std::cos(off));
      t.sin_off[li] = static_cast<float>(std::sin(off));
      t.offset_deg[li] = c.azimuth_offset_deg;
      t.dist_offset[li] = c.distance_offset_m;
      t.horiz[li] = c.horiz_offset_m;
      t.vert_sin[li] = c.vert_offset_m * t.sin_elev[li];
      t.vert_cos[li] = c.vert_offset_m * t.cos_elev[li];
      t.frac[li] = static_cast<float>(c.firing_offset_us / column_period_us_);
      t.two_ax[li] = c.distance_offset_m - c.dist_correction_x_m;
      t.two_ay[li] = c.distance_offset_m - c.dist_correction_y_m;
      t.dist_x[li] = c.dist_correction_x_m;
      t.dist_y[li] = c.dist_correction_y_m;
      t.two_point_mask[li] = c.two_point ? ~0U : 0U;
      t.any_two_point = t.any_two_point || c.two_point;
      t.firing_ns[li] = std::llround(static_cast<double>(c.firing_offset_us) * 1000.0);
      t.firing_min_ns = i == 0 ? t.firing_ns[li] : std::min(t.firing_min_ns, t.firing_ns[li]);
      t.firing_max_ns = i == 0 ? t.firing_ns[li] : std::max(t.firing_max_ns, t.firing_ns[li]);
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

  // Range, point and azimuth of `count` lasers from `first` (compute_lanes for this calibration).
  void lanes(const Column& col, float sub_frac, int first, int count, const float* raw, Lanes& out) const noexcept {
    if (table_.any_two_point) {
      compute_lanes<true>(table_, col, sub_frac, lsb_, first, count, raw, out);
    } else {
      compute_lanes<false>(table_, col, sub_frac, lsb_, first, count, raw, out);
    }
  }
  // Appends lane i (laser `laser`) to batch_ when its range is inside the limits; flush_batch() hands the group's
  // returns to the assembler at once. Returns the points added (0 or 1).
  inline uint64_t emit(const Lanes& ln, int i, int64_t group_ns, int laser, uint8_t intensity, uint8_t layer,
                       uint8_t return_index) noexcept;
  inline void flush_batch(ScanAssembler& out) noexcept;

  const SensorModel& model_;
  Calibration calibration_;
  DecoderOptions options_;
  const Facts& facts_;
  LaserTable table_;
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
  // Lane results of one firing group: the preferred and the other return of each laser (dual), or one block's
  // records (single; lanes indexed by record).
  Lanes lanes_pref_;
  Lanes lanes_other_;
  std::array<float, kMaxLasers> raw_pref_{};
  std::array<float, kMaxLasers> raw_other_{};
  std::array<uint8_t, kMaxLasers> keep_{};  // lanes of the block that are returns (ReturnLanes::keep)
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

[[gnu::always_inline]] inline uint64_t VelodyneDecoder::emit(const Lanes& ln, int i, int64_t group_ns, int laser,
                                                            uint8_t intensity, uint8_t layer,
                                                            uint8_t return_index) noexcept {
  const auto ii = static_cast<std::size_t>(i);
  const float d = ln.range[ii];
  if (d < min_range_ || d > max_range_) {
    ++counters_.out_of_range;
    return 0;
  }
  Return& r = batch_[batch_size_++];
  r.azimuth_deg = ln.azimuth[ii];
  r.range_m = d;
  r.x = ln.x[ii];
  r.y = ln.y[ii];
  r.z = ln.z[ii];
  r.time_ns = group_ns + table_.firing_ns[static_cast<std::size_t>(laser)];
  r.laser = static_cast<uint16_t>(laser);
  r.intensity = intensity;
  r.layer = layer;
  r.return_index = return_index;
  return 1;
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
        // Single return: each block's records go to the assembler as lanes, as computed.
        ReturnLanes rl;
        rl.azimuth_deg = lanes_pref_.azimuth.data();
        rl.range_m = lanes_pref_.range.data();
        rl.x = lanes_pref_.x.data();
        rl.y = lanes_pref_.y.data();
        rl.z = lanes_pref_.z.data();
        rl.keep = keep_.data();
        rl.intensity_stride = 3;
        rl.time_ns = group_ns;
        rl.firing_ns = table_.firing_ns.data();
        rl.firing_min_ns = table_.firing_min_ns;
        rl.firing_max_ns = table_.firing_max_ns;
        rl.return_index = last ? 1 : 0;
        uint64_t points = 0;
        for (int b = first_block; b < first_block + blocks_per_col; ++b) {
          const int bank_base = 32 * bank_of(flag[static_cast<std::size_t>(b)]);
          const int count = std::min(rpg, lasers_ - bank_base);  // records past the calibration's lasers: none
          const uint8_t* rec = p + kBlockBytes * b + 4 + 3 * (s * rpg);
          bool any = false;
          for (int k = 0; k < count; ++k) {
            const uint16_t raw = u16(rec + 3 * k);
            raw_pref_[static_cast<std::size_t>(k)] = static_cast<float>(raw);
            any = any || raw != 0;
          }
          if (!any) continue;
          lanes(col, sub_frac, bank_base, count, raw_pref_.data(), lanes_pref_);
          uint64_t kept = 0;
          for (int k = 0; k < count; ++k) {
            const auto ki = static_cast<std::size_t>(k);
            const float d = lanes_pref_.range[ki];
            // No return (§5.4), or out of the range limits (counted).
            const bool in_range = !(d < min_range_ || d > max_range_);
            const bool ret = raw_pref_[ki] != 0.0f;
            counters_.out_of_range += ret && !in_range ? 1 : 0;
            keep_[ki] = ret && in_range ? 1 : 0;
            kept += keep_[ki];
          }
          if (kept == 0) continue;
          points += kept;
          rl.first_laser = bank_base;
          rl.count = count;
          rl.intensity = rec + 2;
          out.add(rl);
        }
        counters_.points += points;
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
        raw_pref_[li] = static_cast<float>(dual_raw_[pref][li]);
        raw_other_[li] = static_cast<float>(dual_raw_[other][li]);
      }
      lanes(col, sub_frac, 0, lasers_, raw_pref_.data(), lanes_pref_);
      lanes(col, sub_frac, 0, lasers_, raw_other_.data(), lanes_other_);
      uint64_t points = 0;
      for (int l = 0; l < lasers_; ++l) {
        const auto li = static_cast<std::size_t>(l);
        const uint16_t rp = dual_raw_[pref][li];
        const uint16_t ro = dual_raw_[other][li];
        if (rp != 0) {
          points += emit(lanes_pref_, l, group_ns, l, dual_intensity_[pref][li], 0, static_cast<uint8_t>(pref));
          if (options_.dual_layers && ro != 0 && (ro != rp || dual_intensity_[other][li] != dual_intensity_[pref][li])) {
            points += emit(lanes_other_, l, group_ns, l, dual_intensity_[other][li], 1, static_cast<uint8_t>(other));
          }
        } else if (ro != 0) {
          points += emit(lanes_other_, l, group_ns, l, dual_intensity_[other][li], 0, static_cast<uint8_t>(other));
        }
      }
      counters_.points += points;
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

#include "drivers/common/scan_assembler.h"

#include <algorithm>
#include <cstring>
#include <cmath>
#include <limits>
#include <numeric>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drivable::drivers {
namespace {

// Capacities fixed at construction. HDL-32E at 300 rpm has the most groups per rotation (about 4340);
// a rotation with more groups than this still assembles, only its gap count sees the first ones.
constexpr std::size_t kMaxGroupsPerRotation = 16384;
constexpr std::size_t kMaxEarlyReturns = 4096;  // VLS-128 at the cut: about 2000 returns ahead of their group
constexpr std::size_t kGapSlots = 16384;
// Largest believable azimuth step between two firing groups: VLP-16 blocks at 1200 rpm step 0.8 degrees.
constexpr float kMaxGroupStepDeg = 2.0f;
constexpr double kDefaultStepDeg = 0.2;  // 600 rpm, 55 us groups: used until the stream has been measured
constexpr float kBelow360 = 359.99997f;  // largest float below 360

// a in (-720, 1080) -> [0, 360).
inline float wrap360(float a) noexcept {
  if (a >= 360.0f) a -= 360.0f;
  if (a >= 360.0f) a -= 360.0f;
  if (a < 0.0f) {
    a += 360.0f;
    if (a < 0.0f) a += 360.0f;
    if (a >= 360.0f) a = kBelow360;
  }
  return a;
}

// d in (-360, 360) -> (-180, 180].
inline float wrap180(float d) noexcept {
  if (d > 180.0f) return d - 360.0f;
  if (d <= -180.0f) return d + 360.0f;
  return d;
}

bool image_matches(const RangeImage& im, const ImageGeometry& g) noexcept {
  const auto n = static_cast<std::size_t>(g.rows) * static_cast<std::size_t>(g.cols) * static_cast<std::size_t>(g.layers);
  return im.rows == g.rows && im.cols == g.cols && im.layers == g.layers && im.range_m.size() == n &&
         im.x.size() == n && im.y.size() == n && im.z.size() == n && im.azimuth_deg.size() == n &&
         im.time_offset_ns.size() == n && im.intensity.size() == n && im.return_index.size() == n &&
         im.row_elevation_deg.size() >= static_cast<std::size_t>(g.rows) &&
         im.row_laser.size() >= static_cast<std::size_t>(g.rows);
}

}  // namespace

ImageGeometry make_geometry(const Calibration& calibration, int columns, int layers) {
  ImageGeometry g;
  g.rows = std::clamp(calibration.lasers, 0, kMaxLasers);
  g.cols = std::max(1, columns);
  g.layers = std::max(1, layers);
  g.laser_to_row.fill(-1);
  g.row_to_laser.fill(-1);
  std::array<int, kMaxLasers> order{};
  std::iota(order.begin(), order.begin() + g.rows, 0);
  const auto& laser = calibration.laser;
  std::stable_sort(order.begin(), order.begin() + g.rows, [&](int a, int b) {
    return laser[static_cast<std::size_t>(a)].elevation_deg < laser[static_cast<std::size_t>(b)].elevation_deg;
  });
  for (int row = 0; row < g.rows; ++row) {
    const int id = order[static_cast<std::size_t>(row)];
    g.row_to_laser[static_cast<std::size_t>(row)] = id;
    g.laser_to_row[static_cast<std::size_t>(id)] = row;
    g.row_elevation_deg[static_cast<std::size_t>(row)] = laser[static_cast<std::size_t>(id)].elevation_deg;
    g.max_azimuth_offset_deg =
        std::max(g.max_azimuth_offset_deg, std::fabs(laser[static_cast<std::size_t>(id)].azimuth_offset_deg));
  }
  return g;
}

ScanAssembler::ScanAssembler(const ImageGeometry& geometry, const AssemblerOptions& options, ScanSink& sink)
    : geometry_(geometry), options_(options), sink_(sink) {
  geometry_.rows = std::clamp(geometry_.rows, 0, kMaxLasers);
  geometry_.cols = std::max(1, geometry_.cols);
  geometry_.layers = std::max(1, geometry_.layers);
  if (options_.cut_azimuth_deg && std::isfinite(*options_.cut_azimuth_deg)) {
    cut_deg_ = std::fmod(*options_.cut_azimuth_deg, 360.0f);
    if (cut_deg_ < 0.0f) cut_deg_ += 360.0f;
    if (cut_deg_ >= 360.0f) cut_deg_ = 0.0f;
  }
  cols_per_deg_ = static_cast<float>(geometry_.cols) / 360.0f;
  if (options_.sensor_to_vehicle) {
    transform_ = true;
    rotation_matrix_ = options_.sensor_to_vehicle->linear();
    translation_ = options_.sensor_to_vehicle->translation();
    for (int row = 0; row < 3; ++row) {
      for (int c = 0; c < 3; ++c) tf_.m[static_cast<std::size_t>(3 * row + c)] = rotation_matrix_(row, c);
      tf_.t[static_cast<std::size_t>(row)] = translation_(row);
    }
  }
  groups_per_packet_ = std::max(1, options_.groups_per_packet);
  for (std::size_t i = 0; i < open_.size(); ++i) {
    group_phases_[i].resize(kMaxGroupsPerRotation);
    early_[i].resize(kMaxEarlyReturns);
  }
  gap_slots_.resize(kGapSlots);
}

bool ScanAssembler::set_geometry(const ImageGeometry& geometry) noexcept {
  if (geometry.rows != geometry_.rows || geometry.cols != geometry_.cols || geometry.layers != geometry_.layers) {
    return false;
  }
  pending_geometry_ = geometry;
  return true;
}

double ScanAssembler::margin_deg() const noexcept {
  const double step = step_deg_ > 0.0 ? step_deg_ : kDefaultStepDeg;
  return static_cast<double>(geometry_.max_azimuth_offset_deg) + 2.0 * step;
}

void ScanAssembler::update_rate(float step_deg, int64_t dt_ns, bool within_packet) noexcept {
  if (!(step_deg > 0.0f && step_deg <= kMaxGroupStepDeg)) return;
  // Across packets a lost packet would inflate the step, so such steps only refine an estimate they agree with
  // (or start one when every packet carries a single group, as VLS-128 dual-return packets do).
  if (!within_packet) {
    if (step_deg_ == 0.0 ? groups_per_packet_ > 1 : step_deg > 1.5 * step_deg_) return;
  }
  step_deg_ = step_deg_ == 0.0 ? step_deg : step_deg_ + (step_deg - step_deg_) / 16.0;
  if (dt_ns > 0) {
    const double r = step_deg / static_cast<double>(dt_ns);
    rate_deg_per_ns_ = rate_deg_per_ns_ == 0.0 ? r : rate_deg_per_ns_ + (r - rate_deg_per_ns_) / 16.0;
  }
}

void ScanAssembler::start_fresh(float phase) noexcept {
  have_position_ = true;
  ++rotation_;
  phase_ = phase;
}

ScanAssembler::OpenScan* ScanAssembler::find(int64_t rotation) noexcept {
  for (auto& s : open_) {
    if (s.active && s.rotation == rotation) return &s;
  }
  return nullptr;
}

ScanAssembler::OpenScan* ScanAssembler::open(int64_t rotation, bool began_at_cut) noexcept {
  OpenScan* slot = nullptr;
  for (auto& s : open_) {
    if (!s.active) {
      slot = &s;
      break;
    }
  }
  if (slot == nullptr) {
    // Both slots busy: the older one cannot receive anything the stream still holds, so it goes out now.
    OpenScan& oldest = open_[0].rotation < open_[1].rotation ? open_[0] : open_[1];
    publish(oldest, last_arrival_ns_, oldest.began_at_cut && oldest.rotation < rotation_);
    slot = &oldest;
  }
  *slot = OpenScan{};
  slot->active = true;
  slot->rotation = rotation;
  slot->began_at_cut = began_at_cut;
  if (pending_geometry_) {
    geometry_ = *pending_geometry_;
    pending_geometry_.reset();
  }
  Scan* scan = sink_.acquire();
  slot->scan = scan;
  if (scan == nullptr) {
    slot->dropped = true;
    ++counters_.scans_dropped_no_frame;
    return slot;
  }
  scan->sensor_id = options_.sensor_id;
  scan->sequence = static_cast<uint64_t>(std::max<int64_t>(rotation, 0));
  scan->start_time_ns = 0;
  scan->end_time_ns = 0;
  scan->completed_arrival_ns = 0;
  scan->expected_packets = 0;
  scan->received_packets = 0;
  scan->gaps = 0;
  scan->points = 0;
  scan->first_azimuth_deg = 0.0f;
  scan->last_azimuth_deg = 0.0f;
  scan->complete = false;
  scan->nominal_calibration = options_.nominal_calibration;
  scan->frame = transform_ ? ScanFrame::kVehicle : ScanFrame::kSensor;
  if (!image_matches(scan->image, geometry_)) {
    // Never write into an image of another shape; the frame goes back empty at the rotation's end.
    slot->dropped = true;
    ++counters_.frame_mismatch;
    return slot;
  }
  scan->image.clear();
  RangeImage& im = scan->image;
  slot->px = Pixels{im.range_m.data(), im.x.data(), im.y.data(), im.z.data(), im.azimuth_deg.data(),
                    im.time_offset_ns.data(), im.intensity.data(), im.return_index.data(), im.cols,
                    im.rows * im.cols};
  for (int row = 0; row < geometry_.rows; ++row) {
    scan->image.row_elevation_deg[static_cast<std::size_t>(row)] = geometry_.row_elevation_deg[static_cast<std::size_t>(row)];
    scan->image.row_laser[static_cast<std::size_t>(row)] = geometry_.row_to_laser[static_cast<std::size_t>(row)];
  }
  return slot;
}

void ScanAssembler::mark_closing() noexcept {
  for (auto& s : open_) {
    if (!s.active || s.closing || s.rotation >= rotation_) continue;
    s.ended_at_cut = true;
    if (s.rotation < rotation_ - 1 || static_cast<double>(phase_) >= margin_deg()) s.closing = true;
  }
}

void ScanAssembler::begin_group(float azimuth_deg, int64_t time_ns) noexcept {
  ++counters_.groups;
  if (!(azimuth_deg >= 0.0f && azimuth_deg < 720.0f)) {
    ++counters_.groups_invalid;
    group_valid_ = false;
    group_scan_ = nullptr;
    return;
  }
  const float phase = wrap360(azimuth_deg - cut_deg_);

  if (have_packet_group_) {
    update_rate(wrap180(phase - packet_prev_phase_), time_ns - packet_prev_time_ns_, true);
  } else if (have_position_) {
    update_rate(wrap180(phase - phase_), time_ns - last_time_ns_, false);
  }
  have_packet_group_ = true;
  packet_prev_phase_ = phase;
  packet_prev_time_ns_ = time_ns;
  ++packet_groups_;

  bool fresh = false;
  if (!have_position_) {
    start_fresh(phase);
    last_time_ns_ = time_ns;
    group_rotation_ = rotation_;
    group_phase_ = phase_;
    fresh = true;
  } else {
    double d = wrap180(phase - phase_);
    const double step = step_deg_ > 0.0 ? step_deg_ : kDefaultStepDeg;
    const int64_t dt = time_ns - last_time_ns_;
    // A normal step is trusted whatever the clock says (a sensor-time jump must not cut); anything else after
    // more than half a rotation of time is read as that many turns of loss or pause.
    if (!(d > 0.0 && d <= 3.0 * step) && dt > 0 && rate_deg_per_ns_ > 0.0) {
      const double predicted = static_cast<double>(dt) * rate_deg_per_ns_;
      if (predicted > 180.0) {
        const double k = std::min(std::round((predicted - d) / 360.0), 1e6);
        if (k >= 1.0) d += 360.0 * k;
      }
    }
    if (d > 0.0) {
      const double u = static_cast<double>(phase_) + d;
      if (u >= 360.0) {
        const auto turns = static_cast<int64_t>(std::floor(u / 360.0));
        rotation_ += turns;
        if (turns > 1) counters_.rotations_skipped += static_cast<uint64_t>(turns - 1);
        phase_ = wrap360(static_cast<float>(u - 360.0 * static_cast<double>(turns)));
      } else {
        phase_ = static_cast<float>(u);
      }
      last_time_ns_ = time_ns;
      group_rotation_ = rotation_;
      group_phase_ = phase_;
    } else {
      if (d < 0.0) ++counters_.groups_backward;
      double u = static_cast<double>(phase_) + d;
      group_rotation_ = rotation_;
      if (u < 0.0) {
        u += 360.0;
        --group_rotation_;
      }
      group_phase_ = std::min(static_cast<float>(u), kBelow360);
    }
  }

  mark_closing();
  OpenScan* s = find(group_rotation_);
  if (s == nullptr) {
    if (group_rotation_ == rotation_) {
      s = open(rotation_, !fresh);
    } else {
      ++counters_.groups_late;
      group_valid_ = false;
      return;
    }
  }
  group_valid_ = true;
  group_scan_ = s;
  if (s->scan != nullptr && !s->dropped) current_ = s->scan;
  if (s->groups < kMaxGroupsPerRotation) {
    group_phases_[static_cast<std::size_t>(slot_of(*s))][s->groups] = group_phase_;
  }
  if (s->groups == 0 || group_phase_ < s->min_phase) {
    s->min_phase = group_phase_;
    s->first_azimuth = wrap360(group_phase_ + cut_deg_);
  }
  if (s->groups == 0 || group_phase_ > s->max_phase) {
    s->max_phase = group_phase_;
    s->last_azimuth = wrap360(group_phase_ + cut_deg_);
  }
  ++s->groups;
}

// The per-return path of the driver layer (every add() of Returns; the lanes path below handles most Velodyne
// groups without it).
template <bool kTransform>
[[gnu::always_inline]] inline void ScanAssembler::add_one(const Return& r) noexcept {
  if (!group_valid_) {
    ++counters_.returns_late;
    return;
  }
  const float az = r.azimuth_deg;
  if (!(az >= -360.0f && az < 720.0f) || !(r.range_m > 0.0f) || r.laser >= kMaxLasers ||
      static_cast<int>(r.layer) >= geometry_.layers) {
    ++counters_.returns_invalid;
    return;
  }
  const int row = geometry_.laser_to_row[r.laser];
  if (row < 0 || row >= geometry_.rows) {
    ++counters_.returns_invalid;
    return;
  }
  // Place the return by its own azimuth, relative to its group's (offsets are far below 180 degrees).
  float u = group_phase_ + wrap180(wrap360(az - cut_deg_) - group_phase_);
  int64_t rotation = group_rotation_;
  if (u >= 360.0f) {
    u -= 360.0f;
    ++rotation;
  } else if (u < 0.0f) {
    u = std::min(u + 360.0f, kBelow360);
    --rotation;
  }
  OpenScan* s = group_scan_;
  if (rotation != group_rotation_ || s == nullptr || !s->active || s->rotation != rotation) {
    s = find(rotation);
    if (s == nullptr) {
      if (rotation != rotation_ + 1) {
        ++counters_.returns_late;
        return;
      }
      s = open(rotation, true);  // a return already past the cut opens the next rotation early
    }
  }
  if (s->dropped) return;
  const Pixels& px = s->px;

  // The small bias keeps an azimuth that is a whole multiple of the column width (to float rounding) in its own
  // column rather than the one before.
  const float fcol = u * cols_per_deg_;
  const int col = std::min(static_cast<int>(fcol + 1e-3f), px.cols - 1);
  int idx = r.layer * px.layer_stride + row * px.cols + col;
  if (px.range[idx] > 0.0f) {
    idx = free_neighbour(px, idx, fcol, col);
    if (idx < 0) {
      ++counters_.pixel_collisions;
      return;
    }
  }
  px.range[idx] = r.range_m;
  if constexpr (kTransform) {
    tf_.apply(r.x, r.y, r.z, px.x[idx], px.y[idx], px.z[idx]);
  } else {
    px.x[idx] = r.x;
    px.y[idx] = r.y;
    px.z[idx] = r.z;
  }
  px.azimuth[idx] = wrap360(az);
  px.intensity[idx] = r.intensity;
  px.return_index[idx] = r.return_index;
  ++s->scan->points;
  store_time(*s, px, idx, r.time_ns);
}

// Two groups in one column: the step is close to the column width, and 0.01-degree azimuths plus interpolation
// make the spacing jitter. A return in the far half of its column takes the free neighbour on that side, so no
// pixel moves more than half a column from its azimuth and a sustained excess cannot shift the columns that follow
// (docs/drivers.md). Otherwise the first return stays (-1).
[[gnu::always_inline]] inline int ScanAssembler::free_neighbour(const Pixels& px, int idx, float fcol, int col) noexcept {
  const float pos = fcol - static_cast<float>(col);
  int alt = -1;
  if (pos >= 0.5f && col + 1 < px.cols) {
    alt = idx + 1;
  } else if (pos < 0.5f && col > 0) {
    alt = idx - 1;
  }
  if (alt < 0 || px.range[alt] > 0.0f) return -1;
  return alt;
}

[[gnu::always_inline]] inline void ScanAssembler::store_time(OpenScan& s, const Pixels& px, int idx, int64_t t) noexcept {
  if (!s.have_time) {
    s.have_time = true;
    s.base_time_ns = s.min_time_ns = s.max_time_ns = t;
  }
  if (t >= s.base_time_ns) {
    uint64_t off = static_cast<uint64_t>(t - s.base_time_ns);
    if (off > std::numeric_limits<uint32_t>::max()) {
      off = std::numeric_limits<uint32_t>::max();
      ++counters_.time_offset_clamped;
    }
    px.time[idx] = static_cast<uint32_t>(off);
    if (t > s.max_time_ns) s.max_time_ns = t;
  } else {
    // Earlier than the first return stored (a laser with a large offset fired before the cut, or an
    // out-of-order packet): remembered and fixed up once at publish.
    px.time[idx] = 0;
    if (s.early_count < kMaxEarlyReturns) {
      early_[static_cast<std::size_t>(slot_of(s))][s.early_count++] = EarlyReturn{idx, t};
    } else {
      ++counters_.time_offset_clamped;
    }
    if (t < s.min_time_ns) s.min_time_ns = t;
  }
}

void ScanAssembler::add(const Return& r) noexcept {
  if (transform_) {
    add_one<true>(r);
  } else {
    add_one<false>(r);
  }
}

void ScanAssembler::add(std::span<const Return> returns) noexcept {
  if (transform_) {
    for (const Return& r : returns) add_one<true>(r);
  } else {
    for (const Return& r : returns) add_one<false>(r);
  }
}

// The lanes path. Where every wrap of add_one is the identity (0 <= az < 360, 0 <= az - cut < 360,
// -180 < az - cut - phase <= 180, 0 <= u < 360) u is phase + (az - cut - phase), the stored azimuth is az, and
// the rotation is the group's; those are checked four lanes at a time, then the kept lanes are stored in order
// exactly as add_one stores them.
template <bool kTransform>
bool ScanAssembler::add_lanes_fast(const ReturnLanes& l) noexcept {
  OpenScan* const s = group_scan_;
  const int n = l.count;
  if (!group_valid_ || s == nullptr || !s->active || s->rotation != group_rotation_ || l.first_laser < 0 ||
      n < 0 || l.first_laser + n > kMaxLasers || static_cast<int>(l.layer) >= geometry_.layers) {
    return false;
  }
  std::array<float, kMaxLasers> fcol;
  std::array<int32_t, kMaxLasers> col;
  std::array<float, kMaxLasers> tx, ty, tz;
  const int last_col = s->px.cols - 1;
#if defined(__SSE2__)
  {
    const __m128 cut = _mm_set1_ps(cut_deg_), phase = _mm_set1_ps(group_phase_);
    const __m128 full = _mm_set1_ps(360.0f), zero = _mm_setzero_ps();
    const __m128 half_low = _mm_set1_ps(-180.0f), half_high = _mm_set1_ps(180.0f);
    const __m128 per_deg = _mm_set1_ps(cols_per_deg_), bias = _mm_set1_ps(1e-3f);
    const __m128i max_col = _mm_set1_epi32(last_col);
    const Transform& tf = tf_;
    __m128 m[9];  // broadcast once: the loop below uses each coefficient per step
    __m128 t[3];
    for (std::size_t k = 0; k < 9; ++k) m[k] = _mm_set1_ps(tf.m[k]);
    for (std::size_t k = 0; k < 3; ++k) t[k] = _mm_set1_ps(tf.t[k]);
    for (int i = 0; i < n; i += 4) {
      const __m128 az = _mm_loadu_ps(l.azimuth_deg + i);
      const __m128 a1 = _mm_sub_ps(az, cut);
      const __m128 d = _mm_sub_ps(a1, phase);
      const __m128 u = _mm_add_ps(phase, d);
      __m128 ok = _mm_and_ps(_mm_cmpge_ps(az, zero), _mm_cmplt_ps(az, full));
      ok = _mm_and_ps(ok, _mm_and_ps(_mm_cmpge_ps(a1, zero), _mm_cmplt_ps(a1, full)));
      ok = _mm_and_ps(ok, _mm_and_ps(_mm_cmpgt_ps(d, half_low), _mm_cmple_ps(d, half_high)));
      ok = _mm_and_ps(ok, _mm_and_ps(_mm_cmpge_ps(u, zero), _mm_cmplt_ps(u, full)));
      ok = _mm_and_ps(ok, _mm_cmpgt_ps(_mm_loadu_ps(l.range_m + i), zero));
      // Kept lanes (of the four, those below n) that fail a check send the group the slow way.
      int32_t keep4 = 0;
      std::memcpy(&keep4, l.keep + i, sizeof keep4);
      const __m128i k16 = _mm_unpacklo_epi8(_mm_cvtsi32_si128(keep4), _mm_setzero_si128());
      const __m128i k32 = _mm_unpacklo_epi16(k16, _mm_setzero_si128());
      const int skip_bits = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(k32, _mm_setzero_si128())));
      const int lane_bits = n - i >= 4 ? 0xF : (1 << (n - i)) - 1;
      if ((~skip_bits & ~_mm_movemask_ps(ok) & lane_bits) != 0) return false;
      const __m128 fc = _mm_mul_ps(u, per_deg);
      __m128i c = _mm_cvttps_epi32(_mm_add_ps(fc, bias));
      const __m128i over = _mm_cmpgt_epi32(c, max_col);
      c = _mm_or_si128(_mm_and_si128(over, max_col), _mm_andnot_si128(over, c));
      _mm_storeu_ps(&fcol[static_cast<std::size_t>(i)], fc);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(&col[static_cast<std::size_t>(i)]), c);
      if constexpr (kTransform) {
        const __m128 x = _mm_loadu_ps(l.x + i), y = _mm_loadu_ps(l.y + i), z = _mm_loadu_ps(l.z + i);
        auto row = [&](std::size_t k) {
          const __m128 yz = _mm_add_ps(_mm_mul_ps(m[k + 1], y), _mm_mul_ps(m[k + 2], z));
          return _mm_add_ps(_mm_add_ps(_mm_mul_ps(m[k], x), yz), t[k / 3]);
        };
        _mm_storeu_ps(&tx[static_cast<std::size_t>(i)], row(0));
        _mm_storeu_ps(&ty[static_cast<std::size_t>(i)], row(3));
        _mm_storeu_ps(&tz[static_cast<std::size_t>(i)], row(6));
      }
    }
  }
#else
  {
    const Transform& tf = tf_;
    for (int i = 0; i < n; ++i) {
      const auto li = static_cast<std::size_t>(i);
      const float az = l.azimuth_deg[i];
      const float a1 = az - cut_deg_;
      const float d = a1 - group_phase_;
      const float u = group_phase_ + d;
      const bool ok = az >= 0.0f && az < 360.0f && a1 >= 0.0f && a1 < 360.0f && d > -180.0f && d <= 180.0f &&
                      u >= 0.0f && u < 360.0f && l.range_m[i] > 0.0f;
      if (l.keep[i] != 0 && !ok) return false;
      fcol[li] = u * cols_per_deg_;
      col[li] = std::min(static_cast<int>(fcol[li] + 1e-3f), last_col);
      if constexpr (kTransform) tf.apply(l.x[i], l.y[i], l.z[i], tx[li], ty[li], tz[li]);
    }
  }
#endif

  const int rows = geometry_.rows;
  uint64_t invalid = 0;
  uint64_t collisions = 0;
  uint32_t points = 0;
  const Pixels px = s->px;
  const bool dropped = s->dropped;
  const int layer_base = l.layer * px.layer_stride;
  // When the scan has its time base already and every lane's time lies in [base, base + 2^32) ns (the firing
  // bounds say so), store_time() reduces to the offset and the latest time; otherwise it runs per return.
  const bool plain_time = s->have_time && l.time_ns + l.firing_min_ns >= s->base_time_ns &&
                          l.time_ns + l.firing_max_ns - s->base_time_ns <= int64_t{std::numeric_limits<uint32_t>::max()};
  const int64_t block_offset = l.time_ns - s->base_time_ns;
  int64_t latest = s->max_time_ns;
  for (int i = 0; i < n; ++i) {
    if (l.keep[i] == 0) continue;
    const auto li = static_cast<std::size_t>(i);
    const int laser = l.first_laser + i;
    const int row = geometry_.laser_to_row[static_cast<std::size_t>(laser)];
    if (row < 0 || row >= rows) {
      ++invalid;
      continue;
    }
    if (dropped) continue;
    int idx = layer_base + row * px.cols + col[li];
    if (px.range[idx] > 0.0f) {
      idx = free_neighbour(px, idx, fcol[li], col[li]);
      if (idx < 0) {
        ++collisions;
        continue;
      }
    }
    px.range[idx] = l.range_m[i];
    if constexpr (kTransform) {
      px.x[idx] = tx[li];
      px.y[idx] = ty[li];
      px.z[idx] = tz[li];
    } else {
      px.x[idx] = l.x[i];
      px.y[idx] = l.y[i];
      px.z[idx] = l.z[i];
    }
    px.azimuth[idx] = l.azimuth_deg[i];
    px.intensity[idx] = l.intensity[i * l.intensity_stride];
    px.return_index[idx] = l.return_index;
    ++points;
    if (plain_time) {
      const int64_t f = l.firing_ns[laser];
      px.time[idx] = static_cast<uint32_t>(block_offset + f);
      latest = std::max(latest, l.time_ns + f);
    } else {
      store_time(*s, px, idx, l.time_ns + l.firing_ns[laser]);
    }
  }
  if (plain_time) s->max_time_ns = latest;
  if (!dropped) s->scan->points += points;
  counters_.returns_invalid += invalid;
  counters_.pixel_collisions += collisions;
  return true;
}

void ScanAssembler::add(const ReturnLanes& lanes) noexcept {
  const bool done = transform_ ? add_lanes_fast<true>(lanes) : add_lanes_fast<false>(lanes);
  if (done) return;
  // Anything else (near the cut or the wrap, a late group, odd input): the returns one by one.
  std::array<Return, kMaxLasers> batch;
  std::size_t n = 0;
  for (int i = 0; i < lanes.count && n < batch.size(); ++i) {
    if (lanes.keep[i] == 0) continue;
    Return& r = batch[n++];
    r.azimuth_deg = lanes.azimuth_deg[i];
    r.range_m = lanes.range_m[i];
    r.x = lanes.x[i];
    r.y = lanes.y[i];
    r.z = lanes.z[i];
    r.time_ns = lanes.time_ns + lanes.firing_ns[lanes.first_laser + i];
    r.laser = static_cast<uint16_t>(lanes.first_laser + i);
    r.intensity = lanes.intensity[i * lanes.intensity_stride];
    r.layer = lanes.layer;
    r.return_index = lanes.return_index;
  }
  add(std::span<const Return>(batch.data(), n));
}

uint32_t ScanAssembler::count_gaps(std::size_t slot) noexcept {
  const OpenScan& s = open_[slot];
  const double step = step_deg_ > 0.0 ? step_deg_ : kDefaultStepDeg;
  // Half-step slots: a present group every second slot, so a run of 3 empty slots is more than 1.5 steps
  // without a group even with azimuth quantisation jitter.
  double width = step / 2.0;
  auto slots = static_cast<std::size_t>(std::ceil(360.0 / width));
  if (slots > kGapSlots || slots == 0) {
    slots = kGapSlots;
    width = 360.0 / static_cast<double>(slots);
  }
  const auto threshold = static_cast<std::size_t>(std::max(1.0, std::floor(1.5 * step / width + 1e-6)));
  std::fill(gap_slots_.begin(), gap_slots_.begin() + static_cast<std::ptrdiff_t>(slots), uint8_t{0});
  const std::size_t n = std::min<std::size_t>(s.groups, kMaxGroupsPerRotation);
  for (std::size_t g = 0; g < n; ++g) {
    auto k = static_cast<std::size_t>(static_cast<double>(group_phases_[slot][g]) / width);
    gap_slots_[std::min(k, slots - 1)] = 1;
  }
  if (n == 0) return 1;
  // Inside the rotation: runs of empty slots between occupied ones. At its two ends the cut itself is the
  // boundary, measured in degrees so that the last, partial slot does not count.
  uint32_t gaps = 0;
  std::size_t run = 0;
  bool seen = false;
  for (std::size_t k = 0; k < slots; ++k) {
    if (gap_slots_[k] == 0) {
      ++run;
    } else {
      if (seen && run >= threshold) ++gaps;
      seen = true;
      run = 0;
    }
  }
  if (static_cast<double>(s.min_phase) > 1.5 * step) ++gaps;
  if (360.0 - static_cast<double>(s.max_phase) > 1.5 * step) ++gaps;
  return gaps;
}

void ScanAssembler::publish(OpenScan& s, int64_t arrival_ns, bool complete) noexcept {
  if (s.scan != nullptr) {
    Scan& scan = *s.scan;
    const auto slot = static_cast<std::size_t>(slot_of(s));
    if (!s.dropped) {
      RangeImage& im = scan.image;
      if (s.early_count > 0) {
        const auto shift = static_cast<uint64_t>(s.base_time_ns - s.min_time_ns);
        const std::size_t n = im.range_m.size();
        for (std::size_t i = 0; i < n; ++i) {
          if (im.range_m[i] > 0.0f) {
            const uint64_t v = im.time_offset_ns[i] + shift;
            im.time_offset_ns[i] = static_cast<uint32_t>(std::min<uint64_t>(v, std::numeric_limits<uint32_t>::max()));
          }
        }
        for (uint32_t e = 0; e < s.early_count; ++e) {
          const EarlyReturn& er = early_[slot][e];
          const auto v = static_cast<uint64_t>(er.time_ns - s.min_time_ns);
          im.time_offset_ns[static_cast<std::size_t>(er.index)] =
              static_cast<uint32_t>(std::min<uint64_t>(v, std::numeric_limits<uint32_t>::max()));
        }
      }
      scan.start_time_ns = s.have_time ? s.min_time_ns : 0;
      scan.end_time_ns = s.have_time ? s.max_time_ns : 0;
      const double step = step_deg_ > 0.0 ? step_deg_ : kDefaultStepDeg;
      const double gpp = static_cast<double>(std::max(1, groups_per_packet_));
      scan.expected_packets = static_cast<uint32_t>(std::max(1L, std::lround(360.0 / step / gpp)));
      scan.received_packets = static_cast<uint32_t>(std::lround(static_cast<double>(s.groups) / gpp));
      scan.gaps = count_gaps(slot);
      scan.first_azimuth_deg = s.first_azimuth;
      scan.last_azimuth_deg = s.last_azimuth;
    } else {
      scan.points = 0;
    }
    scan.complete = complete && !s.dropped;
    scan.completed_arrival_ns = arrival_ns;
    if (current_ == s.scan) current_ = nullptr;
    s = OpenScan{};
    sink_.publish(scan);
    ++counters_.scans_published;
    if (!scan.complete) ++counters_.scans_incomplete;
  } else {
    s = OpenScan{};
  }
}

void ScanAssembler::end_packet(int64_t arrival_ns) noexcept {
  ++counters_.packets;
  last_arrival_ns_ = arrival_ns;
  if (packet_groups_ > 0) groups_per_packet_ = packet_groups_;
  packet_groups_ = 0;
  have_packet_group_ = false;
  // Oldest first, so scans leave in rotation order.
  std::array<OpenScan*, 2> order = {&open_[0], &open_[1]};
  if (order[1]->rotation < order[0]->rotation) std::swap(order[0], order[1]);
  for (OpenScan* s : order) {
    if (s->active && s->closing) publish(*s, arrival_ns, s->began_at_cut && s->ended_at_cut);
  }
}

void ScanAssembler::flush(int64_t arrival_ns) noexcept {
  std::array<OpenScan*, 2> order = {&open_[0], &open_[1]};
  if (order[1]->rotation < order[0]->rotation) std::swap(order[0], order[1]);
  for (OpenScan* s : order) {
    if (!s->active) continue;
    const bool ended = s->rotation < rotation_;
    rotation_ = std::max(rotation_, s->rotation);
    publish(*s, arrival_ns, s->began_at_cut && ended);
  }
  // The next group starts a new partial rotation; the rotation index keeps counting.
  have_position_ = false;
  group_valid_ = false;
  have_packet_group_ = false;
  packet_groups_ = 0;
  current_ = nullptr;
}

}  // namespace drivable::drivers

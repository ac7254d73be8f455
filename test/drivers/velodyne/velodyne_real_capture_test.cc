// Real captures from shared/data/real/velodyne-* (MANIFEST.md): structural checks that hold for each of them,
// the VeloView reference frame counts quoted in the spec (§2.2, §2.4, §5.1), the 36000-azimuth packets, the
// loss fixture, and a cross-check against nebula's decoding of the dual-return VLP-16 capture.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "drivers/common/scan_assembler.h"
#include "drivers/registry/registry.h"
#include "drivers/velodyne/velodyne.h"
#include "test/drivers/common/pcap_udp.h"
#include "test/support/scan_frame_pool.h"
#include "test/support/test_paths.h"

namespace drivable::drivers {
namespace {

using testing::read_udp;
using testing::UdpRecord;

// Keeps a summary of every scan and gives the frame back, so long captures need few frames.
class SummarySink final : public test::PooledScanSink {
 public:
  SummarySink(const ImageGeometry& g, int frames, std::function<void(const Scan&)> inspect)
      : PooledScanSink(g, frames), inspect_(std::move(inspect)) {}
  void publish(Scan& s) noexcept override {
    scans.push_back(Summary{s.points, s.complete, s.coverage(), s.gaps, s.sequence, s.first_azimuth_deg,
                            s.last_azimuth_deg});
    if (inspect_) inspect_(s);
    release(s);
  }
  struct Summary {
    uint32_t points;
    bool complete;
    double coverage;
    uint32_t gaps;
    uint64_t sequence;
    float first_az, last_az;
  };
  std::vector<Summary> scans;
  [[nodiscard]] int complete_count() const {
    return static_cast<int>(std::count_if(scans.begin(), scans.end(), [](const Summary& s) { return s.complete; }));
  }

 private:
  std::function<void(const Scan&)> inspect_;
};

struct Decoded {
  DecodeCounters decoder;
  AssemblerCounters assembler;
  std::vector<SummarySink::Summary> scans;
  int complete = 0;
  int data_packets_seen = 0;
  uint64_t aux_accepted = 0;
};

Decoded decode_capture(const std::filesystem::path& pcap, const char* model_id, const std::string& calibration,
                       DecoderOptions opt = {}, int layers = 1, std::function<void(const Scan&)> inspect = {},
                       double rpm = 600.0) {
  Decoded d;
  const SensorModel* m = find_model(model_id);
  EXPECT_NE(m, nullptr);
  if (m == nullptr) return d;
  const CalibrationResult cal = load_calibration(*m, calibration);
  EXPECT_TRUE(cal.ok()) << cal.error;
  auto decoder = make_decoder(*m, cal.calibration, opt);
  // Columns sized for `rpm` (600 unless the capture turns slower), so no two groups share a column.
  const ImageGeometry g = make_geometry(cal.calibration, m->columns_at(rpm), layers);
  SummarySink sink(g, 3, std::move(inspect));
  ScanAssembler assembler(g, {}, sink);
  int64_t last = 0;
  for (const UdpRecord& r : read_udp(pcap.string())) {
    last = r.time_ns;
    if (r.dst_port == m->data_port) {
      ++d.data_packets_seen;
      (void)decoder->decode(r.payload, r.time_ns, assembler);
    } else if (r.dst_port == m->aux_port) {
      (void)decoder->decode_aux(r.payload, r.time_ns);
    }
  }
  assembler.flush(last);
  d.decoder = decoder->counters();
  d.assembler = assembler.counters();
  d.scans = sink.scans;
  d.complete = sink.complete_count();
  d.aux_accepted = d.decoder.aux_packets;
  return d;
}

std::string calib(const char* relative) {
  const auto p = ::drivable::test::real_capture(relative);
  return p ? p->string() : std::string();
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

uint64_t rejected(const Decoded& d) {
  uint64_t n = 0;
  for (uint64_t r : d.decoder.rejected) n += r;
  return n;
}

// VeloView's expected frames (veloview__monterey.test, quoted in spec §2.4): 19 frames, 17 full.
// Our cut is per return, not per block, which moves a few returns of the straddling block (§5.1: 1-30 per
// frame); and we drop returns past the model's range and closer than min_range.
TEST(VelodyneRealCapture, MontereyHdl32eRotationsAndPointsPerRotation) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-hdl32e/veloview__monterey-first-100-packets.pcap");
  DecoderOptions opt;
  opt.min_range_m = 0.0f;
  const Decoded d = decode_capture(pcap, "hdl32e", calib("velodyne-hdl32e/calib__ros-velodyne__32db.yaml"), opt);
  EXPECT_EQ(d.data_packets_seen, 2702);
  EXPECT_EQ(d.decoder.data_packets, 2702u);
  EXPECT_EQ(rejected(d), 0u);  // the 36000 block of packet 858 included
  EXPECT_EQ(d.aux_accepted, 299u);
  ASSERT_EQ(d.scans.size(), 19u);
  EXPECT_EQ(d.complete, 17);
  EXPECT_FALSE(d.scans.front().complete);
  EXPECT_FALSE(d.scans.back().complete);
  EXPECT_EQ(d.assembler.pixel_collisions, 0u);
  const std::pair<int, uint32_t> veloview[] = {{0, 27649}, {2, 49485}, {8, 49737}, {11, 49778}, {18, 396}};
  for (const auto& [frame, points] : veloview) {
    const auto& s = d.scans[static_cast<std::size_t>(frame)];
    EXPECT_NEAR(static_cast<double>(s.points), static_cast<double>(points), 40.0 + 0.002 * points) << "frame " << frame;
  }
  uint64_t total = 0;
  for (const auto& s : d.scans) total += s.points;
  EXPECT_EQ(total, d.decoder.points);
  for (std::size_t i = 1; i + 1 < d.scans.size(); ++i) {
    EXPECT_EQ(d.scans[i].sequence, d.scans[i - 1].sequence + 1);
    EXPECT_GT(d.scans[i].coverage, 0.97) << i;
    EXPECT_EQ(d.scans[i].gaps, 0u) << i;
  }
}

// Roof-mounted HDL-32E (MANIFEST: about 1.9 to 2.3 m): the steepest beams see the road; the height below the
// sensor from their median z must agree with that, and the ground ring radius with h / tan(elevation).
TEST(VelodyneRealCapture, Hdl32eGroundRingMatchesRoofMount) {
  for (const char* file : {"velodyne-hdl32e/veloview__monterey-first-100-packets.pcap",
                           "velodyne-hdl32e/rust-lidar-utils__hdl32_example.pcap"}) {
    DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, file);
    std::vector<double> heights, ratios;
    const auto inspect = [&](const Scan& s) {
      if (!s.complete) return;
      const RangeImage& im = s.image;
      for (int row = 0; row < 4; ++row) {
        std::vector<double> z, radius;
        for (int col = 0; col < im.cols; ++col) {
          const auto i = static_cast<std::size_t>(im.index(0, row, col));
          if (!im.has_return(static_cast<int>(i))) continue;
          z.push_back(-im.z[i]);
          radius.push_back(std::hypot(im.x[i], im.y[i]));
        }
        const double h = median(z);
        const double elev = -im.row_elevation_deg[static_cast<std::size_t>(row)] * std::numbers::pi / 180.0;
        heights.push_back(h);
        ratios.push_back(median(radius) / (h / std::tan(elev)));
      }
    };
    const Decoded d = decode_capture(pcap, "hdl32e", calib("velodyne-hdl32e/calib__ros-velodyne__32db.yaml"), {},
                                     1, inspect);
    ASSERT_GT(d.complete, 0) << file;
    const double h = median(heights);
    EXPECT_GT(h, 1.8) << file;
    EXPECT_LT(h, 2.4) << file;
    EXPECT_NEAR(median(ratios), 1.0, 0.05) << file;
  }
}

// Rows are the lasers by ascending elevation, and each point's own elevation agrees with its row's.
TEST(VelodyneRealCapture, RowsOrderedByElevation) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-hdl32e/rust-lidar-utils__hdl32_example.pcap");
  long checked = 0, off = 0;
  bool ordered = true;
  const auto inspect = [&](const Scan& s) {
    const RangeImage& im = s.image;
    for (int row = 1; row < im.rows; ++row) {
      ordered = ordered && im.row_elevation_deg[static_cast<std::size_t>(row - 1)] <
                               im.row_elevation_deg[static_cast<std::size_t>(row)];
    }
    for (int row = 0; row < im.rows; ++row) {
      for (int col = 0; col < im.cols; col += 7) {
        const auto i = static_cast<std::size_t>(im.index(0, row, col));
        if (!im.has_return(static_cast<int>(i))) continue;
        const double e = std::atan2(im.z[i], std::hypot(im.x[i], im.y[i])) * 180.0 / std::numbers::pi;
        ++checked;
        if (std::fabs(e - im.row_elevation_deg[static_cast<std::size_t>(row)]) > 0.01) ++off;
      }
    }
  };
  (void)decode_capture(pcap, "hdl32e", calib("velodyne-hdl32e/calib__veloview__HDL-32.xml"), {}, 1, inspect);
  EXPECT_TRUE(ordered);
  EXPECT_GT(checked, 10000);
  EXPECT_EQ(off, 0);
}

// VeloView's expected frames for the 20 Hz VLP-16 capture (spec §2.2): 52 frames, 50 full; counts of frames
// 0, 2, 16, 51.
TEST(VelodyneRealCapture, VeloviewVlp16RotationsAndPoints) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-vlp16/veloview__vlp-16-test-90deg-1-50-frames.pcap");
  DecoderOptions opt;
  opt.min_range_m = 0.0f;
  const Decoded d = decode_capture(pcap, "vlp16", calib("velodyne-vlp16/calib__veloview__VLP-16.xml"), opt);
  EXPECT_EQ(rejected(d), 0u);
  EXPECT_GT(d.decoder.model_byte_mismatch, 0u);  // it says 0x21 (HDL-32E): a warning, not a rejection
  ASSERT_EQ(d.scans.size(), 52u);
  EXPECT_EQ(d.complete, 50);
  const std::pair<int, uint32_t> veloview[] = {{0, 5736}, {2, 13898}, {16, 13860}, {51, 274}};
  for (const auto& [frame, points] : veloview) {
    EXPECT_NEAR(static_cast<double>(d.scans[static_cast<std::size_t>(frame)].points), static_cast<double>(points),
                40.0 + 0.002 * points)
        << "frame " << frame;
  }
  EXPECT_EQ(d.assembler.pixel_collisions, 0u);
}

struct CountCase {
  const char* file;
  const char* model;
  const char* calibration;
  int full_rotations;  // MANIFEST.md
  double min_rpm = 590.0;  // columns sized for this spin rate (the 600 rpm units turn at 596-603)
};

TEST(VelodyneRealCapture, FullRotationCountsMatchTheManifest) {
  const CountCase cases[] = {
      {"velodyne-vlp16/einride__recording.DERIVED.pcap", "vlp16", "velodyne-vlp16/calib__ros-velodyne__VLP16db.yaml", 12},
      {"velodyne-vlp16/mrpt__sample_velodyne_vlp16_gps.pcap", "vlp16", "", 3},
      {"velodyne-vlp16/rust-lidar-utils__velodyne_example.pcap", "vlp16", "", 0},
      {"velodyne-vlp16/rust-lidar-utils__velodyne_vlp16.pcap", "vlp16", "", 0},
      {"velodyne-vlp16/nebula__vlp16_1673400471837873222.DERIVED.pcap", "vlp16", "velodyne-vlp16/calib__nebula__VLP16.yaml", 3},
      {"velodyne-hdl32e/mrpt__sample_velodyne_hdl32.pcap", "hdl32e", "", 2, 500.0},  // about 9 Hz
      {"velodyne-hdl32e/rust-lidar-utils__hdl32_example.pcap", "hdl32e", "", 5},
      {"velodyne-hdl32e/rust-lidar-utils__velodyne_vlp32__actually_HDL-32E.pcap", "hdl32e", "", 0},
  };
  for (const CountCase& c : cases) {
    DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, c.file);
    const Decoded d =
        decode_capture(pcap, c.model, c.calibration[0] ? calib(c.calibration) : std::string(), {}, 1, {}, c.min_rpm);
    EXPECT_EQ(d.complete, c.full_rotations) << c.file;
    EXPECT_EQ(rejected(d), 0u) << c.file;
    EXPECT_EQ(static_cast<int>(d.decoder.data_packets), d.data_packets_seen) << c.file;
    // Azimuth jitter can still put three groups into two columns now and then: at most 1 in 10^4 returns.
    EXPECT_LE(static_cast<double>(d.assembler.pixel_collisions), 1e-4 * static_cast<double>(d.decoder.points)) << c.file;
    // Full rotations hold a whole turn with no loss: coverage near 1, no gaps.
    for (const auto& s : d.scans) {
      if (!s.complete) continue;
      EXPECT_GT(s.coverage, 0.97) << c.file;
      EXPECT_LT(s.coverage, 1.03) << c.file;
      EXPECT_EQ(s.gaps, 0u) << c.file;
    }
  }
}

// The 36000 block (spec §2.1: monterey data packet 858, block 4) is 0 degrees; 36001 is rejected.
TEST(VelodyneRealCapture, Azimuth36000PacketIsAcceptedAndPastItRejected) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-hdl32e/veloview__monterey-first-100-packets.pcap");
  std::vector<UdpRecord> data;
  for (auto& r : read_udp(pcap.string())) {
    if (r.dst_port == 2368) data.push_back(std::move(r));
  }
  ASSERT_GT(data.size(), 858u);
  std::vector<uint8_t> pkt = data[857].payload;
  ASSERT_EQ(pkt[402] | (pkt[403] << 8), 36000);
  const SensorModel& m = *find_model("hdl32e");
  const ImageGeometry g = make_geometry(m.nominal, m.columns_at(600), 1);
  SummarySink sink(g, 2, {});
  {
    ScanAssembler a(g, {}, sink);
    auto dec = make_decoder(m, m.nominal, {});
    EXPECT_EQ(dec->decode(data[856].payload, 0, a), PacketError::kNone);
    EXPECT_EQ(dec->decode(pkt, 1, a), PacketError::kNone);
    EXPECT_EQ(dec->decode(data[858].payload, 2, a), PacketError::kNone);
    // The wrap happened once, inside packet 858.
    a.flush(3);
    ASSERT_EQ(sink.scans.size(), 2u);
    EXPECT_EQ(sink.scans[1].points + sink.scans[0].points, dec->counters().points);
  }
  pkt[402] = 0xA1;  // 36001 = 0x8CA1
  auto dec = make_decoder(m, m.nominal, {});
  ScanAssembler a(g, {}, sink);
  EXPECT_EQ(dec->decode(pkt, 0, a), PacketError::kBadAzimuth);
  EXPECT_EQ(dec->counters().rejected[static_cast<std::size_t>(PacketError::kBadAzimuth)], 1u);
}

// btlad: 41 data packets over 0.36 s (a full stream would be ~274), position packets and an ARP frame mixed in.
TEST(VelodyneRealCapture, LossyCaptureGivesPartialScansWithGaps) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-vlp16/btlad__my.pcap");
  int skipped = 0;
  (void)read_udp(pcap.string(), &skipped);
  EXPECT_EQ(skipped, 1);  // the ARP frame
  const Decoded d = decode_capture(pcap, "vlp16", "");
  EXPECT_EQ(d.data_packets_seen, 41);
  EXPECT_EQ(d.decoder.data_packets, 41u);
  EXPECT_EQ(d.aux_accepted, 36u);
  EXPECT_EQ(d.complete, 0);
  ASSERT_GE(d.scans.size(), 1u);
  uint32_t gaps = 0;
  for (const auto& s : d.scans) {
    EXPECT_LT(s.coverage, 0.5);
    gaps += s.gaps;
  }
  EXPECT_GE(gaps, 2u);
}

// nebula's decoding of the last scan of the dual-return capture (MANIFEST: a cross-check, not ground truth):
// point counts close, and matched points (same laser, same range, nearest azimuth) within 2 cm.
struct PcdPoint {
  float x, y, z;
  uint8_t intensity, return_type;
  uint16_t channel;
  float azimuth, elevation, distance;
  uint32_t time;
};

std::vector<PcdPoint> read_pcd(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    if (line.rfind("POINTS ", 0) == 0) n = std::stoul(line.substr(7));
    if (line.rfind("DATA ", 0) == 0) break;
  }
  std::vector<PcdPoint> pts(n);
  std::vector<char> rec(32);
  for (std::size_t i = 0; i < n && in.read(rec.data(), 32); ++i) {
    PcdPoint& p = pts[i];
    std::memcpy(&p.x, &rec[0], 4);
    std::memcpy(&p.y, &rec[4], 4);
    std::memcpy(&p.z, &rec[8], 4);
    p.intensity = static_cast<uint8_t>(rec[12]);
    p.return_type = static_cast<uint8_t>(rec[13]);
    std::memcpy(&p.channel, &rec[14], 2);
    std::memcpy(&p.azimuth, &rec[16], 4);
    std::memcpy(&p.elevation, &rec[20], 4);
    std::memcpy(&p.distance, &rec[24], 4);
    std::memcpy(&p.time, &rec[28], 4);
  }
  return pts;
}

TEST(VelodyneRealCapture, DualReturnVlp16AgreesWithNebula) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-vlp16/nebula__vlp16_1673400471837873222.DERIVED.pcap");
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcd, "velodyne-vlp16/nebula__vlp16_decoded_1673400472138016708.pcd");
  const std::vector<PcdPoint> ref = read_pcd(pcd);
  ASSERT_EQ(ref.size(), 14831u);
  // Our points of the last two rotations (nebula's cut is per packet, so its scan straddles ours).
  struct Ours {
    float x, y, z, range, azimuth;
    int ring;  // nebula's `channel` is the ring (row by elevation), not the laser id
  };
  std::vector<std::vector<Ours>> rotations;
  const auto inspect = [&](const Scan& s) {
    std::vector<Ours> pts;
    const RangeImage& im = s.image;
    for (int layer = 0; layer < im.layers; ++layer) {
      for (int row = 0; row < im.rows; ++row) {
        for (int col = 0; col < im.cols; ++col) {
          const auto i = static_cast<std::size_t>(im.index(layer, row, col));
          if (!im.has_return(static_cast<int>(i))) continue;
          pts.push_back({im.x[i], im.y[i], im.z[i], im.range_m[i], im.azimuth_deg[i], row});
        }
      }
    }
    rotations.push_back(std::move(pts));
  };
  DecoderOptions opt;
  opt.dual_layers = true;
  opt.min_range_m = 0.0f;
  const Decoded d = decode_capture(pcap, "vlp16", calib("velodyne-vlp16/calib__nebula__VLP16.yaml"), opt, 2, inspect);
  EXPECT_EQ(rejected(d), 0u);
  ASSERT_GE(rotations.size(), 3u);
  // The capture is four rotations long; match against all of them (nebula cuts per packet, ours per return).
  std::vector<Ours> ours;
  for (const auto& r : rotations) ours.insert(ours.end(), r.begin(), r.end());
  std::size_t last_full = 0;
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    if (d.scans[i].complete) last_full = i;
  }
  std::vector<std::vector<const Ours*>> by_ring(16);
  for (const Ours& o : ours) by_ring[static_cast<std::size_t>(o.ring)].push_back(&o);
  long matched = 0, within = 0;
  for (const PcdPoint& p : ref) {
    if (p.channel >= 16) continue;
    const Ours* best = nullptr;
    double best_d = 1e9;
    for (const Ours* o : by_ring[p.channel]) {
      if (std::fabs(o->range - p.distance) > 0.003f) continue;
      const double dd = std::hypot(o->x - p.x, o->y - p.y, o->z - p.z);
      if (dd < best_d) {
        best_d = dd;
        best = o;
      }
    }
    if (best == nullptr) continue;
    ++matched;
    if (best_d < 0.02) ++within;
  }
  std::printf("nebula cross-check: %zu reference points, %ld matched, %ld within 2 cm; last full rotation %zu points\n",
              ref.size(), matched, within, rotations[last_full].size());
  EXPECT_GT(matched, static_cast<long>(ref.size() * 0.98));
  EXPECT_GT(within, static_cast<long>(matched * 0.98));  // spec §2.2: 99.28 % with nebula's own last-pair quirk
  // Point counts: our last full rotation against nebula's scan.
  EXPECT_NEAR(static_cast<double>(rotations[last_full].size()), static_cast<double>(ref.size()),
              0.05 * static_cast<double>(ref.size()));
}

}  // namespace
}  // namespace drivable::drivers

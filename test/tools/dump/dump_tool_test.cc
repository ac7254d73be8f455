// drivable-dump run as a program: on a synthetic capture whose points are known (HDL-32E packets from the registry's
// encoder, framed by PcapWriter, with foreign traffic mixed in), on the real Monterey HDL-32E capture (the issue's
// command line; rotation counts from VeloView's expected output in MANIFEST; ground ring height from the roof
// mounting MANIFEST gives), and on bad input (exit status and messages).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "drivers/common/packet.h"
#include "drivers/common/pcap_writer.h"
#include "drivers/registry/registry.h"
#include "test/support/process.h"
#include "test/support/test_paths.h"

namespace drivable::tools::dump {
namespace {

using namespace std::chrono_literals;

constexpr const char* kHeader = "rotation,ring,column,azimuth_deg,elevation_deg,range_m,x,y,z,intensity,return,time_ns";
constexpr double kPi = 3.14159265358979323846;

std::string dump_binary() { return (test::binary_dir() / "tools" / "drivable-dump").string(); }

struct Row {
  long rotation = 0;
  int ring = 0, column = 0;
  double azimuth_deg = 0, elevation_deg = 0, range_m = 0, x = 0, y = 0, z = 0;
  int intensity = 0, ret = 0;
  long long time_ns = 0;
};

struct Csv {
  std::string header;
  std::vector<Row> rows;
};

Csv read_csv(const std::filesystem::path& path) {
  Csv c;
  std::ifstream in(path);
  std::getline(in, c.header);
  std::string line;
  while (std::getline(in, line)) {
    const char* p = line.c_str();
    char* end = nullptr;
    bool ok = true;
    // Each field must be followed by ',' (the last one by the end of the line).
    const auto next_int = [&](auto& v) {
      v = static_cast<std::remove_reference_t<decltype(v)>>(std::strtoll(p, &end, 10));
      ok = ok && end != p && (*end == ',' || *end == '\0');
      p = *end == ',' ? end + 1 : end;
    };
    const auto next_real = [&](double& v) {
      v = std::strtod(p, &end);
      ok = ok && end != p && (*end == ',' || *end == '\0');
      p = *end == ',' ? end + 1 : end;
    };
    Row r;
    next_int(r.rotation);
    next_int(r.ring);
    next_int(r.column);
    next_real(r.azimuth_deg);
    next_real(r.elevation_deg);
    next_real(r.range_m);
    next_real(r.x);
    next_real(r.y);
    next_real(r.z);
    next_int(r.intensity);
    next_int(r.ret);
    next_int(r.time_ns);
    EXPECT_TRUE(ok && *p == '\0') << "bad row: " << line;
    c.rows.push_back(r);
  }
  return c;
}

test::ProcessResult run_dump(const std::vector<std::string>& args) {
  std::vector<std::string> argv(args.size() + 1);
  argv[0] = dump_binary();
  std::copy(args.begin(), args.end(), argv.begin() + 1);
  return test::run_process(argv, 60s);
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("drivable-dump-test-" + std::to_string(::getpid()) + "-" + name);
}

// The points each summary line reports, by rotation.
std::map<long, long> summary_points(const std::string& text) {
  std::map<long, long> points;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    long rot = 0, pts = 0;
    if (std::sscanf(line.c_str(), "rotation %ld: points %ld", &rot, &pts) == 2) points[rot] = pts;
  }
  return points;
}

// The number after `name` in the counters the summary prints ("..., pixel_collisions 12, ..."); 0 if absent.
long counter(const std::string& text, const std::string& name) {
  const std::size_t at = text.find(name + " ");
  return at == std::string::npos ? 0 : std::stol(text.substr(at + name.size() + 1));
}

// Checks that hold for any decoded rotation in the sensor frame: x y z agree with range, azimuth (clockwise from
// x, so y = -r cos(el) sin(az)) and the row's elevation; rows are sorted by elevation; no pixel appears twice.
void expect_consistent_geometry(const Csv& csv, int rows, double tolerance_m) {
  std::map<int, double> ring_elevation;
  std::vector<int64_t> pixels;  // (rotation, ring, column, return) packed, checked for duplicates below
  pixels.reserve(csv.rows.size());
  std::size_t bad_xyz = 0;
  for (const Row& r : csv.rows) {
    ASSERT_GE(r.ring, 0);
    ASSERT_LT(r.ring, rows);
    ASSERT_GT(r.range_m, 0.0);
    auto [it, fresh] = ring_elevation.emplace(r.ring, r.elevation_deg);
    EXPECT_NEAR(it->second, r.elevation_deg, 1e-6) << "ring " << r.ring << " has two elevations";
    pixels.push_back(((static_cast<int64_t>(r.rotation) * 256 + r.ring) * 65536 + r.column) * 2 + r.ret);
    const double el = r.elevation_deg * kPi / 180.0, az = r.azimuth_deg * kPi / 180.0;
    const double ex = r.range_m * std::cos(el) * std::cos(az), ey = -r.range_m * std::cos(el) * std::sin(az),
                 ez = r.range_m * std::sin(el);
    if (std::hypot(r.x - ex, r.y - ey, r.z - ez) > tolerance_m) ++bad_xyz;
  }
  EXPECT_EQ(bad_xyz, 0u) << "points whose x y z disagree with range/azimuth/elevation";
  std::sort(pixels.begin(), pixels.end());
  EXPECT_EQ(std::adjacent_find(pixels.begin(), pixels.end()), pixels.end()) << "a pixel written twice";
  double previous = -91.0;
  for (const auto& [ring, elevation] : ring_elevation) {
    EXPECT_GT(elevation, previous) << "ring " << ring << " not above the ring below";
    previous = elevation;
  }
}

// ---- synthetic capture with known points ---------------------------------------------------------------------

// An HDL-32E at 600 rpm starting at azimuth 90 degrees, 2.2 turns: rotation 0 (90..360) and 2 (0..162) are partial,
// rotation 1 is complete. Range and intensity follow a rule the test can invert from each CSV row.
struct Scene {
  static constexpr double kStartDeg = 90.0;
  static constexpr double kTurns = 2.2;
  static constexpr int64_t kT0 = 1'700'000'000'000'000'000LL;
  const drivers::SensorModel* model = drivers::find_model("hdl32e");
  double step_deg() const { return 360.0 * (600.0 / 60.0) * model->group_period_us * 1e-6; }
  int groups() const { return static_cast<int>(kTurns * 360.0 / step_deg()); }
  static double range_of(int laser, double azimuth_deg) {
    if (laser == 7 && azimuth_deg >= 100.0 && azimuth_deg < 110.0) return 0.0;  // a sector without returns
    // Smooth across the 360/0 wrap, where a laser fired after the group's wrap carries an azimuth past 0.
    return 5.0 + 0.3 * laser + 0.5 * (1.0 - std::cos(azimuth_deg * kPi / 180.0));
  }
  static int intensity_of(int laser) { return 10 + laser; }
};

struct SyntheticCapture {
  std::filesystem::path path;
  std::vector<uint64_t> record_offsets;  // byte offset of each record, from the writer's byte count
  std::size_t data_records = 0;
  long encoded_returns = 0;  // (group, laser) pairs with a return
};

SyntheticCapture write_scene(const std::string& name) {
  Scene scene;
  SyntheticCapture cap;
  cap.path = temp_path(name);
  auto encoder = drivers::make_encoder(*scene.model, scene.model->nominal, false);
  EXPECT_TRUE(encoder);
  std::vector<drivers::EncodedPacket> packets;
  const int lasers = scene.model->lasers;
  std::vector<float> range(static_cast<std::size_t>(lasers));
  std::vector<uint8_t> intensity(static_cast<std::size_t>(lasers));
  for (int g = 0; g < scene.groups(); ++g) {
    const double az = std::fmod(Scene::kStartDeg + g * scene.step_deg(), 360.0);
    for (int l = 0; l < lasers; ++l) {
      range[static_cast<std::size_t>(l)] = static_cast<float>(Scene::range_of(l, az));
      cap.encoded_returns += Scene::range_of(l, az) > 0.0;
      intensity[static_cast<std::size_t>(l)] = static_cast<uint8_t>(Scene::intensity_of(l));
    }
    drivers::GroupReturns group;
    group.azimuth_deg = static_cast<float>(az);
    group.time_ns = Scene::kT0 + std::llround(g * scene.model->group_period_us * 1000.0);
    group.range_m = range;
    group.intensity = intensity;
    encoder->add_group(group, packets);
  }
  encoder->finish(packets);
  encoder->aux_packets(Scene::kT0 + 1000, packets);

  drivers::PcapWriter w(cap.path.string());
  drivers::Packet meta;
  meta.src_ip = drivers::ipv4(192, 168, 1, 201);
  meta.dst_ip = drivers::ipv4(255, 255, 255, 255);
  for (const auto& p : packets) {
    cap.record_offsets.push_back(w.counters().bytes);
    meta.payload = p.payload;
    meta.time_ns = p.time_ns;
    meta.src_port = meta.dst_port = p.port;
    EXPECT_TRUE(w.write_udp(meta));
    cap.data_records += p.port == scene.model->data_port;
  }
  // Traffic that is not the sensor's: a UDP datagram to another port and an ARP frame.
  const std::vector<uint8_t> other(100, 0xEE);
  meta.payload = other;
  meta.dst_port = 9999;
  EXPECT_TRUE(w.write_udp(meta));
  std::vector<uint8_t> arp(42, 0);
  arp[12] = 0x08;
  arp[13] = 0x06;
  EXPECT_TRUE(w.write_frame(arp, meta.time_ns));
  EXPECT_TRUE(w.close());
  return cap;
}

class DumpSynthetic : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { capture_ = new SyntheticCapture(write_scene("scene.pcap")); }
  static void TearDownTestSuite() {
    std::filesystem::remove(capture_->path);
    delete capture_;
  }
  static SyntheticCapture* capture_;
};
SyntheticCapture* DumpSynthetic::capture_ = nullptr;

TEST_F(DumpSynthetic, RowsReproduceTheEncodedPoints) {
  ASSERT_TRUE(std::filesystem::exists(dump_binary())) << dump_binary() << " not built";
  Scene scene;
  const auto csv_path = temp_path("scene.csv");
  const auto r = run_dump({"--pcap", capture_->path.string(), "--sensor", "hdl32e", "--csv", csv_path.string(),
                           "--summary"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = read_csv(csv_path);
  std::filesystem::remove(csv_path);
  EXPECT_EQ(csv.header, kHeader);
  ASSERT_FALSE(csv.rows.empty());

  // Laser of each row from the built-in elevation table (HDL-32E elevations are all distinct).
  const drivers::Calibration& cal = scene.model->nominal;
  std::map<long, long> rows_per_rotation;
  std::size_t wrong_range = 0, wrong_intensity = 0, wrong_time = 0, in_empty_sector = 0;
  for (const Row& row : csv.rows) {
    int laser = -1;
    for (int l = 0; l < cal.lasers; ++l) {
      if (std::abs(cal.laser[static_cast<std::size_t>(l)].elevation_deg - row.elevation_deg) < 0.002) laser = l;
    }
    ASSERT_GE(laser, 0) << "elevation " << row.elevation_deg << " is no laser's";
    ++rows_per_rotation[row.rotation];
    if (laser == 7 && row.azimuth_deg > 100.5 && row.azimuth_deg < 109.5) ++in_empty_sector;
    // Range resolution 2 mm plus at most 0.0087 m/deg x the azimuth difference between group and laser firing.
    if (std::abs(row.range_m - Scene::range_of(laser, row.azimuth_deg)) > 0.004) ++wrong_range;
    if (row.intensity != Scene::intensity_of(laser)) ++wrong_intensity;
    // Group index from the unwrapped azimuth; the point time must lie within a few groups of that group's time.
    const double unwrapped = static_cast<double>(row.rotation) * 360.0 + row.azimuth_deg - Scene::kStartDeg;
    const double t = static_cast<double>(Scene::kT0) + unwrapped / scene.step_deg() * scene.model->group_period_us * 1e3;
    if (std::abs(static_cast<double>(row.time_ns) - t) > 3 * scene.model->group_period_us * 1e3) ++wrong_time;
  }
  EXPECT_EQ(wrong_range, 0u);
  EXPECT_EQ(wrong_intensity, 0u);
  EXPECT_EQ(wrong_time, 0u);
  EXPECT_EQ(in_empty_sector, 0u) << "pixels without a return must not be written";
  // Only the complete rotation 1, holding nearly every group of a turn for each laser. The columns
  // are sized for exactly this spin rate, so azimuths quantised to 0.01 degree put some returns into a taken
  // pixel (the assembler keeps the first and counts a collision, see docs/drivers.md): allow 2 %.
  ASSERT_EQ(rows_per_rotation.size(), 1u);
  EXPECT_EQ(rows_per_rotation.begin()->first, 1);
  const double per_turn = 360.0 / scene.step_deg() * scene.model->lasers;
  for (const auto& [rotation, n] : rows_per_rotation) {
    EXPECT_GT(static_cast<double>(n), 0.98 * per_turn) << "rotation " << rotation;
    EXPECT_LE(static_cast<double>(n), per_turn + scene.model->lasers) << "rotation " << rotation;
  }
  expect_consistent_geometry(csv, scene.model->lasers, 0.002);
  // The summary counts the same points and names the foreign traffic it skipped.
  const auto summary = summary_points(r.out);
  EXPECT_EQ(summary.at(1), rows_per_rotation.at(1));
  EXPECT_NE(r.out.find("other_port 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("decoder: " + std::to_string(capture_->data_records) + " data packets"), std::string::npos)
      << "every data record decoded: " << r.out;
  EXPECT_NE(r.out.find("non_ip 1"), std::string::npos) << r.out;
}

TEST_F(DumpSynthetic, RotationsLimitAndPartialRotations) {
  const auto csv_path = temp_path("scene-partial.csv");
  auto r = run_dump({"--pcap", capture_->path.string(), "--sensor", "hdl32e", "--csv", csv_path.string(),
                     "--include-partial", "--rotations", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = read_csv(csv_path);
  std::filesystem::remove(csv_path);
  std::set<long> rotations;
  double first_azimuth_of_0 = 360.0;
  for (const Row& row : csv.rows) {
    rotations.insert(row.rotation);
    if (row.rotation == 0) first_azimuth_of_0 = std::min(first_azimuth_of_0, row.azimuth_deg);
  }
  EXPECT_EQ(rotations, (std::set<long>{0, 1}));
  EXPECT_NEAR(first_azimuth_of_0, Scene::kStartDeg, 0.5);  // the partial first turn starts where the capture does

  // Summary only: every rotation, marked complete or partial, nothing on stdout but the summary.
  r = run_dump({"--pcap", capture_->path.string(), "--sensor", "hdl32e", "--summary", "--include-partial"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find(kHeader), std::string::npos);
  const auto points = summary_points(r.out);
  EXPECT_EQ(points.size(), 3u) << r.out;
  // Every encoded return is accounted for: in a rotation, or dropped and counted by the assembler.
  long in_rotations = 0;
  for (const auto& [rotation, n] : points) in_rotations += n;
  const std::size_t dec = r.out.find("aux packets, ");
  ASSERT_NE(dec, std::string::npos) << r.out;
  const long decoded = std::stol(r.out.substr(dec + 13));
  EXPECT_EQ(decoded, capture_->encoded_returns) << r.out;
  EXPECT_EQ(in_rotations + counter(r.out, "pixel_collisions") + counter(r.out, "returns_late"), decoded) << r.out;
  EXPECT_LT(counter(r.out, "pixel_collisions"), decoded / 50) << r.out;
  EXPECT_NE(r.out.find("rotation 2: "), std::string::npos);
  EXPECT_NE(r.out.find("partial"), std::string::npos);
}

TEST_F(DumpSynthetic, CsvOnStdoutByDefault) {
  const auto r = run_dump({"--pcap", capture_->path.string(), "--sensor", "hdl32e", "--rotations", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), kHeader);
  EXPECT_GT(std::count(r.out.begin(), r.out.end(), '\n'), 60000);
}

TEST_F(DumpSynthetic, TruncatedCaptureNamesRecordAndOffset) {
  // Cut 100 bytes into the 350th record: rotation 1 (records ~136..317) is complete before the damage.
  ASSERT_GT(capture_->record_offsets.size(), 350u);
  const uint64_t offset = capture_->record_offsets[349];
  const auto cut = temp_path("scene-cut.pcap");
  std::filesystem::copy_file(capture_->path, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, offset + 100);
  const auto csv_path = temp_path("scene-cut.csv");
  const auto r = run_dump({"--pcap", cut.string(), "--sensor", "hdl32e", "--csv", csv_path.string()});
  std::filesystem::remove(cut);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("record 350"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("offset " + std::to_string(offset)), std::string::npos) << r.err;
  const Csv csv = read_csv(csv_path);
  std::filesystem::remove(csv_path);
  EXPECT_EQ(csv.header, kHeader);
  ASSERT_FALSE(csv.rows.empty());
  EXPECT_EQ(csv.rows.front().rotation, 1);
  EXPECT_EQ(csv.rows.back().rotation, 1);
}

// ---- bad input -----------------------------------------------------------------------------------------------

TEST(DumpErrors, UnknownModelMissingFileGarbageAndBadCalibration) {
  ASSERT_TRUE(std::filesystem::exists(dump_binary())) << dump_binary() << " not built";
  const auto garbage = temp_path("garbage.pcap");
  {
    std::ofstream g(garbage, std::ios::binary);
    g << "this is not a capture file at all, just text";
  }
  auto r = run_dump({"--pcap", garbage.string(), "--sensor", "no-such-lidar"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown sensor model 'no-such-lidar'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("vlp16"), std::string::npos) << "the message lists the known models: " << r.err;

  r = run_dump({"--pcap", "/nonexistent/capture.pcap", "--sensor", "vlp16"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/capture.pcap"), std::string::npos) << r.err;

  r = run_dump({"--pcap", garbage.string(), "--sensor", "vlp16"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not a pcap"), std::string::npos) << r.err;

  r = run_dump({"--pcap", garbage.string(), "--sensor", "vlp16", "--calibration", "/nonexistent/cal.yaml"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("calibration"), std::string::npos) << r.err;
  std::filesystem::remove(garbage);

  r = run_dump({"--sensor", "vlp16"});  // --pcap is required
  EXPECT_NE(r.exit_code, 0);
}

// ---- real captures -------------------------------------------------------------------------------------------

TEST(DumpReal, MontereyHdl32eTwoRotationsAsTheIssueRunsIt) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-hdl32e/veloview__monterey-first-100-packets.pcap");
  DRIVABLE_REQUIRE_REAL_CAPTURE(calib, "velodyne-hdl32e/calib__ros-velodyne__32db.yaml");
  const auto csv_path = temp_path("monterey.csv");
  const auto r = run_dump({"--pcap", pcap.string(), "--sensor", "hdl32e", "--calibration", calib.string(),
                           "--rotations", "2", "--csv", csv_path.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = read_csv(csv_path);
  std::filesystem::remove(csv_path);
  EXPECT_EQ(csv.header, kHeader);
  std::map<long, std::vector<const Row*>> by_rotation;
  for (const Row& row : csv.rows) by_rotation[row.rotation].push_back(&row);
  ASSERT_EQ(by_rotation.size(), 2u);
  for (const auto& [rotation, rows] : by_rotation) {
    // A turn at about 11.7 Hz (MANIFEST) lasts about 85 ms; HDL-32E: 32 lasers x ~1850 firings at most.
    long long t_min = rows.front()->time_ns, t_max = t_min;
    std::vector<double> ground_z;
    for (const Row* row : rows) {
      t_min = std::min(t_min, row->time_ns);
      t_max = std::max(t_max, row->time_ns);
      if (row->ring == 0) ground_z.push_back(row->z);
    }
    EXPECT_GT(t_max - t_min, 75'000'000) << rotation;
    EXPECT_LT(t_max - t_min, 95'000'000) << rotation;
    EXPECT_GT(rows.size(), 40000u) << rotation;
    EXPECT_LT(rows.size(), 32u * 1900u) << rotation;
    // The lowest ring sees the road: its median height is minus the roof mounting height (1.9 to 2.3 m).
    ASSERT_FALSE(ground_z.empty());
    std::nth_element(ground_z.begin(), ground_z.begin() + static_cast<long>(ground_z.size() / 2), ground_z.end());
    const double median = ground_z[ground_z.size() / 2];
    EXPECT_GT(median, -2.4) << rotation;
    EXPECT_LT(median, -1.8) << rotation;
  }
  expect_consistent_geometry(csv, 32, 0.002);
}

struct RotationCount {
  const char* file;
  const char* model;
  std::size_t rotations;  // complete + partial
  std::size_t complete;
};

class DumpRotationCounts : public ::testing::TestWithParam<RotationCount> {};

TEST_P(DumpRotationCounts, MatchManifest) {
  const RotationCount& c = GetParam();
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, c.file);
  const auto r = run_dump({"--pcap", pcap.string(), "--sensor", c.model, "--summary", "--include-partial"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(summary_points(r.out).size(), c.rotations) << r.out;
  std::size_t complete = 0;
  for (std::size_t at = r.out.find(", complete"); at != std::string::npos; at = r.out.find(", complete", at + 1)) {
    ++complete;
  }
  EXPECT_EQ(complete, c.complete) << r.out;
}

// VeloView expects 19 frames (17 full + 2 partial) for Monterey and 52 (50 + 2) for the 90-degree VLP-16 capture;
// the Helios capture has 5 azimuth wraps, 4 full turns (all from MANIFEST).
INSTANTIATE_TEST_SUITE_P(
    Real, DumpRotationCounts,
    ::testing::Values(
        RotationCount{"velodyne-hdl32e/veloview__monterey-first-100-packets.pcap", "hdl32e", 19, 17},
        RotationCount{"velodyne-vlp16/veloview__vlp-16-test-90deg-1-50-frames.pcap", "vlp16", 52, 50},
        RotationCount{"robosense-helios/nebula__helios_rosbag2_2023_08_03-11_02_46.DERIVED.pcap", "rs-helios", 6, 4}),
    [](const auto& count) {
      std::string name = count.param.model;
      std::replace(name.begin(), name.end(), '-', '_');
      return name;
    });

TEST(DumpReal, TruncatedRealCaptureExitsWithRecordAndOffset) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-vlp16/btlad__my.pcap");
  const auto r = run_dump({"--pcap", pcap.string(), "--sensor", "vlp16", "--summary", "--include-partial"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("record 79"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("offset 72426"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("non_ip 1"), std::string::npos) << "the ARP frame is counted: " << r.out;
}

}  // namespace
}  // namespace drivable::tools::dump

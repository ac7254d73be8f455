#include "pipeline/runtime/pose_provider.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "pipeline/output/asio.h"
#include "pipeline/output/grid_protocol.h"

namespace drivable::pipeline::runtime {

namespace le = output::le;

const char* to_string(PoseSource s) noexcept {
  switch (s) {
    case PoseSource::kNone: return "none";
    case PoseSource::kCsv: return "poses.csv";
    case PoseSource::kUdp: return "udp";
  }
  return "?";
}

namespace {

double lerp_angle(double a, double b, double f) noexcept {
  double d = std::remainder(b - a, 2.0 * std::numbers::pi);  // shortest signed difference, (-pi, pi]
  return std::remainder(a + f * d, 2.0 * std::numbers::pi);
}

}  // namespace

EgoPose interpolate_pose(const EgoPose& a, const EgoPose& b, int64_t t) noexcept {
  if (b.time_ns <= a.time_ns) return a;
  const int64_t tc = std::clamp(t, a.time_ns, b.time_ns);
  const double f = static_cast<double>(tc - a.time_ns) / static_cast<double>(b.time_ns - a.time_ns);
  EgoPose p;
  p.time_ns = t;
  p.x = a.x + f * (b.x - a.x);
  p.y = a.y + f * (b.y - a.y);
  p.z = a.z + f * (b.z - a.z);
  p.roll = lerp_angle(a.roll, b.roll, f);
  p.pitch = lerp_angle(a.pitch, b.pitch, f);
  p.yaw = lerp_angle(a.yaw, b.yaw, f);
  p.valid = a.valid && b.valid;
  return p;
}

EgoPose pose_from_track(std::span<const EgoPose> sorted, int64_t t) noexcept {
  EgoPose invalid;
  invalid.time_ns = t;
  if (sorted.empty()) return invalid;
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), t,
                                   [](const EgoPose& p, int64_t v) { return p.time_ns < v; });
  if (it == sorted.begin()) {
    if (sorted.front().time_ns - t > kMaxPoseGapNs) return invalid;
    EgoPose p = sorted.front();
    p.time_ns = t;
    return p;
  }
  if (it == sorted.end()) {
    if (t - sorted.back().time_ns > kMaxPoseGapNs) return invalid;
    EgoPose p = sorted.back();
    p.time_ns = t;
    return p;
  }
  const EgoPose& a = *(it - 1);
  const EgoPose& b = *it;
  if (b.time_ns - a.time_ns > 2 * kMaxPoseGapNs && t - a.time_ns > kMaxPoseGapNs && b.time_ns - t > kMaxPoseGapNs) {
    return invalid;
  }
  return interpolate_pose(a, b, t);
}

EgoPose NoPoseProvider::pose_at(int64_t time_ns) noexcept {
  ++counters_.lookups;
  ++counters_.invalid_lookups;
  EgoPose p;
  p.time_ns = time_ns;
  return p;
}

CsvPoseProvider::CsvPoseProvider(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open pose file");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (number == 1 && !(std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-')) continue;  // header
    EgoPose p;
    p.valid = true;
    const char* s = line.data();
    const char* end = s + line.size();
    const auto fail = [&](const char* what) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": " + what +
                               " (expected time_ns,x,y,z,roll,pitch,yaw)");
    };
    auto r = std::from_chars(s, end, p.time_ns);
    if (r.ec != std::errc()) fail("bad time_ns");
    s = r.ptr;
    double* fields[] = {&p.x, &p.y, &p.z, &p.roll, &p.pitch, &p.yaw};
    for (double* f : fields) {
      if (s == end || *s != ',') fail("missing field");
      ++s;
      while (s != end && *s == ' ') ++s;
      auto rf = std::from_chars(s, end, *f);
      if (rf.ec != std::errc() || !std::isfinite(*f)) fail("bad number");
      s = rf.ptr;
    }
    while (s != end && (*s == ' ' || *s == '\t')) ++s;
    if (s != end) fail("trailing characters");
    if (!poses_.empty() && p.time_ns <= poses_.back().time_ns) fail("time does not increase");
    poses_.push_back(p);
  }
  if (poses_.empty()) throw std::runtime_error(path + ": no poses");
  counters_.samples = poses_.size();
}

EgoPose CsvPoseProvider::pose_at(int64_t time_ns) noexcept {
  ++counters_.lookups;
  EgoPose p = pose_from_track(poses_, time_ns);
  if (!p.valid) ++counters_.invalid_lookups;
  return p;
}

void write_pose_message(const EgoPose& pose, uint8_t* out) noexcept {
  le::put_u32(out, kPoseMagic);
  le::put_u16(out + 4, 1);
  le::put_u16(out + 6, pose.valid ? 1 : 0);
  le::put_u64(out + 8, static_cast<uint64_t>(pose.time_ns));
  const double v[] = {pose.x, pose.y, pose.z, pose.roll, pose.pitch, pose.yaw};
  for (int i = 0; i < 6; ++i) le::put_u64(out + 16 + 8 * i, std::bit_cast<uint64_t>(v[i]));
}

bool parse_pose_message(std::span<const uint8_t> bytes, EgoPose& out) noexcept {
  if (bytes.size() != kPoseMessageBytes) return false;
  const uint8_t* in = bytes.data();
  if (le::get_u32(in) != kPoseMagic || le::get_u16(in + 4) != 1) return false;
  EgoPose p;
  p.valid = (le::get_u16(in + 6) & 1u) != 0;
  p.time_ns = static_cast<int64_t>(le::get_u64(in + 8));
  double* f[] = {&p.x, &p.y, &p.z, &p.roll, &p.pitch, &p.yaw};
  for (int i = 0; i < 6; ++i) {
    *f[i] = std::bit_cast<double>(le::get_u64(in + 16 + 8 * i));
    if (!std::isfinite(*f[i])) return false;
  }
  out = p;
  return true;
}

struct UdpPoseProvider::Impl {
  boost::asio::io_context io;
  boost::asio::ip::udp::socket socket{io};
  std::vector<EgoPose> track;  // sorted by time, capacity fixed at construction; the oldest pose leaves first
  std::size_t capacity = 0;
};

UdpPoseProvider::UdpPoseProvider(const std::string& bind_address, uint16_t port, std::size_t history)
    : impl_(std::make_unique<Impl>()) {
  namespace ip = boost::asio::ip;
  impl_->socket.open(ip::udp::v4());
  impl_->socket.bind(ip::udp::endpoint(ip::make_address_v4(bind_address), port));
  impl_->socket.non_blocking(true);
  impl_->capacity = std::max<std::size_t>(history, 2);
  impl_->track.reserve(impl_->capacity);
}

UdpPoseProvider::~UdpPoseProvider() = default;

uint16_t UdpPoseProvider::local_port() const noexcept {
  boost::system::error_code ec;
  const auto ep = impl_->socket.local_endpoint(ec);
  return ec ? 0 : ep.port();
}

void UdpPoseProvider::poll() noexcept {
  uint8_t buf[256];
  for (int k = 0; k < 64; ++k) {  // bounded: a flood of pose messages cannot starve the LiDAR packets
    boost::system::error_code ec;
    const std::size_t n = impl_->socket.receive(boost::asio::buffer(buf), 0, ec);
    if (ec) return;
    EgoPose p;
    auto& track = impl_->track;
    if (!parse_pose_message(std::span<const uint8_t>(buf, n), p) ||
        (!track.empty() && p.time_ns <= track.back().time_ns)) {
      ++counters_.rejected;
      continue;
    }
    if (track.size() == impl_->capacity) track.erase(track.begin());  // within capacity: no allocation
    track.push_back(p);
    ++counters_.samples;
  }
}

EgoPose UdpPoseProvider::pose_at(int64_t time_ns) noexcept {
  ++counters_.lookups;
  EgoPose p = pose_from_track(impl_->track, time_ns);
  if (!p.valid) ++counters_.invalid_lookups;
  return p;
}

std::unique_ptr<PoseProvider> make_replay_pose_provider(const std::string& pcap_path) {
  const auto csv = std::filesystem::path(pcap_path).parent_path() / "poses.csv";
  if (std::filesystem::exists(csv)) return std::make_unique<CsvPoseProvider>(csv.string());
  return std::make_unique<NoPoseProvider>();
}

}  // namespace drivable::pipeline::runtime

// drivable-listen: receives the drivable-grid stream (docs/grid-protocol.md) from a UDP socket (unicast or
// multicast) or reads a capture of it, prints one line per frame and optionally writes a frame as a PNG.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>

#include <CLI/CLI.hpp>

#include "drivers/common/pcap_reader.h"
#include "pipeline/output/asio.h"
#include "pipeline/output/grid_receiver.h"
#include "tools/listen/grid_png.h"

namespace {

using drivable::pipeline::output::GridFrame;
using drivable::pipeline::output::GridReceiver;
using drivable::pipeline::output::ReceiveStatus;

int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string utc(int64_t ns) {
  const std::time_t s = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[64];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>((ns / 1'000'000) % 1000));
  return out;
}

// `now_ns`: the receive time of the frame's last datagram (capture time in a pcap): age = now - scan time.
void print_frame(const GridFrame& f, int64_t now_ns) {
  std::size_t counts[4] = {0, 0, 0, 0};
  for (const uint8_t c : f.cls) ++counts[c & 3u];
  const auto& h = f.header;
  std::printf("seq=%llu time=%s cells unknown=%zu drivable=%zu obstacle=%zu ground=%zu bytes=%zu fragments=%u "
              "age_ms=%.1f%s%s\n",
              static_cast<unsigned long long>(h.sequence), utc(h.scan_time_ns).c_str(), counts[0], counts[1],
              counts[2], counts[3], f.datagram_bytes, f.fragments,
              static_cast<double>(now_ns - h.scan_time_ns) / 1e6,
              (h.flags & drivable::pipeline::output::kFlagPoseValid) ? "" : " pose=none",
              (h.flags & drivable::pipeline::output::kFlagScanComplete) ? "" : " partial");
  std::fflush(stdout);
}

void print_counters(const GridReceiver& rx) {
  const auto& c = rx.counters();
  std::fprintf(stderr,
               "datagrams=%llu frames=%llu incomplete=%llu corrupt=%llu malformed=%llu bad_datagrams=%llu "
               "duplicates=%llu late=%llu too_large=%llu\n",
               static_cast<unsigned long long>(c.datagrams), static_cast<unsigned long long>(c.frames),
               static_cast<unsigned long long>(c.frames_incomplete), static_cast<unsigned long long>(c.frames_corrupt),
               static_cast<unsigned long long>(c.frames_malformed), static_cast<unsigned long long>(c.bad_datagrams),
               static_cast<unsigned long long>(c.duplicate_datagrams), static_cast<unsigned long long>(c.late_datagrams),
               static_cast<unsigned long long>(c.frames_too_large));
}

struct Options {
  std::string udp;
  std::string pcap;
  std::string png;
  int png_scale = 1;
  long frames = 0;  // 0 = all / forever
  uint16_t port = 0;
};

// Keeps the PNG of the last frame (written once at the end, so a long run does not rewrite it per frame).
bool handle(GridReceiver& rx, ReceiveStatus st, int64_t now_ns, const Options& o, long& seen, bool& wrote_png,
            std::string& png_error) {
  if (st != ReceiveStatus::kFrameComplete) return false;
  print_frame(rx.frame(), now_ns);
  ++seen;
  if (!o.png.empty()) {
    png_error = drivable::tools::write_grid_png(rx.frame(), o.png, o.png_scale);
    wrote_png = png_error.empty();
  }
  return o.frames > 0 && seen >= o.frames;
}

int run_pcap(const Options& o) {
  drivable::drivers::PortFilter ports;
  if (o.port != 0) ports.add(o.port);
  auto opened = drivable::drivers::PcapReader::open(o.pcap, ports);
  if (!opened.ok()) {
    std::fprintf(stderr, "drivable-listen: %s\n", opened.error.c_str());
    return 1;
  }
  GridReceiver rx;
  drivable::drivers::Packet p;
  long seen = 0;
  bool wrote = false;
  std::string png_error;
  drivable::drivers::ReadStatus st;
  while ((st = opened.reader->next(p)) == drivable::drivers::ReadStatus::kPacket) {
    if (handle(rx, rx.accept(p.payload, p.time_ns), p.time_ns, o, seen, wrote, png_error)) break;
  }
  rx.flush();
  print_counters(rx);
  if (st == drivable::drivers::ReadStatus::kError) {
    std::fprintf(stderr, "drivable-listen: %s\n", opened.reader->error().message.c_str());
    return 1;
  }
  if (!png_error.empty()) {
    std::fprintf(stderr, "drivable-listen: %s\n", png_error.c_str());
    return 1;
  }
  if (!o.png.empty() && !wrote) {
    std::fprintf(stderr, "drivable-listen: no complete frame, %s not written\n", o.png.c_str());
    return 1;
  }
  return 0;
}

int run_udp(const Options& o) {
  namespace asio = boost::asio;
  const auto colon = o.udp.rfind(':');
  if (colon == std::string::npos) {
    std::fprintf(stderr, "drivable-listen: --udp wants HOST:PORT\n");
    return 1;
  }
  boost::system::error_code ec;
  const auto host = asio::ip::make_address_v4(o.udp.substr(0, colon), ec);
  const unsigned long port = std::strtoul(o.udp.c_str() + colon + 1, nullptr, 10);
  if (ec || port == 0 || port > 65535) {
    std::fprintf(stderr, "drivable-listen: bad address %s\n", o.udp.c_str());
    return 1;
  }
  asio::io_context io;
  asio::ip::udp::socket sock(io, asio::ip::udp::v4());
  sock.set_option(asio::socket_base::reuse_address(true));
  sock.set_option(asio::socket_base::receive_buffer_size(4 << 20));
  const auto bind_to = host.is_multicast() ? asio::ip::address_v4::any() : host;
  sock.bind(asio::ip::udp::endpoint(bind_to, static_cast<uint16_t>(port)), ec);
  if (ec) {
    std::fprintf(stderr, "drivable-listen: cannot bind %s: %s\n", o.udp.c_str(), ec.message().c_str());
    return 1;
  }
  if (host.is_multicast()) sock.set_option(asio::ip::multicast::join_group(host));
  GridReceiver rx;
  std::vector<uint8_t> buf(65536);
  long seen = 0;
  bool wrote = false;
  std::string png_error;
  while (true) {
    const std::size_t n = sock.receive(asio::buffer(buf), 0, ec);
    if (ec) {
      std::fprintf(stderr, "drivable-listen: receive: %s\n", ec.message().c_str());
      break;
    }
    const int64_t now = realtime_ns();
    if (handle(rx, rx.accept(std::span<const uint8_t>(buf.data(), n), now), now, o, seen, wrote, png_error)) break;
  }
  print_counters(rx);
  if (!png_error.empty()) std::fprintf(stderr, "drivable-listen: %s\n", png_error.c_str());
  return png_error.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"drivable-listen: print (and draw) the frames of a drivable-grid stream"};
  Options o;
  auto* udp = app.add_option("--udp", o.udp, "receive on HOST:PORT (a multicast group is joined)");
  auto* pcap = app.add_option("--pcap", o.pcap, "read a capture of the stream (drivabled --output-pcap)");
  udp->excludes(pcap);
  pcap->excludes(udp);
  app.add_option("--port", o.port, "with --pcap: only datagrams to this UDP port (default: all)");
  app.add_option("--png", o.png, "write the last frame received as a PNG with a legend");
  app.add_option("--png-scale", o.png_scale, "pixels per cell in the PNG")->check(CLI::Range(1, 16));
  app.add_option("--frames", o.frames, "stop after N frames (default: all / forever)")->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  if (o.udp.empty() == o.pcap.empty()) {
    std::fprintf(stderr, "drivable-listen: give exactly one of --udp HOST:PORT or --pcap FILE\n");
    return 2;
  }
  try {
    return o.pcap.empty() ? run_udp(o) : run_pcap(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "drivable-listen: %s\n", e.what());
    return 1;
  }
}

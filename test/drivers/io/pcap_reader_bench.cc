// Per-packet cost of the capture path: classify_frame on one Ethernet frame, and PcapReader::next over an
// in-memory capture of Velodyne-sized datagrams (libpcap's record parsing included).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <vector>

#include "drivers/common/pcap_reader.h"
#include "drivers/common/pcap_writer.h"
#include "test/drivers/io/io_test_frames.h"

namespace drivable::drivers {
namespace {

constexpr int kPackets = 2000;

test::io::Bytes velodyne_capture() {
  test::io::TempFile file("bench.pcap");
  {
    PcapWriter w(file.str());
    const test::io::Bytes payload = test::io::payload_bytes(1206, 1);
    Packet p;
    p.payload = payload;
    p.src_ip = ipv4(192, 168, 1, 201);
    p.dst_ip = ipv4(255, 255, 255, 255);
    p.src_port = p.dst_port = 2368;
    for (int i = 0; i < kPackets; ++i) {
      p.time_ns = 1'000'000'000LL + i * 553'000LL;
      if (!w.write_udp(p)) std::abort();
    }
  }
  return file.read();
}

void BM_ClassifyFrame(benchmark::State& state) {
  const test::io::Bytes frame = test::io::ethernet(
      0x0800, test::io::ipv4_udp(ipv4(192, 168, 1, 201), ipv4(255, 255, 255, 255), 2368, 2368,
                                 test::io::payload_bytes(1206, 2)),
      {0x8100});
  Packet p;
  for (auto _ : state) {
    benchmark::DoNotOptimize(classify_frame(1, frame, p));
    benchmark::DoNotOptimize(p.payload.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ClassifyFrame);

void BM_PcapReaderNext(benchmark::State& state) {
  test::io::Bytes bytes = velodyne_capture();
  for (auto _ : state) {
    std::FILE* f = ::fmemopen(bytes.data(), bytes.size(), "rb");
    auto r = PcapReader::open_stream(f, "<bench>", PortFilter{2368});
    if (!r.ok()) std::abort();
    Packet p;
    int n = 0;
    while (r.reader->next(p) == ReadStatus::kPacket) ++n;
    benchmark::DoNotOptimize(n);
  }
  state.SetItemsProcessed(state.iterations() * kPackets);
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(bytes.size()));
}
BENCHMARK(BM_PcapReaderNext)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace drivable::drivers

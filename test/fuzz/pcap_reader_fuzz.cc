// Fuzz target: the bytes are a capture file. PcapReader must end with kEnd or kError (never crash, never read out
// of bounds), deliver payloads that lie inside the record, and classify_frame must survive any frame bytes under
// every link type it supports.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "drivers/common/pcap_reader.h"

namespace {

constexpr int kLinkTypes[] = {1, 113, 276, 12, 228, 229, 0, 108};  // Ethernet, SLL, SLL2, raw, IPv4, IPv6, NULL, LOOP
constexpr int kMaxPackets = 10000;  // bound the work per input

volatile uint8_t g_sink;  // keeps the payload reads from being optimised away

void touch(std::span<const uint8_t> payload) {
  uint8_t x = 0;
  for (uint8_t b : payload) x = static_cast<uint8_t>(x ^ b);
  g_sink = x;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace drivable::drivers;
  for (int dlt : kLinkTypes) {
    Packet p;
    if (classify_frame(dlt, std::span<const uint8_t>(data, size), p) == FrameKind::kUdp) {
      if (p.payload.data() < data || p.payload.data() + p.payload.size() > data + size) std::abort();
      touch(p.payload);
    }
  }
  if (size == 0) return 0;  // fmemopen rejects an empty buffer
  std::vector<uint8_t> copy(data, data + size);
  std::FILE* f = ::fmemopen(copy.data(), copy.size(), "rb");
  if (f == nullptr) return 0;
  auto opened = PcapReader::open_stream(f, "<fuzz>");
  if (!opened.ok()) return 0;
  PcapReader& r = *opened.reader;
  Packet p;
  ReadStatus s = ReadStatus::kPacket;
  for (int i = 0; i < kMaxPackets && (s = r.next(p)) == ReadStatus::kPacket; ++i) touch(p.payload);
  if (s == ReadStatus::kError && r.error().message.empty()) std::abort();  // an error always explains itself
  return 0;
}

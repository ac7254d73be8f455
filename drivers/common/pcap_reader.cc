#include "drivers/common/pcap_reader.h"

#include <limits>

#include <pcap/pcap.h>
#include <sys/stat.h>

#include <cerrno>
#include <cinttypes>
#include <cstring>
#include <stdexcept>

namespace drivable::drivers {
namespace {

// Ethertypes (IEEE registry) and link-layer facts; offsets from the libpcap link-type pages
// (https://www.tcpdump.org/linktypes/LINKTYPE_LINUX_SLL.html, LINKTYPE_LINUX_SLL2.html, LINKTYPE_NULL.html).
constexpr uint16_t kEtherIpv4 = 0x0800;
constexpr uint16_t kEtherIpv6 = 0x86DD;
constexpr uint16_t kEtherVlan = 0x8100;     // 802.1Q
constexpr uint16_t kEtherQinQ = 0x88A8;     // 802.1ad service tag
constexpr uint16_t kEtherQinQOld = 0x9100;  // pre-standard QinQ
constexpr int kMaxVlanTags = 4;
constexpr std::size_t kEthernetHeader = 14;
constexpr std::size_t kSllHeader = 16;      // protocol at 14
constexpr std::size_t kSll2Header = 20;     // protocol at 0
constexpr std::size_t kNullHeader = 4;      // address family, host order (NULL) or network order (LOOP)
constexpr uint8_t kIpProtoUdp = 17;
constexpr int kDltIpv4 = 228;               // LINKTYPE_IPV4 (raw IPv4, no version check needed)
constexpr int kDltIpv6 = 229;
constexpr uint32_t kAfInet = 2;             // AF_INET is 2 on every BSD and Linux
constexpr int64_t kNsPerSecond = 1'000'000'000;

uint16_t be16(const uint8_t* p) noexcept { return static_cast<uint16_t>((p[0] << 8) | p[1]); }
uint32_t be32(const uint8_t* p) noexcept {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
uint32_t le32(const uint8_t* p) noexcept {
  return (uint32_t{p[3]} << 24) | (uint32_t{p[2]} << 16) | (uint32_t{p[1]} << 8) | uint32_t{p[0]};
}

FrameKind classify_ipv4(std::span<const uint8_t> ip, Packet& out, FrameQuirks* quirks) noexcept {
  if (ip.size() < 20) return FrameKind::kTruncated;
  const uint8_t* b = ip.data();
  if ((b[0] >> 4) != 4) return (b[0] >> 4) == 6 ? FrameKind::kIpv6 : FrameKind::kMalformed;
  const std::size_t ihl = std::size_t{b[0] & 0x0Fu} * 4;
  const std::size_t total = be16(b + 2);
  if (ihl < 20 || total < ihl) return FrameKind::kMalformed;
  if (b[9] != kIpProtoUdp) return FrameKind::kNonUdp;
  const uint16_t frag = be16(b + 6);
  if ((frag & 0x2000u) != 0 || (frag & 0x1FFFu) != 0) return FrameKind::kIpFragment;
  if (total < ihl + 8) return FrameKind::kMalformed;
  if (ip.size() < ihl + 8) return FrameKind::kTruncated;
  const uint8_t* u = b + ihl;
  const std::size_t udp_len = be16(u + 4);
  if (udp_len < 8) return FrameKind::kMalformed;
  if (ip.size() < total) {
    // Shorter than the IP header says. Either the capture cut the frame (then the UDP length does not fit either)
    // or the writer of the capture got the IP length wrong: VeloView-era captures state 1234 bytes for 512-byte
    // position packets. Trust a UDP length that fits, and note the quirk.
    if (ihl + udp_len > ip.size()) return FrameKind::kTruncated;
    if (quirks != nullptr) quirks->ip_total_length_wrong = true;
  } else if (udp_len > total - ihl) {
    return FrameKind::kMalformed;
  }
  out.src_ip = be32(b + 12);
  out.dst_ip = be32(b + 16);
  out.src_port = be16(u);
  out.dst_port = be16(u + 2);
  out.payload = std::span<const uint8_t>(u + 8, udp_len - 8);
  return FrameKind::kUdp;
}

// Ethertype `type` with the bytes after it; unwraps VLAN tags.
FrameKind classify_ethertype(uint16_t type, std::span<const uint8_t> rest, Packet& out,
                             FrameQuirks* quirks) noexcept {
  for (int tags = 0; type == kEtherVlan || type == kEtherQinQ || type == kEtherQinQOld; ++tags) {
    if (tags == kMaxVlanTags) return FrameKind::kMalformed;
    if (rest.size() < 4) return FrameKind::kTruncated;
    type = be16(rest.data() + 2);  // TCI (2 bytes), then the inner ethertype
    rest = rest.subspan(4);
  }
  if (type == kEtherIpv4) return classify_ipv4(rest, out, quirks);
  if (type == kEtherIpv6) return FrameKind::kIpv6;
  return FrameKind::kNonIp;
}

CaptureFormat format_from_magic(uint32_t magic_le, bool& known) noexcept {
  known = true;
  switch (magic_le) {
    case 0xA1B2C3D4u:
    case 0xD4C3B2A1u:
      return CaptureFormat::kPcapMicro;
    case 0xA1B23C4Du:
    case 0x4D3CB2A1u:
      return CaptureFormat::kPcapNano;
    case 0x0A0D0D0Au:
      return CaptureFormat::kPcapng;
    default:
      known = false;
      return CaptureFormat::kPcapMicro;
  }
}

}  // namespace

const char* to_string(FrameKind k) noexcept {
  switch (k) {
    case FrameKind::kUdp: return "udp";
    case FrameKind::kOtherPort: return "other_port";
    case FrameKind::kNonIp: return "non_ip";
    case FrameKind::kIpv6: return "ipv6";
    case FrameKind::kNonUdp: return "non_udp";
    case FrameKind::kIpFragment: return "ip_fragment";
    case FrameKind::kTruncated: return "truncated";
    case FrameKind::kMalformed: return "malformed";
    case FrameKind::kCount: break;
  }
  return "unknown";
}

PortFilter::PortFilter(std::initializer_list<uint16_t> ports) {
  for (uint16_t p : ports) add(p);
}

void PortFilter::add(uint16_t port) {
  if (port == 0 || (count_ > 0 && pass(port))) return;
  if (count_ == kMaxPortFilter) throw std::length_error("PortFilter: more than 8 ports");
  ports_[count_++] = port;
}

bool PortFilter::pass(uint16_t port) const noexcept {
  if (count_ == 0) return true;
  for (std::size_t i = 0; i < count_; ++i) {
    if (ports_[i] == port) return true;
  }
  return false;
}

bool supported_link_type(int dlt) noexcept {
  switch (dlt) {
    case DLT_EN10MB:
    case DLT_LINUX_SLL:
    case DLT_LINUX_SLL2:
    case DLT_RAW:
    case kDltIpv4:
    case kDltIpv6:
    case DLT_NULL:
    case DLT_LOOP:
      return true;
    default:
      return false;
  }
}

FrameKind classify_frame(int dlt, std::span<const uint8_t> frame, Packet& out, FrameQuirks* quirks) noexcept {
  switch (dlt) {
    case DLT_EN10MB:
      if (frame.size() < kEthernetHeader) return FrameKind::kTruncated;
      return classify_ethertype(be16(frame.data() + 12), frame.subspan(kEthernetHeader), out, quirks);
    case DLT_LINUX_SLL:
      if (frame.size() < kSllHeader) return FrameKind::kTruncated;
      return classify_ethertype(be16(frame.data() + 14), frame.subspan(kSllHeader), out, quirks);
    case DLT_LINUX_SLL2:
      if (frame.size() < kSll2Header) return FrameKind::kTruncated;
      return classify_ethertype(be16(frame.data()), frame.subspan(kSll2Header), out, quirks);
    case DLT_RAW:
    case kDltIpv4:
      return classify_ipv4(frame, out, quirks);
    case kDltIpv6:
      return FrameKind::kIpv6;
    case DLT_NULL:
    case DLT_LOOP: {
      if (frame.size() < kNullHeader) return FrameKind::kTruncated;
      // The family is in the writer's byte order (NULL) or network order (LOOP): accept 2 either way.
      const uint32_t family_le = le32(frame.data());
      const uint32_t family_be = be32(frame.data());
      if (family_le != kAfInet && family_be != kAfInet) {
        const uint32_t f = family_le < 256 ? family_le : family_be;
        return (f == 10 || f == 24 || f == 28 || f == 30) ? FrameKind::kIpv6 : FrameKind::kNonIp;
      }
      return classify_ipv4(frame.subspan(kNullHeader), out, quirks);
    }
    default:
      return FrameKind::kNonIp;
  }
}

void PcapReader::PcapCloser::operator()(void* p) const noexcept { pcap_close(static_cast<pcap_t*>(p)); }

PcapReader::~PcapReader() = default;

PcapReader::OpenResult PcapReader::open(const std::string& path, const PortFilter& ports) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return {nullptr, path + ": cannot open: " + std::strerror(errno)};
  struct stat st {};
  if (::fstat(::fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
    std::fclose(f);
    return {nullptr, path + ": is a directory"};
  }
  std::setvbuf(f, nullptr, _IOFBF, 256 * 1024);  // fewer read calls in a fast replay; set before the first read
  return open_stream(f, path, ports);
}

PcapReader::OpenResult PcapReader::open_stream(std::FILE* file, const std::string& name, const PortFilter& ports) {
  if (file == nullptr) return {nullptr, name + ": no stream"};
  uint64_t size = 0;
  if (std::fseek(file, 0, SEEK_END) == 0) {
    const long end = std::ftell(file);
    if (end > 0) size = static_cast<uint64_t>(end);
  }
  std::rewind(file);
  uint8_t magic[4] = {};
  const std::size_t got = std::fread(magic, 1, sizeof magic, file);
  std::rewind(file);
  if (got == 0) {
    std::fclose(file);
    return {nullptr, name + ": empty file, not a capture"};
  }
  bool known = false;
  const CaptureFormat format = format_from_magic(got == 4 ? le32(magic) : 0, known);
  if (!known) {
    char msg[96];
    std::snprintf(msg, sizeof msg, ": not a pcap or pcapng file (first bytes %02x %02x %02x %02x)", magic[0],
                  magic[1], magic[2], magic[3]);
    std::fclose(file);
    return {nullptr, name + msg};
  }

  char errbuf[PCAP_ERRBUF_SIZE] = {};
  pcap_t* p = pcap_fopen_offline_with_tstamp_precision(file, PCAP_TSTAMP_PRECISION_NANO, errbuf);
  if (p == nullptr) {
    std::fclose(file);  // libpcap leaves the stream to the caller when it fails
    return {nullptr, name + ": " + errbuf};
  }
  std::unique_ptr<PcapReader> r(new PcapReader());
  r->pcap_.reset(p);
  r->file_ = pcap_file(p);
  r->name_ = name;
  r->ports_ = ports;
  r->dlt_ = pcap_datalink(p);
  r->format_ = format;
  r->file_bytes_ = size;
  r->error_.message.reserve(512);  // the error path formats into reserved memory
  if (!supported_link_type(r->dlt_)) {
    const char* dlt_name = pcap_datalink_val_to_name(r->dlt_);
    return {nullptr, name + ": unsupported link type " + std::to_string(r->dlt_) + " (" +
                         (dlt_name != nullptr ? dlt_name : "unknown") +
                         "); supported: Ethernet, Linux SLL/SLL2, raw IPv4, BSD loopback"};
  }
  return {std::move(r), {}};
}

ReadStatus PcapReader::fail(uint64_t offset, const char* what) noexcept {
  error_.record = counters_.records + 1;
  error_.offset = offset;
  char msg[480];
  std::snprintf(msg, sizeof msg, "%.200s: record %" PRIu64 " at byte offset %" PRIu64 ": %.200s", name_.c_str(),
                error_.record, offset, what);
  error_.message.assign(msg);
  final_ = ReadStatus::kError;
  return final_;
}

// Checks libpcap does not make on a classic pcap record header (pcapng block contents it does check).
bool PcapReader::record_header_plausible(uint32_t caplen, uint32_t len, int64_t nsec) noexcept {
  return caplen <= len && nsec >= 0 && nsec < kNsPerSecond;
}

ReadStatus PcapReader::next(Packet& out) noexcept {
  if (final_ != ReadStatus::kPacket) return final_;
  auto* p = static_cast<pcap_t*>(pcap_.get());
  for (;;) {
    const long pos = std::ftell(file_);
    const uint64_t offset = pos < 0 ? 0 : static_cast<uint64_t>(pos);
    pcap_pkthdr* hdr = nullptr;
    const u_char* data = nullptr;
    const int rc = pcap_next_ex(p, &hdr, &data);
    if (rc == PCAP_ERROR_BREAK) {
      // libpcap reports a partial record header at the end as an error; a clean end is exactly at the file size.
      if (file_bytes_ != 0 && offset < file_bytes_ && format_ != CaptureFormat::kPcapng) {
        return fail(offset, "trailing bytes after the last record");
      }
      final_ = ReadStatus::kEnd;
      return final_;
    }
    if (rc != 1) return fail(offset, pcap_geterr(p));
    if (!record_header_plausible(hdr->caplen, hdr->len, hdr->ts.tv_usec)) {
      char what[160];
      std::snprintf(what, sizeof what,
                    "corrupt record header (captured %u bytes of %u, sub-second field %ld): file damaged here",
                    hdr->caplen, hdr->len, static_cast<long>(hdr->ts.tv_usec));
      return fail(offset, what);
    }
    // pcapng stores 64-bit timestamps: past the year 2262 the time in ns no longer fits an int64_t.
    constexpr int64_t kMaxSeconds = std::numeric_limits<int64_t>::max() / kNsPerSecond - 1;
    if (hdr->ts.tv_sec < 0 || static_cast<int64_t>(hdr->ts.tv_sec) > kMaxSeconds) {
      char what[120];
      std::snprintf(what, sizeof what, "record time %lld s is out of range: file damaged here",
                    static_cast<long long>(hdr->ts.tv_sec));
      return fail(offset, what);
    }
    ++counters_.records;
    // With nanosecond precision requested, libpcap scales microsecond files, so tv_usec holds nanoseconds.
    const int64_t t = static_cast<int64_t>(hdr->ts.tv_sec) * kNsPerSecond + static_cast<int64_t>(hdr->ts.tv_usec);
    if (t < last_time_ns_) ++counters_.time_regressions;
    last_time_ns_ = t;

    Packet pkt;
    FrameQuirks quirks;
    const FrameKind kind = classify_frame(dlt_, std::span<const uint8_t>(data, hdr->caplen), pkt, &quirks);
    counters_.ip_length_wrong += quirks.ip_total_length_wrong;
    if (kind == FrameKind::kUdp && !ports_.pass(pkt.dst_port)) {
      ++counters_.skipped[static_cast<std::size_t>(FrameKind::kOtherPort)];
      continue;
    }
    if (kind != FrameKind::kUdp) {
      ++counters_.skipped[static_cast<std::size_t>(kind)];
      continue;
    }
    pkt.time_ns = t;
    out = pkt;
    ++counters_.delivered;
    return ReadStatus::kPacket;
  }
}

}  // namespace drivable::drivers

#include "drivers/common/pcap_writer.h"

#include <cerrno>
#include <cstring>
#include <system_error>

namespace drivable::drivers {
namespace {

// Classic pcap file format facts (IETF draft-ietf-opsawg-pcap): magic, version 2.4, 24-byte file header,
// 16-byte record header, all fields in the writer's byte order.
constexpr uint32_t kMagicMicro = 0xA1B2C3D4u;
constexpr uint32_t kMagicNano = 0xA1B23C4Du;
constexpr uint16_t kVersionMajor = 2;
constexpr uint16_t kVersionMinor = 4;
constexpr int64_t kNsPerSecond = 1'000'000'000;
constexpr uint8_t kIpProtoUdp = 17;
constexpr uint8_t kDefaultTtl = 64;

void put16(uint8_t* p, uint16_t v) noexcept {
  p[0] = static_cast<uint8_t>(v >> 8);
  p[1] = static_cast<uint8_t>(v);
}
void put32(uint8_t* p, uint32_t v) noexcept {
  put16(p, static_cast<uint16_t>(v >> 16));
  put16(p + 2, static_cast<uint16_t>(v));
}

MacAddress destination_mac(uint32_t dst_ip, const MacAddress& configured) noexcept {
  if (dst_ip == 0xFFFFFFFFu || (dst_ip & 0xFFu) == 0xFFu) return {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  if ((dst_ip >> 28) == 0xEu) {  // 224.0.0.0/4: RFC 1112 maps the low 23 bits into 01:00:5e:xx:xx:xx
    return {0x01, 0x00, 0x5E, static_cast<uint8_t>((dst_ip >> 16) & 0x7Fu), static_cast<uint8_t>(dst_ip >> 8),
            static_cast<uint8_t>(dst_ip)};
  }
  return configured;
}

uint16_t fold_invert(uint32_t sum) noexcept {
  while ((sum >> 16) != 0) sum = (sum & 0xFFFFu) + (sum >> 16);
  return static_cast<uint16_t>(~sum & 0xFFFFu);
}

}  // namespace

uint32_t internet_checksum_add(std::span<const uint8_t> bytes, uint32_t initial) noexcept {
  uint64_t sum = initial;
  std::size_t i = 0;
  for (; i + 1 < bytes.size(); i += 2) sum += static_cast<uint32_t>((bytes[i] << 8) | bytes[i + 1]);
  if (i < bytes.size()) sum += static_cast<uint32_t>(bytes[i] << 8);  // odd length: pad with a zero byte
  while ((sum >> 16) != 0) sum = (sum & 0xFFFFu) + (sum >> 16);
  return static_cast<uint32_t>(sum);
}

uint16_t ipv4_header_checksum(std::span<const uint8_t> header) noexcept {
  return fold_invert(internet_checksum_add(header));
}

std::size_t build_eth_ipv4_udp_header(std::span<uint8_t, kEthIpv4UdpHeaderBytes> out, const Packet& meta,
                                      std::span<const uint8_t> payload, const PcapWriterOptions& options,
                                      uint16_t ip_id, bool with_udp_checksum) noexcept {
  if (payload.size() > kMaxUdpPayloadBytes) return 0;
  uint8_t* e = out.data();
  const MacAddress dst_mac = destination_mac(meta.dst_ip, options.dst_mac);
  std::memcpy(e, dst_mac.data(), 6);
  std::memcpy(e + 6, options.src_mac.data(), 6);
  put16(e + 12, 0x0800);  // IPv4

  uint8_t* ip = e + 14;
  const auto udp_len = static_cast<uint16_t>(8 + payload.size());
  ip[0] = 0x45;  // version 4, 5 words of header
  ip[1] = 0;
  put16(ip + 2, static_cast<uint16_t>(20 + udp_len));
  put16(ip + 4, ip_id);
  put16(ip + 6, 0x4000);  // don't fragment, offset 0
  ip[8] = kDefaultTtl;
  ip[9] = kIpProtoUdp;
  put16(ip + 10, 0);
  put32(ip + 12, meta.src_ip);
  put32(ip + 16, meta.dst_ip);
  put16(ip + 10, ipv4_header_checksum(std::span<const uint8_t>(ip, 20)));

  uint8_t* udp = ip + 20;
  put16(udp, meta.src_port);
  put16(udp + 2, meta.dst_port);
  put16(udp + 4, udp_len);
  put16(udp + 6, 0);
  if (with_udp_checksum) {
    // RFC 768 pseudo-header: source, destination, zero, protocol, UDP length.
    uint8_t pseudo[12];
    std::memcpy(pseudo, ip + 12, 8);
    pseudo[8] = 0;
    pseudo[9] = kIpProtoUdp;
    put16(pseudo + 10, udp_len);
    uint32_t sum = internet_checksum_add(pseudo);
    sum = internet_checksum_add(std::span<const uint8_t>(udp, 8), sum);
    sum = internet_checksum_add(payload, sum);
    uint16_t c = fold_invert(sum);
    if (c == 0) c = 0xFFFF;  // 0 means "no checksum"; RFC 768 sends the all-ones form instead
    put16(udp + 6, c);
  }
  return kEthIpv4UdpHeaderBytes;
}

PcapWriter::PcapWriter(const std::string& path, const PcapWriterOptions& options) : path_(path), options_(options) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw std::system_error(errno, std::generic_category(), "cannot create pcap file " + path);
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);  // one buffer for the file's life: records are appended to it
  struct FileHeader {
    uint32_t magic;
    uint16_t major, minor;
    int32_t thiszone;
    uint32_t sigfigs, snaplen, linktype;
  };
  static_assert(sizeof(FileHeader) == 24);
  const FileHeader h{options_.resolution == PcapTimeResolution::kNano ? kMagicNano : kMagicMicro,
                     kVersionMajor, kVersionMinor, 0, 0, options_.snap_length, options_.link_type};
  if (std::fwrite(&h, sizeof h, 1, file_) != 1) {
    const int err = errno;
    std::fclose(file_);
    file_ = nullptr;
    throw std::system_error(err, std::generic_category(), "cannot write pcap header to " + path);
  }
  counters_.bytes = sizeof h;
}

PcapWriter::~PcapWriter() { close(); }

bool PcapWriter::write_record(std::span<const uint8_t> head, std::span<const uint8_t> body, int64_t time_ns,
                              uint32_t original_length) noexcept {
  if (file_ == nullptr) {
    ++counters_.write_errors;
    return false;
  }
  const std::size_t total = head.size() + body.size();
  const std::size_t stored = total < options_.snap_length ? total : options_.snap_length;
  const std::size_t head_stored = head.size() < stored ? head.size() : stored;
  const std::size_t body_stored = stored - head_stored;

  int64_t sec = time_ns / kNsPerSecond;
  int64_t ns = time_ns % kNsPerSecond;
  if (ns < 0) {  // floor division for times before the epoch
    ns += kNsPerSecond;
    --sec;
  }
  const uint32_t frac = options_.resolution == PcapTimeResolution::kNano ? static_cast<uint32_t>(ns)
                                                                          : static_cast<uint32_t>(ns / 1000);
  const uint32_t rec[4] = {static_cast<uint32_t>(sec), frac, static_cast<uint32_t>(stored),
                           original_length != 0 ? original_length : static_cast<uint32_t>(total)};
  bool ok = std::fwrite(rec, sizeof rec, 1, file_) == 1;
  if (ok && head_stored > 0) ok = std::fwrite(head.data(), 1, head_stored, file_) == head_stored;
  if (ok && body_stored > 0) ok = std::fwrite(body.data(), 1, body_stored, file_) == body_stored;
  if (!ok) {
    ++counters_.write_errors;
    return false;
  }
  ++counters_.records;
  counters_.bytes += sizeof rec + stored;
  return true;
}

bool PcapWriter::write_udp(const Packet& packet) noexcept {
  std::array<uint8_t, kEthIpv4UdpHeaderBytes> head{};
  if (options_.link_type != kLinktypeEthernet ||
      build_eth_ipv4_udp_header(head, packet, packet.payload, options_, ip_id_, options_.udp_checksum) == 0) {
    ++counters_.rejected;
    return false;
  }
  ++ip_id_;
  return write_record(head, packet.payload, packet.time_ns, 0);
}

bool PcapWriter::write_frame(std::span<const uint8_t> frame, int64_t time_ns, uint32_t original_length) noexcept {
  return write_record({}, frame, time_ns, original_length);
}

bool PcapWriter::flush() noexcept {
  if (file_ == nullptr || std::fflush(file_) != 0) {
    ++counters_.write_errors;
    return false;
  }
  return true;
}

bool PcapWriter::close() noexcept {
  if (file_ == nullptr) return counters_.write_errors == 0;
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok) ++counters_.write_errors;
  return counters_.write_errors == 0;
}

}  // namespace drivable::drivers

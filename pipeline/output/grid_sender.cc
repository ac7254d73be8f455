#include "pipeline/output/grid_sender.h"

#include <stdexcept>

namespace drivable::pipeline::output {

namespace asio = boost::asio;

GridSenderOptions GridSenderOptions::from(const config::OutputConfig& output, const std::string& output_pcap) {
  GridSenderOptions o;
  o.destination = output.destination;
  o.port = output.port;
  o.multicast_ttl = output.multicast_ttl;
  o.multicast_interface = output.multicast_interface;
  o.output_pcap = output_pcap;
  return o;
}

GridSender::GridSender(const GridSenderOptions& options) : options_(options), socket_(io_) {
  boost::system::error_code ec;
  const auto dest = asio::ip::make_address_v4(options.destination, ec);
  if (ec) throw std::runtime_error("output destination '" + options.destination + "' is not an IPv4 address");
  endpoint_ = asio::ip::udp::endpoint(dest, options.port);
  multicast_ = dest.is_multicast();
  pcap_dst_ip_ = dest.to_uint();
  pcap_src_ip_ = drivers::ipv4(127, 0, 0, 1);
  if (options.network) {
    socket_.open(asio::ip::udp::v4());
    socket_.non_blocking(true);
    if (multicast_) {
      socket_.set_option(asio::ip::multicast::hops(options.multicast_ttl));
      socket_.set_option(asio::ip::multicast::enable_loopback(true));
      if (!options.multicast_interface.empty()) {
        const auto itf = asio::ip::make_address_v4(options.multicast_interface, ec);
        if (ec) throw std::runtime_error("multicast_interface '" + options.multicast_interface + "' is not IPv4");
        socket_.set_option(asio::ip::multicast::outbound_interface(itf));
        pcap_src_ip_ = itf.to_uint();
      }
    }
  }
  if (!options.output_pcap.empty()) pcap_ = std::make_unique<drivers::PcapWriter>(options.output_pcap);
}

GridSender::~GridSender() {
  if (pcap_) pcap_->close();
}

void GridSender::send(const GridEncoder& encoder, int64_t capture_time_ns) noexcept {
  ++counters_.frames;
  for (std::size_t i = 0; i < encoder.datagram_count(); ++i) {
    const auto d = encoder.datagram(i);
    if (options_.network) {
      boost::system::error_code ec;
      const std::size_t n = socket_.send_to(asio::buffer(d.data(), d.size()), endpoint_, 0, ec);
      if (!ec && n == d.size()) {
        ++counters_.datagrams;
        counters_.bytes += n;
      } else if (ec == asio::error::would_block || ec == asio::error::try_again) {
        ++counters_.would_block;
      } else {
        ++counters_.send_errors;
      }
    }
    if (pcap_) {
      drivers::Packet p;
      p.payload = d;
      p.time_ns = capture_time_ns + static_cast<int64_t>(i);
      p.src_ip = pcap_src_ip_;
      p.dst_ip = pcap_dst_ip_;
      p.src_port = options_.source_port;
      p.dst_port = options_.port;
      if (pcap_->write_udp(p)) {
        ++counters_.pcap_datagrams;
      } else {
        ++counters_.pcap_errors;
      }
    }
  }
}

void GridSender::flush() noexcept {
  if (pcap_ && !pcap_->flush()) ++counters_.pcap_errors;
}

}  // namespace drivable::pipeline::output

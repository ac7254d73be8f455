#include "drivers/common/udp_source.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

// With optimisation, GCC 12 reports -Wnull-dereference inside Boost.Asio's scheduler after inlining it into this
// file (boost/asio/detail/impl/scheduler.ipp); the code is Boost's, so the warning is silenced for its headers only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#endif
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/multicast.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/socket_base.hpp>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

namespace drivable::drivers {
namespace {

namespace asio = boost::asio;

constexpr int64_t kNsPerSecond = 1'000'000'000;

// Room for one SCM_TIMESTAMPNS (struct timespec) and one SO_RXQ_OVFL (uint32) control message.
constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 32;

int64_t realtime_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

}  // namespace

uint32_t parse_ipv4(const std::string& text, const char* what) {
  in_addr a{};
  if (::inet_pton(AF_INET, text.c_str(), &a) != 1) {
    throw std::invalid_argument(std::string(what) + ": '" + text + "' is not an IPv4 address");
  }
  return ntohl(a.s_addr);
}

struct UdpSource::Impl {
  asio::io_context context;
  asio::ip::udp::socket socket{context};
  std::vector<uint32_t> allowed;  // host order
  std::size_t max_bytes = 0;
  std::vector<uint8_t> storage;      // batch x max_bytes payload bytes
  std::vector<uint8_t> control;      // batch x kControlBytes
  std::vector<sockaddr_in> senders;  // batch
  std::vector<iovec> iov;            // batch
  std::vector<mmsghdr> headers;      // batch
  std::vector<Packet> packets;       // batch; the first `n` are the result of a drain
  UdpSourceCounters counters;
  uint32_t last_overflow = 0;  // SO_RXQ_OVFL is a 32-bit running count since the socket was created
  uint32_t local_ip = 0;
  uint16_t port = 0;
  int granted_rcvbuf = 0;
  bool timestamps = false;
  bool overflow_count = false;

  [[nodiscard]] bool allowed_sender(uint32_t ip) const noexcept {
    return allowed.empty() || std::find(allowed.begin(), allowed.end(), ip) != allowed.end();
  }
};

UdpSource::UdpSource(const UdpSourceOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  if (options.batch_packets == 0 || options.max_datagram_bytes == 0) {
    throw std::invalid_argument("UdpSource: batch_packets and max_datagram_bytes must be positive");
  }
  const uint32_t bind_ip = parse_ipv4(options.bind_address, "bind_address");
  for (const auto& a : options.allowed_sources) s.allowed.push_back(parse_ipv4(a, "allowed_sources"));
  const bool multicast = !options.multicast_group.empty();

  boost::system::error_code ec;
  s.socket.open(asio::ip::udp::v4(), ec);
  if (ec) throw std::system_error(ec.value(), std::system_category(), "UdpSource: cannot open a UDP socket");
  if (options.reuse_address || multicast) s.socket.set_option(asio::socket_base::reuse_address(true));
  const int fd = s.socket.native_handle();
  if (options.receive_buffer_bytes > 0) {
    // SO_RCVBUFFORCE passes rmem_max when the process may (CAP_NET_ADMIN); otherwise the plain request is capped.
    const int want = options.receive_buffer_bytes;
    if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0) {
      s.socket.set_option(asio::socket_base::receive_buffer_size(want));
    }
  }
  asio::socket_base::receive_buffer_size granted;
  s.socket.get_option(granted);
  s.granted_rcvbuf = granted.value();

  const int on = 1;
  s.timestamps = options.kernel_timestamps && ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
  s.overflow_count = ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) == 0;

  s.socket.bind(asio::ip::udp::endpoint(asio::ip::address_v4(bind_ip), options.port), ec);
  if (ec) {
    throw std::system_error(ec.value(), std::system_category(),
                            "UdpSource: cannot bind " + options.bind_address + ":" + std::to_string(options.port));
  }
  if (multicast) {
    const asio::ip::address_v4 group(parse_ipv4(options.multicast_group, "multicast_group"));
    if (!group.is_multicast()) throw std::invalid_argument("multicast_group " + options.multicast_group +
                                                           " is not a multicast address");
    const asio::ip::address_v4 iface = options.multicast_interface.empty()
                                           ? asio::ip::address_v4::any()
                                           : asio::ip::address_v4(parse_ipv4(options.multicast_interface,
                                                                             "multicast_interface"));
    s.socket.set_option(asio::ip::multicast::join_group(group, iface), ec);
    if (ec) {
      throw std::system_error(ec.value(), std::system_category(),
                              "UdpSource: cannot join multicast group " + options.multicast_group);
    }
  }
  s.socket.non_blocking(true);
  const auto local = s.socket.local_endpoint();
  s.port = local.port();
  s.local_ip = local.address().to_v4().to_uint();

  const std::size_t n = options.batch_packets;
  s.max_bytes = options.max_datagram_bytes;
  s.storage.assign(n * s.max_bytes, 0);
  s.control.assign(n * kControlBytes, 0);
  s.senders.assign(n, sockaddr_in{});
  s.iov.assign(n, iovec{});
  s.headers.assign(n, mmsghdr{});
  s.packets.assign(n, Packet{});
}

UdpSource::~UdpSource() = default;

std::span<const Packet> UdpSource::drain() noexcept {
  Impl& s = *impl_;
  const std::size_t n = s.headers.size();
  for (std::size_t i = 0; i < n; ++i) {
    // recvmmsg rewrites the lengths, so every slot is re-armed before each call.
    s.iov[i] = iovec{s.storage.data() + i * s.max_bytes, s.max_bytes};
    msghdr& m = s.headers[i].msg_hdr;
    m.msg_name = &s.senders[i];
    m.msg_namelen = sizeof(sockaddr_in);
    m.msg_iov = &s.iov[i];
    m.msg_iovlen = 1;
    m.msg_control = s.control.data() + i * kControlBytes;
    m.msg_controllen = kControlBytes;
    m.msg_flags = 0;
    s.headers[i].msg_len = 0;
  }
  const int got = ::recvmmsg(s.socket.native_handle(), s.headers.data(), static_cast<unsigned>(n), MSG_DONTWAIT,
                             nullptr);
  if (got <= 0) {
    if (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++s.counters.receive_errors;
    return {};
  }
  const auto received = static_cast<std::size_t>(got);
  if (received == n) ++s.counters.full_batches;
  int64_t host_now = 0;  // read once per drain, only if some datagram lacks a kernel stamp
  std::size_t out = 0;
  for (std::size_t i = 0; i < received; ++i) {
    ++s.counters.datagrams;
    msghdr& m = s.headers[i].msg_hdr;
    int64_t stamp = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        stamp = static_cast<int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        s.counters.kernel_drops += static_cast<uint32_t>(dropped - s.last_overflow);  // modular: survives wrap
        s.last_overflow = dropped;
      }
    }
    if ((m.msg_flags & MSG_TRUNC) != 0) {
      ++s.counters.dropped_oversize;
      continue;
    }
    const uint32_t src = ntohl(s.senders[i].sin_addr.s_addr);
    if (!s.allowed_sender(src)) {
      ++s.counters.dropped_source;
      continue;
    }
    if (stamp == 0) {
      if (host_now == 0) host_now = realtime_now_ns();
      stamp = host_now;
      ++s.counters.host_timestamps;
    }
    Packet& p = s.packets[out++];
    p.payload = std::span<const uint8_t>(s.storage.data() + i * s.max_bytes, s.headers[i].msg_len);
    p.time_ns = stamp;
    p.src_ip = src;
    p.src_port = ntohs(s.senders[i].sin_port);
    p.dst_ip = s.local_ip;  // the bound address (0.0.0.0 when bound to any; IP_PKTINFO is not requested)
    p.dst_port = s.port;
  }
  s.counters.delivered += out;
  return std::span<const Packet>(s.packets.data(), out);
}

WaitResult UdpSource::wait_readable(std::chrono::nanoseconds timeout) noexcept {
  pollfd p{impl_->socket.native_handle(), POLLIN, 0};
  const auto ns = std::max<int64_t>(0, timeout.count());
  const timespec ts{static_cast<time_t>(ns / kNsPerSecond), static_cast<long>(ns % kNsPerSecond)};
  const int rc = ::ppoll(&p, 1, &ts, nullptr);
  if (rc > 0) return (p.revents & POLLIN) != 0 ? WaitResult::kReadable : WaitResult::kError;
  if (rc == 0) return WaitResult::kTimeout;
  return errno == EINTR ? WaitResult::kInterrupted : WaitResult::kError;
}

const UdpSourceCounters& UdpSource::counters() const noexcept { return impl_->counters; }
uint16_t UdpSource::local_port() const noexcept { return impl_->port; }
int UdpSource::native_handle() const noexcept { return impl_->socket.native_handle(); }
int UdpSource::granted_receive_buffer_bytes() const noexcept { return impl_->granted_rcvbuf; }
bool UdpSource::kernel_timestamps_enabled() const noexcept { return impl_->timestamps; }
bool UdpSource::kernel_drop_count_enabled() const noexcept { return impl_->overflow_count; }

}  // namespace drivable::drivers

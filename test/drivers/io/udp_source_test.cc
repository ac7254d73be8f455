// UdpSource over loopback only: datagrams sent from plain sockets in the test (bound to 127.0.0.1 or 127.0.0.2,
// both loopback on Linux) must come back intact with sender address, port and a kernel time stamp; the source
// filter, oversize datagrams and kernel buffer overflow must show in the counters.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "drivers/common/udp_source.h"
#include "test/drivers/io/io_test_frames.h"

namespace drivable::drivers {
namespace {

using namespace std::chrono_literals;
using test::io::Bytes;

int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// A plain UDP sender bound to `from` (an ephemeral port).
class Sender {
 public:
  explicit Sender(const char* from) : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {
    if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "socket");
    sockaddr_in a{};
    a.sin_family = AF_INET;
    ::inet_pton(AF_INET, from, &a.sin_addr);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      throw std::system_error(errno, std::generic_category(), "bind sender");
    }
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Sender() { ::close(fd_); }
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;
  // Multicast goes out on loopback (the default route may not exist in a test sandbox).
  void multicast_on_loopback() const {
    in_addr lo{};
    ::inet_pton(AF_INET, "127.0.0.1", &lo);
    ::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo);
  }
  void send(uint16_t port, const Bytes& payload, const char* to_address = "127.0.0.1") const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    ::inet_pton(AF_INET, to_address, &to.sin_addr);
    const auto n = ::sendto(fd_, payload.data(), payload.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    ASSERT_EQ(n, static_cast<ssize_t>(payload.size())) << std::strerror(errno);
  }
  [[nodiscard]] uint16_t port() const { return port_; }

 private:
  int fd_;
  uint16_t port_ = 0;
};

UdpSourceOptions loopback_options() {
  UdpSourceOptions o;
  o.bind_address = "127.0.0.1";
  o.port = 0;
  o.receive_buffer_bytes = 1 << 20;
  return o;
}

// Collects payloads until `want` arrived or waiting times out (a bound for a broken test, not a speed check).
std::vector<Bytes> receive(UdpSource& s, std::size_t want, std::vector<Packet>* meta = nullptr) {
  std::vector<Bytes> got;
  for (int idle = 0; got.size() < want && idle < 20;) {
    if (s.wait_readable(100ms) != WaitResult::kReadable) {
      ++idle;
      continue;
    }
    for (const Packet& p : s.drain()) {
      got.emplace_back(p.payload.begin(), p.payload.end());
      if (meta != nullptr) meta->push_back(p);
    }
  }
  return got;
}

TEST(UdpSource, ReceivesDatagramsWithSenderAndKernelTimestamp) {
  UdpSource source(loopback_options());
  ASSERT_NE(source.local_port(), 0);
  Sender tx("127.0.0.1");
  const int64_t before = realtime_ns();
  std::vector<Bytes> sent;
  for (int i = 0; i < 10; ++i) {
    sent.push_back(test::io::payload_bytes(1206, static_cast<uint8_t>(i)));
    tx.send(source.local_port(), sent.back());
  }
  std::vector<Packet> meta;
  const std::vector<Bytes> got = receive(source, sent.size(), &meta);
  const int64_t after = realtime_ns();
  ASSERT_EQ(got, sent);  // loopback keeps order
  for (const Packet& p : meta) {
    EXPECT_EQ(p.src_ip, ipv4(127, 0, 0, 1));
    EXPECT_EQ(p.src_port, tx.port());
    EXPECT_EQ(p.dst_port, source.local_port());
    EXPECT_EQ(p.dst_ip, ipv4(127, 0, 0, 1));
    EXPECT_GE(p.time_ns, before);  // a CLOCK_REALTIME stamp taken between send and receive
    EXPECT_LE(p.time_ns, after);
  }
  EXPECT_TRUE(source.kernel_timestamps_enabled());
  EXPECT_EQ(source.counters().host_timestamps, 0u);
  EXPECT_EQ(source.counters().datagrams, 10u);
  EXPECT_EQ(source.counters().delivered, 10u);
}

TEST(UdpSource, DrainWithNothingWaitingReturnsEmptyAndWaitTimesOut) {
  UdpSource source(loopback_options());
  EXPECT_TRUE(source.drain().empty());
  EXPECT_EQ(source.wait_readable(5ms), WaitResult::kTimeout);
  EXPECT_EQ(source.counters().receive_errors, 0u);
}

TEST(UdpSource, DropsAndCountsSendersNotAllowed) {
  UdpSourceOptions o = loopback_options();
  o.allowed_sources = {"127.0.0.2"};
  UdpSource source(o);
  Sender allowed("127.0.0.2");
  Sender other("127.0.0.1");
  for (int i = 0; i < 5; ++i) {
    other.send(source.local_port(), Bytes(100, 0xAA));
    allowed.send(source.local_port(), Bytes(100, static_cast<uint8_t>(i)));
  }
  std::vector<Packet> meta;
  const std::vector<Bytes> got = receive(source, 5, &meta);
  ASSERT_EQ(got.size(), 5u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i], Bytes(100, static_cast<uint8_t>(i)));
    EXPECT_EQ(meta[i].src_ip, ipv4(127, 0, 0, 2));
  }
  EXPECT_EQ(source.counters().dropped_source, 5u);
  EXPECT_EQ(source.counters().datagrams, 10u);
}

TEST(UdpSource, OversizeDatagramsAreDroppedAndCounted) {
  UdpSourceOptions o = loopback_options();
  o.max_datagram_bytes = 1248;
  UdpSource source(o);
  Sender tx("127.0.0.1");
  tx.send(source.local_port(), Bytes(1249, 1));
  tx.send(source.local_port(), Bytes(1248, 2));
  const std::vector<Bytes> got = receive(source, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], Bytes(1248, 2));
  EXPECT_EQ(source.counters().dropped_oversize, 1u);
}

TEST(UdpSource, BatchesNeverExceedTheConfiguredSize) {
  UdpSourceOptions o = loopback_options();
  o.batch_packets = 4;
  UdpSource source(o);
  Sender tx("127.0.0.1");
  for (int i = 0; i < 10; ++i) tx.send(source.local_port(), Bytes(64, static_cast<uint8_t>(i)));
  ASSERT_EQ(source.wait_readable(1s), WaitResult::kReadable);
  std::size_t largest = 0, total = 0;
  for (int idle = 0; total < 10 && idle < 20;) {
    const auto batch = source.drain();
    if (batch.empty()) {
      ++idle;
      (void)source.wait_readable(50ms);
      continue;
    }
    largest = std::max(largest, batch.size());
    total += batch.size();
  }
  EXPECT_EQ(total, 10u);
  EXPECT_LE(largest, 4u);
  EXPECT_GE(source.counters().full_batches, 1u);
}

TEST(UdpSource, KernelDropsAreReportedWhenTheBufferOverflows) {
  UdpSourceOptions o = loopback_options();
  o.receive_buffer_bytes = 4096;  // the kernel rounds this up to its minimum; far below 300 x 1206 bytes
  UdpSource source(o);
  ASSERT_TRUE(source.kernel_drop_count_enabled());
  EXPECT_GT(source.granted_receive_buffer_bytes(), 0);
  EXPECT_LT(source.granted_receive_buffer_bytes(), 300 * 1206);
  Sender tx("127.0.0.1");
  for (int i = 0; i < 300; ++i) tx.send(source.local_port(), Bytes(1206, 0));
  std::size_t got = 0;
  while (source.wait_readable(20ms) == WaitResult::kReadable) got += source.drain().size();
  EXPECT_GT(got, 0u);
  EXPECT_LT(got, 300u);
  // The kernel stamps each datagram with the drop count at the time it was queued, so the drops after the last
  // datagram that fitted become visible with the next one.
  tx.send(source.local_port(), Bytes(10, 1));
  ASSERT_EQ(receive(source, 1).size(), 1u);
  EXPECT_EQ(source.counters().kernel_drops, 300u - got);
}

TEST(UdpSource, ReceiveBufferRequestIsReadBack) {
  UdpSourceOptions o = loopback_options();
  o.receive_buffer_bytes = 64 * 1024;
  UdpSource source(o);
  // Linux reports twice the request (its bookkeeping share) when rmem_max allows the request.
  EXPECT_GE(source.granted_receive_buffer_bytes(), 64 * 1024);
}

TEST(UdpSource, JoinsAMulticastGroupOnLoopback) {
  UdpSourceOptions o = loopback_options();
  o.bind_address = "239.255.77.1";  // binding the group address keeps other groups' traffic out
  o.multicast_group = "239.255.77.1";
  o.multicast_interface = "127.0.0.1";
  std::unique_ptr<UdpSource> source;
  try {
    source = std::make_unique<UdpSource>(o);
  } catch (const std::system_error& e) {
    std::fprintf(stderr, "\n*** SKIPPED: no multicast on loopback here: %s ***\n\n", e.what());
    GTEST_SKIP() << "multicast join on 127.0.0.1 refused: " << e.what();
  }
  Sender tx("127.0.0.1");
  tx.multicast_on_loopback();
  tx.send(source->local_port(), Bytes(1248, 5), "239.255.77.1");
  const std::vector<Bytes> got = receive(*source, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], Bytes(1248, 5));
}

TEST(UdpSource, SetupErrorsThrow) {
  UdpSourceOptions bad = loopback_options();
  bad.bind_address = "not-an-address";
  EXPECT_THROW(UdpSource{bad}, std::invalid_argument);

  UdpSourceOptions bad_src = loopback_options();
  bad_src.allowed_sources = {"300.1.1.1"};
  EXPECT_THROW(UdpSource{bad_src}, std::invalid_argument);

  UdpSource first(loopback_options());
  UdpSourceOptions same = loopback_options();
  same.port = first.local_port();  // already bound, no SO_REUSEADDR on either
  EXPECT_THROW(UdpSource{same}, std::system_error);

  UdpSourceOptions not_group = loopback_options();
  not_group.multicast_group = "10.1.2.3";
  EXPECT_THROW(UdpSource{not_group}, std::invalid_argument);
}

TEST(ParseIpv4, HostOrder) {
  EXPECT_EQ(parse_ipv4("192.168.1.201", "x"), ipv4(192, 168, 1, 201));
  EXPECT_THROW(parse_ipv4("192.168.1", "x"), std::invalid_argument);
}

}  // namespace
}  // namespace drivable::drivers

// drivable-listen on a capture of the grid stream written by GridSender: one line per frame with the right
// sequence and cell counts, exit 0 at the end of the capture, a PNG of the grid size plus legend.
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/output/grid_encoder.h"
#include "pipeline/output/grid_sender.h"
#include "test/support/test_paths.h"

namespace drivable {
namespace {

std::filesystem::path listen_binary() { return test::binary_dir() / "tools" / "drivable-listen"; }

std::filesystem::path tmp(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("drivable-listen-test-" + std::to_string(::getpid()) + "-" + name);
}

struct ToolRun {
  int status = -1;
  std::string out;
};

ToolRun run(const std::string& args) {
  ToolRun r;
  const std::string cmd = listen_binary().string() + " " + args + " 2>/dev/null";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) r.out += buf.data();
  r.status = ::pclose(p);
  return r;
}

// Frame k: obstacles in the first k+1 rows, drivable in the next 10, the rest unknown.
std::filesystem::path write_stream(int frames, const config::GridConfig& g) {
  const auto path = tmp("stream.pcap");
  pipeline::output::GridSenderOptions so;
  so.network = false;
  so.output_pcap = path.string();
  pipeline::output::GridEncoderOptions eo;
  eo.max_datagram_bytes = 300;  // several fragments even for small frames
  pipeline::output::GridEncoder enc(g, eo);
  pipeline::output::GridSender sender(so);
  pipeline::OutputGrid grid;
  grid.allocate(g);
  for (int k = 0; k < frames; ++k) {
    std::fill(grid.cls.begin(), grid.cls.end(), uint8_t{0});
    for (int r = 0; r < k + 1 + 10; ++r) {
      for (int c = 0; c < g.cols; ++c) {
        grid.cls[static_cast<std::size_t>(r * g.cols + c)] = r <= k ? 2 : 1;
      }
    }
    grid.cls[static_cast<std::size_t>(g.rows * g.cols - 1 - k)] = 3;  // a varying detail far away
    pipeline::output::GridFrameMeta m;
    m.sequence = static_cast<uint64_t>(k);
    m.scan_time_ns = 1'700'000'000'000'000'000 + k * 100'000'000LL;
    EXPECT_EQ(enc.encode(grid, m), pipeline::output::EncodeStatus::kOk);
    sender.send(enc, m.scan_time_ns);
  }
  sender.flush();
  return path;
}

class Listen : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(listen_binary())) {
      FAIL() << listen_binary() << " not built: build the drivable-listen target before this test";
    }
    g_.rows = 120;
    g_.cols = 80;
    g_.vehicle_row = 40;
    g_.vehicle_col = 40;
  }
  config::GridConfig g_;
};

TEST_F(Listen, PrintsOneLinePerFrameWithCellCounts) {
  const auto pcap = write_stream(5, g_);
  const ToolRun r = run("--pcap " + pcap.string());
  EXPECT_EQ(r.status, 0) << r.out;
  // (std::regex is avoided: GCC 12 reports maybe-uninitialized inside <regex> at -O2.)
  std::istringstream lines(r.out);
  std::string text;
  int k = 0;
  for (; std::getline(lines, text); ++k) {
    unsigned long long seq = 0;
    int unknown = 0, drivable = 0, obstacle = 0, ground = 0, bytes = 0, fragments = 0;
    char when[40] = {};
    ASSERT_EQ(std::sscanf(text.c_str(),
                          "seq=%llu time=%39s cells unknown=%d drivable=%d obstacle=%d ground=%d bytes=%d fragments=%d",
                          &seq, when, &unknown, &drivable, &obstacle, &ground, &bytes, &fragments),
              8)
        << text;
    EXPECT_EQ(seq, static_cast<unsigned long long>(k));
    EXPECT_EQ(obstacle, (k + 1) * g_.cols);  // obstacle rows
    EXPECT_EQ(drivable, 10 * g_.cols);       // drivable rows
    EXPECT_EQ(ground, 1);
    EXPECT_EQ(unknown + drivable + obstacle + ground, g_.rows * g_.cols);
    EXPECT_GE(fragments, 1);
    EXPECT_GT(bytes, 0);
    EXPECT_NE(text.find(" age_ms="), std::string::npos);
  }
  EXPECT_EQ(k, 5) << r.out;
  EXPECT_NE(r.out.find("time=2023-11-14T22:13:20.000Z"), std::string::npos) << r.out;
}

TEST_F(Listen, FramesOptionStopsEarly) {
  const auto pcap = write_stream(5, g_);
  const ToolRun r = run("--pcap " + pcap.string() + " --frames 2");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2) << r.out;
}

TEST_F(Listen, WritesAPngOfTheGridWithALegend) {
  const auto pcap = write_stream(3, g_);
  const auto png = tmp("grid.png");
  const ToolRun r = run("--pcap " + pcap.string() + " --png " + png.string() + " --png-scale 2");
  ASSERT_EQ(r.status, 0);
  std::ifstream in(png, std::ios::binary);
  std::vector<unsigned char> head(24);
  in.read(reinterpret_cast<char*>(head.data()), 24);
  ASSERT_EQ(in.gcount(), 24);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  EXPECT_TRUE(std::equal(sig, sig + 8, head.begin()));
  const auto be32 = [&](int o) {
    return (head[static_cast<std::size_t>(o)] << 24) | (head[static_cast<std::size_t>(o) + 1] << 16) |
           (head[static_cast<std::size_t>(o) + 2] << 8) | head[static_cast<std::size_t>(o) + 3];
  };
  EXPECT_GE(be32(16), 2 * g_.cols);  // width: the grid, or the legend if wider
  EXPECT_GT(be32(20), 2 * g_.rows);  // height: the grid plus the legend below it
}

TEST_F(Listen, BadInputIsAnErrorExit) {
  EXPECT_NE(run("--pcap /nonexistent.pcap").status, 0);
  EXPECT_NE(run("").status, 0);
  EXPECT_NE(run("--udp nonsense").status, 0);
}

}  // namespace
}  // namespace drivable

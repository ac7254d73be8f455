// The committed corpus of test/fuzz/velodyne_decoder_fuzz: every file parses into records the decoder accepts
// (so the fuzzer starts from real packets). The DISABLED_ test rewrites the corpus from the encoder; run it by
// hand with --gtest_also_run_disabled_tests --gtest_filter=*WriteCorpus* after changing the encoding.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "drivers/common/scan_assembler.h"
#include "drivers/registry/registry.h"
#include "test/drivers/common/pool_sink.h"
#include "test/support/group_returns.h"
#include "test/support/test_paths.h"

namespace drivable::drivers {
namespace {

const char* const kModels[8] = {"vlp16", "vlp16-hires", "vlp32c", "hdl32e", "hdl64e-s2", "hdl64e-s3", "vls128", "vlp16"};

std::filesystem::path corpus_dir() { return ::drivable::test::source_dir() / "test/fuzz/corpus/velodyne_decoder_fuzz"; }

// Selector byte then [u16 BE length][payload] records: the fuzz target's input format.
std::vector<uint8_t> corpus_file(int model_index, bool dual, int packets) {
  const SensorModel& m = *find_model(kModels[model_index]);
  auto enc = make_encoder(m, m.nominal, dual);
  std::vector<EncodedPacket> out;
  std::vector<float> r(static_cast<std::size_t>(m.lasers));
  std::vector<float> r2(r.size());
  std::vector<uint8_t> in(r.size(), 40);
  for (std::size_t l = 0; l < r.size(); ++l) {
    r[l] = l % 5 == 0 ? 0.0f : 4.0f + static_cast<float>(l) * 0.3f;
    r2[l] = r[l] + (l % 3 == 0 ? 2.0f : 0.0f);
  }
  const auto gns = static_cast<int64_t>(m.group_period_us * 1000.0);
  int g = 0;
  while (static_cast<int>(out.size()) < packets) {
    const float azimuth_deg = std::fmod(359.0f + static_cast<float>(g) * 0.2f, 360.0f);  // crosses the wrap
    enc->add_group(test::group_returns(azimuth_deg, 1'000'000'000'000LL + g * gns, {r, in}, {r2, in}, dual), out);
    ++g;
  }
  std::vector<uint8_t> bytes = {static_cast<uint8_t>(model_index | (dual ? 8 : 0))};
  for (int i = 0; i < packets; ++i) {
    const auto& p = out[static_cast<std::size_t>(i)].payload;
    bytes.push_back(static_cast<uint8_t>(p.size() >> 8));
    bytes.push_back(static_cast<uint8_t>(p.size() & 0xFF));
    bytes.insert(bytes.end(), p.begin(), p.end());
  }
  return bytes;
}

struct Entry {
  int model;
  bool dual;
};
constexpr Entry kEntries[] = {{0, false}, {0, true}, {2, false}, {3, false}, {5, true}, {6, false}, {6, true}, {4, false}};

TEST(VelodyneFuzzCorpus, DISABLED_WriteCorpus) {
  std::filesystem::create_directories(corpus_dir());
  for (const Entry& e : kEntries) {
    const auto bytes = corpus_file(e.model, e.dual, 4);
    const auto name = std::string(kModels[e.model]) + (e.dual ? "_dual" : "_single") + ".bin";
    std::ofstream(corpus_dir() / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                               static_cast<std::streamsize>(bytes.size()));
  }
}

TEST(VelodyneFuzzCorpus, EveryFileDecodesCleanly) {
  ASSERT_TRUE(std::filesystem::is_directory(corpus_dir())) << corpus_dir();
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(corpus_dir())) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GE(bytes.size(), 1u);
    const SensorModel& m = *find_model(kModels[bytes[0] & 7]);
    DecoderOptions opt;
    opt.dual_layers = (bytes[0] & 8) != 0;
    auto dec = make_decoder(m, m.nominal, opt);
    const ImageGeometry g = make_geometry(m.nominal, m.columns_at(600), opt.dual_layers ? 2 : 1);
    testing::PoolSink sink(g, 4);
    ScanAssembler a(g, {}, sink);
    std::size_t at = 1;
    int records = 0;
    while (at + 2 <= bytes.size()) {
      const std::size_t len = (static_cast<std::size_t>(bytes[at]) << 8) | bytes[at + 1];
      at += 2;
      ASSERT_LE(at + len, bytes.size()) << entry.path();
      EXPECT_EQ(dec->decode(std::span<const uint8_t>(bytes.data() + at, len), 0, a), PacketError::kNone) << entry.path();
      at += len;
      ++records;
    }
    EXPECT_GT(records, 0);
    EXPECT_GT(dec->counters().points, 0u) << entry.path();
    ++files;
  }
  EXPECT_GE(files, 4);
}

}  // namespace
}  // namespace drivable::drivers

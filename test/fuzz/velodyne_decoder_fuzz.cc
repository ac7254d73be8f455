// libFuzzer target for the Velodyne decoder loop and the scan assembler behind it.
// Input: byte 0 selects the model (low 3 bits), dual layers (bit 3), sensor time (bit 4) and a cut angle
// (bit 5); then records of [length: u16 big-endian][payload], each fed as one data packet (lengths past the
// input are clipped). Every finding is a crash, a sanitizer report or a broken invariant (abort).
#include <array>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <span>
#include <vector>

#include "drivers/common/scan_assembler.h"
#include "drivers/registry/registry.h"
#include "test/support/scan_frame_pool.h"

namespace {

using namespace drivable::drivers;

constexpr std::array<const char*, 8> kModels = {"vlp16", "vlp16-hires", "vlp32c", "hdl32e",
                                                "hdl64e-s2", "hdl64e-s3", "vls128", "vlp16"};

// Frames are recycled at once: the target checks each published scan's invariants and gives it back.
class RecyclingSink final : public drivable::test::PooledScanSink {
 public:
  RecyclingSink(const ImageGeometry& g, int frames) : PooledScanSink(g, frames), geometry_(g) {}
  void publish(Scan& s) noexcept override {
    if (s.image.rows != geometry_.rows || s.image.cols != geometry_.cols) std::abort();
    if (s.points > 0 && s.end_time_ns < s.start_time_ns) std::abort();
    // The full pixel check only for the 16/32-laser images, to keep the fuzzer fast.
    if (s.image.range_m.size() <= 80'000) check_pixels(s);
    release(s);
  }

 private:
  static void check_pixels(const Scan& s) noexcept {
    uint32_t points = 0;
    for (std::size_t i = 0; i < s.image.range_m.size(); ++i) {
      if (s.image.range_m[i] > 0.0f) {
        ++points;
        if (!(s.image.azimuth_deg[i] >= 0.0f && s.image.azimuth_deg[i] < 360.0f)) std::abort();
      }
    }
    if (points != s.points) std::abort();
  }

  ImageGeometry geometry_;
};

struct Target {
  const SensorModel* model;
  ImageGeometry geometry[2];  // single layer, two layers
  std::unique_ptr<RecyclingSink> sink[2];
};

Target& target(int index) {
  static std::array<std::unique_ptr<Target>, kModels.size()> targets;
  auto& t = targets[static_cast<std::size_t>(index)];
  if (!t) {
    t = std::make_unique<Target>();
    t->model = find_model(kModels[static_cast<std::size_t>(index)]);
    for (int l = 0; l < 2; ++l) {
      t->geometry[l] = make_geometry(t->model->nominal, t->model->columns_at(600.0), l + 1);
      t->sink[l] = std::make_unique<RecyclingSink>(t->geometry[l], 3);
    }
  }
  return *t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t selector = data[0];
  Target& t = target(selector & 7);
  const bool dual = (selector & 8) != 0;
  DecoderOptions opt;
  opt.dual_layers = dual;
  opt.sensor_time = (selector & 16) != 0;
  AssemblerOptions aopt;
  if ((selector & 32) != 0) aopt.cut_azimuth_deg = 123.45f;
  auto decoder = make_decoder(*t.model, t.model->nominal, opt);
  ScanAssembler assembler(t.geometry[dual ? 1 : 0], aopt, *t.sink[dual ? 1 : 0]);
  std::size_t at = 1;
  int64_t time = 1'600'000'000'000'000'000LL;
  uint64_t fed = 0;
  while (at + 2 <= size) {
    const std::size_t len = (static_cast<std::size_t>(data[at]) << 8) | data[at + 1];
    at += 2;
    const std::size_t n = len < size - at ? len : size - at;
    (void)decoder->decode(std::span<const uint8_t>(data + at, n), time, assembler);
    ++fed;
    at += n;
    time += 1'327'000;
  }
  assembler.flush(time);
  const DecodeCounters& c = decoder->counters();
  uint64_t rejected = 0;
  for (uint64_t r : c.rejected) rejected += r;
  if (c.data_packets + rejected != fed) std::abort();
  return 0;
}

// The body of a vendor decoder fuzz target (test/fuzz/<family>_decoder_fuzz.cc), shared by the families whose
// decoders have a data and an aux (DIFOP) path. Header-only: each fuzz target is its own executable.
//
// Input: records of [selector u8][length u16 LE][payload]; (selector & 0x7F) % models picks the model, bit 7
// sends the payload to the aux path. A record running past the end takes the rest of the input. Decoder state
// persists across inputs per model, as in a long-running daemon; every model feeds the real ScanAssembler.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "drivers/common/decoder.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/common/sensor_model.h"

namespace drivable::drivers::test_support {

using DecoderFactory = std::unique_ptr<Decoder> (*)(const SensorModel&, const Calibration&, const DecoderOptions&);

class DecoderFuzzer {
 public:
  DecoderFuzzer(std::span<const SensorModel* const> models, DecoderFactory make_decoder) {
    for (const SensorModel* m : models) {
      Sensor s;
      DecoderOptions options;
      options.dual_layers = true;
      s.decoder = make_decoder(*m, m->nominal, options);
      s.geometry = make_geometry(m->nominal, m->columns_at(600.0), 2);
      s.frames = std::make_unique<Frames>(s.geometry);
      AssemblerOptions ao;
      ao.groups_per_packet = m->groups_per_packet;
      s.assembler = std::make_unique<ScanAssembler>(s.geometry, ao, *s.frames);
      sensors_.push_back(std::move(s));
    }
  }

  void run(const uint8_t* data, std::size_t size) {
    std::size_t at = 0;
    int64_t time_ns = 1'700'000'000'000'000'000;
    while (at < size) {
      const uint8_t selector = data[at];
      std::size_t length = size - at - 1;
      std::size_t start = at + 1;
      if (size - at >= 3) {
        const std::size_t wanted = data[at + 1] | (std::size_t{data[at + 2]} << 8);
        start = at + 3;
        length = std::min(wanted, size - start);
      }
      Sensor& s = sensors_[(selector & 0x7F) % sensors_.size()];
      const std::span<const uint8_t> payload(data + start, length);
      time_ns += 666'666;
      if (selector & 0x80) {
        (void)s.decoder->decode_aux(payload, time_ns);
      } else {
        (void)s.decoder->decode(payload, time_ns, *s.assembler);
      }
      at = start + length;
    }
    for (Sensor& s : sensors_) s.assembler->flush(time_ns);
  }

 private:
  class Frames final : public ScanSink {
   public:
    explicit Frames(const ImageGeometry& g) {
      for (Scan& s : scans_) s.image.allocate(g.rows, g.cols, g.layers);
    }
    Scan* acquire() noexcept override {
      Scan* s = &scans_[next_++ % scans_.size()];
      s->image.clear();
      return s;
    }
    void publish(Scan& scan) noexcept override {
      // Every stored pixel must be a real return of a real row.
      for (int i = 0; i < scan.image.pixels_per_layer() * scan.image.layers; ++i) {
        if (scan.image.has_return(i) && !(scan.image.range_m[static_cast<std::size_t>(i)] < 1000.0f)) {
          __builtin_trap();
        }
      }
    }

   private:
    std::array<Scan, 3> scans_;
    std::size_t next_ = 0;
  };

  struct Sensor {
    std::unique_ptr<Decoder> decoder;
    ImageGeometry geometry;
    std::unique_ptr<Frames> frames;
    std::unique_ptr<ScanAssembler> assembler;
  };

  std::vector<Sensor> sensors_;
};

}  // namespace drivable::drivers::test_support

#include "tools/dump/dump.h"

#include <cerrno>
#include <cinttypes>
#include <cstring>
#include <deque>
#include <memory>
#include <utility>
#include <vector>

#include "drivers/common/decoder.h"
#include "drivers/common/pcap_reader.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/registry/registry.h"

namespace drivable::tools::dump {
namespace {

using drivers::Scan;

// Enough frames for the assembler's two open rotations plus the ones waiting to be written.
constexpr int kFrames = 4;

// Frames of one geometry; published scans wait in `ready` until the main loop has written them.
class FramePool final : public drivers::ScanSink {
 public:
  FramePool(const drivers::ImageGeometry& g, int frames) : frames_(static_cast<std::size_t>(frames)) {
    for (Scan& s : frames_) {
      s.image.allocate(g.rows, g.cols, g.layers);
      free_.push_back(&s);
    }
    ready_.reserve(frames_.size());
  }
  Scan* acquire() noexcept override {
    if (free_.empty()) return nullptr;
    Scan* s = free_.back();
    free_.pop_back();
    return s;
  }
  void publish(Scan& scan) noexcept override { ready_.push_back(&scan); }
  // Hands every published scan to `f` in publication order and takes the frames back.
  template <typename F>
  void take_ready(F&& f) {
    for (Scan* s : ready_) {
      f(*s);
      free_.push_back(s);
    }
    ready_.clear();
  }

 private:
  std::deque<Scan> frames_;
  std::vector<Scan*> free_;
  std::vector<Scan*> ready_;
};

void write_rows(std::FILE* out, const Scan& scan) {
  const drivers::RangeImage& im = scan.image;
  for (int layer = 0; layer < im.layers; ++layer) {
    for (int row = 0; row < im.rows; ++row) {
      const float elevation = im.row_elevation_deg[static_cast<std::size_t>(row)];
      for (int col = 0; col < im.cols; ++col) {
        const int i = im.index(layer, row, col);
        if (!im.has_return(i)) continue;
        const auto k = static_cast<std::size_t>(i);
        // Millimetre-and-better precision: ranges are quantised to 2-5 mm by the sensors.
        std::fprintf(out, "%" PRIu64 ",%d,%d,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%u,%u,%" PRId64 "\n", scan.sequence, row,
                     col, static_cast<double>(im.azimuth_deg[k]), static_cast<double>(elevation),
                     static_cast<double>(im.range_m[k]), static_cast<double>(im.x[k]), static_cast<double>(im.y[k]),
                     static_cast<double>(im.z[k]), unsigned{im.intensity[k]}, unsigned{im.return_index[k]},
                     scan.start_time_ns + static_cast<int64_t>(im.time_offset_ns[k]));
      }
    }
  }
}

void write_summary(std::FILE* out, const Scan& scan, bool written) {
  std::fprintf(out,
               "rotation %" PRIu64 ": points %u, coverage %.3f (%u of %u packets), gaps %u, azimuth %.2f..%.2f deg, "
               "%s%s\n",
               scan.sequence, scan.points, scan.coverage(), scan.received_packets, scan.expected_packets, scan.gaps,
               static_cast<double>(scan.first_azimuth_deg), static_cast<double>(scan.last_azimuth_deg),
               scan.complete ? "complete" : "partial", written ? "" : " (not written: partial)");
}

void write_counters(std::FILE* out, const drivers::PcapReader& reader, const drivers::Decoder& decoder,
                    const drivers::ScanAssembler& assembler) {
  const auto& pc = reader.counters();
  std::fprintf(out, "capture: %" PRIu64 " records, %" PRIu64 " UDP datagrams on the sensor's ports", pc.records,
               pc.delivered);
  for (std::size_t k = 1; k < pc.skipped.size(); ++k) {
    if (pc.skipped[k] != 0) {
      std::fprintf(out, ", %s %" PRIu64, drivers::to_string(static_cast<drivers::FrameKind>(k)), pc.skipped[k]);
    }
  }
  if (pc.ip_length_wrong != 0) std::fprintf(out, ", ip_length_wrong %" PRIu64, pc.ip_length_wrong);
  if (pc.time_regressions != 0) std::fprintf(out, ", time_regressions %" PRIu64, pc.time_regressions);
  const auto& dc = decoder.counters();
  std::fprintf(out, "\ndecoder: %" PRIu64 " data packets, %" PRIu64 " aux packets, %" PRIu64 " points, %" PRIu64
               " out of range",
               dc.data_packets, dc.aux_packets, dc.points, dc.out_of_range);
  for (std::size_t k = 1; k < dc.rejected.size(); ++k) {
    if (dc.rejected[k] != 0) {
      std::fprintf(out, ", %s %" PRIu64, drivers::to_string(static_cast<drivers::PacketError>(k)), dc.rejected[k]);
    }
  }
  const auto& ac = assembler.counters();
  std::fprintf(out, "\nassembler: %" PRIu64 " rotations published, %" PRIu64 " incomplete", ac.scans_published,
               ac.scans_incomplete);
  const std::pair<const char*, uint64_t> dropped[] = {
      {"rotations_dropped_no_frame", ac.scans_dropped_no_frame},
      {"rotations_skipped", ac.rotations_skipped},
      {"groups_backward", ac.groups_backward},
      {"groups_late", ac.groups_late},
      {"groups_invalid", ac.groups_invalid},
      {"returns_late", ac.returns_late},
      {"returns_invalid", ac.returns_invalid},
      {"pixel_collisions", ac.pixel_collisions},
      {"frame_mismatch", ac.frame_mismatch},
      {"time_offset_clamped", ac.time_offset_clamped},
  };
  for (const auto& [name, value] : dropped) {
    if (value != 0) std::fprintf(out, ", %s %" PRIu64, name, value);
  }
  std::fprintf(out, "\n");
}

}  // namespace

int run(const DumpOptions& options, std::FILE* err) {
  const drivers::SensorModel* model = drivers::find_model(options.sensor);
  if (model == nullptr) {
    std::fprintf(err, "drivable-dump: unknown sensor model '%s'; known models:", options.sensor.c_str());
    for (const drivers::SensorModel* m : drivers::all_models()) {
      std::fprintf(err, " %.*s", static_cast<int>(m->id.size()), m->id.data());
    }
    std::fprintf(err, "\n");
    return kExitSetup;
  }
  const drivers::CalibrationResult cal = drivers::load_calibration(*model, options.calibration);
  if (!cal.ok()) {
    std::fprintf(err, "drivable-dump: calibration: %s\n", cal.error.c_str());
    return kExitSetup;
  }
  if (options.port < 0 || options.port > 65535) {
    std::fprintf(err, "drivable-dump: --port %d is not a UDP port\n", options.port);
    return kExitSetup;
  }
  const uint16_t data_port = options.port != 0 ? static_cast<uint16_t>(options.port) : model->data_port;
  const uint16_t aux_port = model->aux_port;

  drivers::PortFilter ports{data_port};
  if (aux_port != 0) ports.add(aux_port);
  auto opened = drivers::PcapReader::open(options.pcap, ports);
  if (!opened.ok()) {
    std::fprintf(err, "drivable-dump: %s\n", opened.error.c_str());
    return kExitSetup;
  }
  drivers::PcapReader& reader = *opened.reader;

  drivers::DecoderOptions dopt;
  dopt.dual_layers = options.dual_layers;
  std::unique_ptr<drivers::Decoder> decoder = drivers::make_decoder(*model, cal.calibration, dopt);
  if (!decoder) {
    std::fprintf(err, "drivable-dump: no decoder for model '%s' yet\n", options.sensor.c_str());
    return kExitSetup;
  }
  const drivers::ImageGeometry geometry =
      drivers::make_geometry(cal.calibration, model->columns_at(options.rpm), options.dual_layers ? 2 : 1);
  FramePool pool(geometry, kFrames);
  drivers::AssemblerOptions aopt;
  aopt.cut_azimuth_deg = options.cut_deg;
  aopt.groups_per_packet = model->groups_per_packet;
  aopt.nominal_calibration = cal.calibration.nominal;
  drivers::ScanAssembler assembler(geometry, aopt, pool);

  const bool csv_to_stdout = options.csv == "-" || (options.csv.empty() && !options.summary);
  std::FILE* csv = nullptr;
  if (csv_to_stdout) {
    csv = stdout;
  } else if (!options.csv.empty()) {
    csv = std::fopen(options.csv.c_str(), "w");
    if (csv == nullptr) {
      std::fprintf(err, "drivable-dump: cannot create %s: %s\n", options.csv.c_str(), std::strerror(errno));
      return kExitSetup;
    }
  }
  std::FILE* summary = options.summary ? (csv_to_stdout ? err : stdout) : nullptr;
  if (csv != nullptr) std::fprintf(csv, "%s\n", kCsvHeader);

  int written = 0;
  const auto want_more = [&] { return options.rotations <= 0 || written < options.rotations; };
  const auto emit = [&](const Scan& scan) {
    const bool take = want_more() && (scan.complete || options.include_partial);
    if (take && csv != nullptr) write_rows(csv, scan);
    if (take) ++written;
    if (summary != nullptr && (take || want_more())) write_summary(summary, scan, take);
  };

  bool nominal = cal.calibration.nominal;
  drivers::Packet packet;
  drivers::ReadStatus status = drivers::ReadStatus::kPacket;
  int64_t last_time_ns = 0;
  while (want_more() && (status = reader.next(packet)) == drivers::ReadStatus::kPacket) {
    last_time_ns = packet.time_ns;
    if (packet.dst_port == data_port) {
      (void)decoder->decode(packet.payload, packet.time_ns, assembler);  // rejections are counted by the decoder
    } else {
      (void)decoder->decode_aux(packet.payload, packet.time_ns);
      if (nominal && !decoder->calibration().nominal) {
        // The sensor sent its own angle table (RoboSense DIFOP): re-sort the rows from the next rotation on.
        nominal = false;
        (void)assembler.set_geometry(
            drivers::make_geometry(decoder->calibration(), geometry.cols, geometry.layers));
        assembler.set_nominal_calibration(false);
      }
    }
    pool.take_ready(emit);
  }
  if (want_more()) {
    assembler.flush(last_time_ns);
    pool.take_ready(emit);
  }
  if (summary != nullptr) write_counters(summary, reader, *decoder, assembler);

  int rc = kExitOk;
  if (status == drivers::ReadStatus::kError) {
    std::fprintf(err, "drivable-dump: %s\n", reader.error().message.c_str());
    rc = kExitCapture;
  }
  if (csv != nullptr && csv != stdout) {
    if (std::fclose(csv) != 0) {
      std::fprintf(err, "drivable-dump: writing %s failed: %s\n", options.csv.c_str(), std::strerror(errno));
      rc = kExitSetup;
    }
  } else if (csv == stdout && std::fflush(stdout) != 0) {
    rc = kExitSetup;
  }
  return rc;
}

}  // namespace drivable::tools::dump

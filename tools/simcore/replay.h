// Decodes a capture through the normal drivers (PcapReader -> model decoder -> ScanAssembler) into a small pool
// of pipeline Frames and hands every published scan to a callback, in order. This is what the daemon's replay
// does minus the threads; drivable-eval and the simulator's decode test use it. Setup-style code.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "drivers/common/decoder.h"
#include "drivers/common/pcap_reader.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/registry/registry.h"
#include "pipeline/stages/stage.h"

namespace drivable::sim {

struct ReplayOptions {
  double rpm = 600.0;
  std::optional<Eigen::Isometry3f> sensor_to_vehicle;  // mounting pose: points in the vehicle frame
  drivers::DecoderOptions decoder;
};

struct ReplayStats {
  uint64_t data_packets = 0;
  uint64_t aux_packets = 0;
  uint64_t rejected_packets = 0;
  uint64_t scans = 0;
  uint64_t complete_scans = 0;
  drivers::DecodeCounters decoder;
  drivers::AssemblerCounters assembler;
  std::string error;  // empty on success
};

// The frame pool: scans come from free frames and are queued in publish order for the callback.
class FramePoolSink final : public drivers::ScanSink {
 public:
  explicit FramePoolSink(std::vector<pipeline::Frame>& frames) : frames_(frames), busy_(frames.size(), 0) {}
  drivers::Scan* acquire() noexcept override {
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      if (!busy_[i]) {
        busy_[i] = 1;
        frames_[i].scan.image.clear();
        return &frames_[i].scan;
      }
    }
    return nullptr;
  }
  void publish(drivers::Scan& scan) noexcept override {
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      if (&frames_[i].scan == &scan) ready_.push_back(i);
    }
  }
  template <typename F>
  void drain(F&& on_frame) {
    for (std::size_t k = 0; k < ready_.size(); ++k) {
      on_frame(frames_[ready_[k]]);
      busy_[ready_[k]] = 0;
    }
    ready_.clear();
  }

 private:
  std::vector<pipeline::Frame>& frames_;
  std::vector<uint8_t> busy_;
  std::vector<std::size_t> ready_;
};

// `frames` must be allocated with the geometry's image size (at least 4: the assembler may hold two open scans).
template <typename F>
ReplayStats replay_capture(const std::string& pcap_path, const drivers::SensorModel& model,
                           const drivers::Calibration& calibration, const drivers::ImageGeometry& geometry,
                           const ReplayOptions& options, std::vector<pipeline::Frame>& frames, F&& on_frame) {
  ReplayStats st;
  drivers::PortFilter ports;
  ports.add(model.data_port);
  if (model.aux_port != 0) ports.add(model.aux_port);
  auto opened = drivers::PcapReader::open(pcap_path, ports);
  if (!opened.ok()) {
    st.error = opened.error;
    return st;
  }
  auto decoder = drivers::make_decoder(model, calibration, options.decoder);
  if (!decoder) {
    st.error = "no decoder for model " + std::string(model.id);
    return st;
  }
  FramePoolSink sink(frames);
  drivers::AssemblerOptions ao;
  ao.sensor_to_vehicle = options.sensor_to_vehicle;
  ao.groups_per_packet = model.groups_per_packet;
  drivers::ScanAssembler assembler(geometry, ao, sink);
  drivers::Packet pk;
  int64_t last_ns = 0;
  auto handle = [&](pipeline::Frame& f) {
    ++st.scans;
    if (f.scan.complete) ++st.complete_scans;
    on_frame(f);
  };
  for (;;) {
    const drivers::ReadStatus rs = opened.reader->next(pk);
    if (rs == drivers::ReadStatus::kEnd) break;
    if (rs == drivers::ReadStatus::kError) {
      st.error = opened.reader->error().message;
      break;
    }
    last_ns = pk.time_ns;
    drivers::PacketError e = drivers::PacketError::kNone;
    if (pk.dst_port == model.data_port) {
      e = decoder->decode(pk.payload, pk.time_ns, assembler);
      ++st.data_packets;
    } else {
      e = decoder->decode_aux(pk.payload, pk.time_ns);
      ++st.aux_packets;
    }
    if (e != drivers::PacketError::kNone) ++st.rejected_packets;
    sink.drain(handle);
  }
  assembler.flush(last_ns);
  sink.drain(handle);
  st.decoder = decoder->counters();
  st.assembler = assembler.counters();
  return st;
}

}  // namespace drivable::sim

// Test fixtures for the runtime: a VLP-16 capture of a simple scene written with the Velodyne encoder and the pcap
// writer, the matching SensorSetup, and small stages of the tests' own (the runtime must not depend on perception).
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "drivers/common/pcap_writer.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/velodyne/velodyne.h"
#include "pipeline/runtime/runtime.h"

namespace drivable::test {

inline const drivers::SensorModel& vlp16() {
  for (const auto* m : drivers::velodyne_models()) {
    if (m->id == "vlp16") return *m;
  }
  throw std::runtime_error("vlp16 model missing");
}

inline constexpr int64_t kCaptureStartNs = 1'700'000'000'000'000'000;

// A VLP-16 at 1.8 m over flat ground at 600 rpm, with a box 8 m away between 30 and 60 degrees and a wall 25 m away
// behind. Returns the number of data packets written.
inline std::size_t write_vlp16_capture(const std::filesystem::path& path, int rotations) {
  const auto& model = vlp16();
  auto encoder = drivers::make_velodyne_encoder(model, model.nominal, false);
  drivers::PcapWriter writer(path.string());
  const double rpm = 600.0;
  const double step_deg = 360.0 * rpm / 60.0 * model.group_period_us * 1e-6;
  const auto groups = static_cast<int>(std::lround(360.0 / step_deg) * rotations);
  std::vector<float> range(static_cast<std::size_t>(model.lasers));
  std::vector<uint8_t> intensity(static_cast<std::size_t>(model.lasers), 40);
  std::vector<drivers::EncodedPacket> packets;
  std::size_t written = 0;
  const auto flush = [&] {
    for (const auto& p : packets) {
      drivers::Packet out;
      out.payload = p.payload;
      out.time_ns = p.time_ns;
      out.src_ip = drivers::ipv4(192, 168, 1, 201);
      out.dst_ip = drivers::ipv4(192, 168, 1, 100);
      out.src_port = 2368;
      out.dst_port = p.port != 0 ? p.port : model.data_port;
      if (!writer.write_udp(out)) throw std::runtime_error("pcap write failed");
      ++written;
    }
    packets.clear();
  };
  for (int g = 0; g < groups; ++g) {
    const double az = std::fmod(g * step_deg, 360.0);
    for (int l = 0; l < model.lasers; ++l) {
      const double elev = model.nominal.laser[static_cast<std::size_t>(l)].elevation_deg * std::numbers::pi / 180.0;
      double r = elev < -0.01 ? 1.8 / std::sin(-elev) : 0.0;
      if (az > 30.0 && az < 60.0) r = r == 0.0 ? 8.0 : std::min(r, 8.0);
      if (az > 150.0 && az < 210.0) r = r == 0.0 ? 25.0 : std::min(r, 25.0);
      range[static_cast<std::size_t>(l)] = static_cast<float>(std::min(r, 90.0));
    }
    drivers::GroupReturns gr;
    gr.azimuth_deg = static_cast<float>(az);
    gr.time_ns = kCaptureStartNs + static_cast<int64_t>(std::llround(g * model.group_period_us * 1000.0));
    gr.range_m = range;
    gr.intensity = intensity;
    encoder->add_group(gr, packets);
    flush();
  }
  encoder->finish(packets);
  flush();
  if (!writer.close()) throw std::runtime_error("pcap close failed");
  return written;
}

inline pipeline::runtime::SensorSetup vlp16_setup() {
  const auto& model = vlp16();
  pipeline::runtime::SensorSetup s;
  s.id = "front";
  s.decoder = drivers::make_velodyne_decoder(model, model.nominal, drivers::DecoderOptions{});
  s.geometry = drivers::make_geometry(model.nominal, model.columns_at(600.0), 1);
  s.assembler.groups_per_packet = model.groups_per_packet;
  s.data_port = model.data_port;
  s.aux_port = 0;
  return s;
}

// Writes a grid from the points: every cell with a return is drivable below 1 m under the sensor, obstacle above.
class ProjectStage final : public pipeline::Stage {
 public:
  [[nodiscard]] std::string_view name() const noexcept override { return "project"; }
  void process(pipeline::Frame& f) noexcept override {
    auto& g = f.grid;
    std::fill(g.cls.begin(), g.cls.end(), static_cast<uint8_t>(pipeline::CellClass::kUnknown));
    const auto& im = f.scan.image;
    const int n = im.pixels_per_layer();
    for (int i = 0; i < n; ++i) {
      if (!im.has_return(i)) continue;
      const auto k = static_cast<std::size_t>(i);
      const int r = g.vehicle_row + static_cast<int>(std::floor(im.x[k] / g.cell_m));
      const int c = g.vehicle_col + static_cast<int>(std::floor(im.y[k] / g.cell_m));
      if (r < 0 || r >= g.rows || c < 0 || c >= g.cols) continue;
      g.cls[static_cast<std::size_t>(r) * static_cast<std::size_t>(g.cols) + static_cast<std::size_t>(c)] =
          static_cast<uint8_t>(im.z[k] > threshold_ ? pipeline::CellClass::kObstacle : pipeline::CellClass::kDrivable);
    }
  }
  void reconfigure(const config::PerceptionConfig& p) noexcept override {
    threshold_ = static_cast<float>(-1.8 + p.obstacle_spread_m);
    ++reconfigured;
  }
  std::atomic<int> reconfigured{0};

 private:
  float threshold_ = -1.0f;  // metres, sensor frame (the sensor is 1.8 m above the ground)
};

// Takes `delay` per scan, so that the pipeline falls behind a paced replay.
class SlowStage final : public pipeline::Stage {
 public:
  explicit SlowStage(std::chrono::milliseconds delay) : delay_(delay) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "slow"; }
  void process(pipeline::Frame&) noexcept override { std::this_thread::sleep_for(delay_); }

 private:
  std::chrono::milliseconds delay_;
};

inline std::vector<uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::filesystem::path temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("drivable-runtime-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

}  // namespace drivable::test

// Renders a scene into a simulator output folder: capture.pcap (the model's real packet encoding, data and aux
// packets), poses.csv, meta.yaml and truth/ (per-scan point labels and truth grids). Layout: docs/simulator.md.
// Setup-style code for the drivable-sim tool and the tests: throws on I/O errors.
#pragma once

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/config.h"
#include "drivers/common/encoder.h"
#include "drivers/common/packet.h"
#include "drivers/common/pcap_writer.h"
#include "drivers/common/sensor_model.h"
#include "tools/simcore/sensor_sim.h"
#include "tools/simcore/truth.h"

namespace drivable::sim {

struct CaptureOptions {
  int frames = 5;
  std::string out_dir;
  std::string scene_file;  // recorded in meta.yaml
  SweepOptions sweep;
  config::GridConfig grid;
  bool truth_grid = true;
};

struct CaptureSummary {
  int frames = 0;
  uint64_t data_packets = 0;
  uint64_t aux_packets = 0;
  uint64_t points = 0;
  double render_seconds = 0.0;  // ray casting and encoding
  double grid_seconds = 0.0;    // truth grids
};

// Addresses of the simulated sensor and host (the vendors' factory defaults).
inline constexpr uint32_t kSimSensorIp = drivers::ipv4(192, 168, 1, 201);
inline constexpr uint32_t kSimHostIp = drivers::ipv4(192, 168, 1, 100);

inline void write_meta(const std::string& path, const drivers::SensorModel& model, const CaptureOptions& o,
                       const Scene& scene) {
  std::ofstream m(path);
  const double k = 180.0 / std::numbers::pi;
  const Pose6& mt = o.sweep.mount;
  m << "# drivable-sim output (docs/simulator.md)\n"
    << "format: 1\n"
    << "scene: \"" << scene.name << "\"\n"
    << "scene_file: \"" << o.scene_file << "\"\n"
    << "sensor: " << model.id << "\n"
    << "frames: " << o.frames << "\n"
    << "rpm: " << o.sweep.rpm << "\n"
    << "start_time_ns: " << o.sweep.start_time_ns << "\n"
    << "seed: " << o.sweep.seed << "\n"
    << "mount: [" << mt.x << ", " << mt.y << ", " << mt.z << ", " << mt.roll * k << ", " << mt.pitch * k << ", "
    << mt.yaw * k << "]  # x, y, z metres; roll, pitch, yaw degrees (vehicle frame)\n"
    << "grid: {rows: " << o.grid.rows << ", cols: " << o.grid.cols << ", cell_m: " << o.grid.cell_m
    << ", vehicle_row: " << o.grid.vehicle_row << ", vehicle_col: " << o.grid.vehicle_col << "}\n"
    << "data_port: " << model.data_port << "\n"
    << "aux_port: " << model.aux_port << "\n";
  if (!m) throw std::runtime_error(path + ": write failed");
}

inline CaptureSummary write_capture(const World& world, const drivers::SensorModel& model,
                                    const drivers::Calibration& calibration, drivers::PacketEncoder& encoder,
                                    const CaptureOptions& o) {
  namespace fs = std::filesystem;
  fs::create_directories(fs::path(o.out_dir) / "truth");
  drivers::PcapWriter pcap((fs::path(o.out_dir) / "capture.pcap").string());
  std::ofstream poses((fs::path(o.out_dir) / "poses.csv").string());
  poses << "time_ns,x,y,z,roll,pitch,yaw\n";
  write_meta((fs::path(o.out_dir) / "meta.yaml").string(), model, o, world.scene());

  SensorSweep sweep(world, model, calibration, o.sweep);
  const auto packet_span_ns = static_cast<int64_t>(model.groups_per_packet * model.group_period_us * 1e3);
  CaptureSummary sum;
  int64_t last_written_ns = 0;
  std::vector<drivers::EncodedPacket> out;
  auto flush = [&] {
    for (const auto& p : out) {
      drivers::Packet pk;
      pk.payload = p.payload;
      const bool aux = p.port != model.data_port;
      // A data packet leaves the sensor once its last group has fired; aux packets at their own stamp.
      pk.time_ns = std::max(last_written_ns, aux ? p.time_ns : p.time_ns + packet_span_ns);
      pk.src_ip = kSimSensorIp;
      pk.dst_ip = kSimHostIp;
      pk.src_port = p.port;
      pk.dst_port = p.port;
      if (!pcap.write_udp(pk)) throw std::runtime_error(pcap.path() + ": write failed");
      last_written_ns = pk.time_ns;
      (aux ? sum.aux_packets : sum.data_packets) += 1;
    }
    out.clear();
  };

  GroupSample g;
  // Two packets of lead-in before azimuth 0 and of lead-out after the last rotation, so the assembler sees every
  // simulated rotation begin and end at its cut; lead groups carry no truth.
  const int64_t lead = 2 * std::max(1, model.groups_per_packet);
  auto encode = [&](const GroupSample& s) {
    drivers::GroupReturns gr;
    gr.azimuth_deg = s.azimuth_deg;
    gr.time_ns = s.time_ns;
    gr.range_m = std::span<const float>(s.range_m.data(), static_cast<std::size_t>(sweep.lasers()));
    gr.intensity = std::span<const uint8_t>(s.intensity.data(), static_cast<std::size_t>(sweep.lasers()));
    encoder.add_group(gr, out);
    flush();
  };
  encoder.aux_packets(sweep.group_time_ns(-lead), out);
  flush();
  for (int64_t n = -lead; n < 0; ++n) {
    sweep.simulate(n, g);
    encode(g);
  }
  std::vector<TruthPoint> truth;
  std::vector<Observation> observed;
  for (int f = 0; f < o.frames; ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    const int64_t first = sweep.first_group(f), end = sweep.first_group(f + 1);
    const int64_t scan_time = sweep.group_time_ns(first);
    if (f > 0) {
      encoder.aux_packets(std::max(scan_time, last_written_ns), out);
      flush();
    }
    truth.clear();
    observed.clear();
    for (int64_t n = first; n < end; ++n) {
      sweep.simulate(n, g);
      if (o.truth_grid) add_observations(g, sweep.lasers(), static_cast<uint32_t>(n - first), observed);
      for (int l = 0; l < sweep.lasers(); ++l) {
        const auto li = static_cast<std::size_t>(l);
        if (g.range_m[li] <= 0.0f) continue;
        truth.push_back({static_cast<uint32_t>(n - first), static_cast<uint16_t>(l), g.label[li], 0,
                         g.laser_azimuth_deg[li], g.range_m[li]});
      }
      encode(g);
    }
    if (f + 1 == o.frames) {
      for (int64_t n = end; n < end + lead; ++n) {
        sweep.simulate(n, g);
        encode(g);
      }
      encoder.finish(out);
      flush();
    }
    sum.points += truth.size();
    write_points(scan_file(o.out_dir, "points", f), truth, sweep.lasers());
    const Pose6 pose = vehicle_pose(world, sweep.time_s(scan_time));
    poses << pose_csv_line({scan_time, pose});
    const auto t1 = std::chrono::steady_clock::now();
    if (o.truth_grid) write_grid(scan_file(o.out_dir, "grid", f), make_truth_grid(world, pose, observed, o.grid, f));
    const auto t2 = std::chrono::steady_clock::now();
    sum.render_seconds += std::chrono::duration<double>(t1 - t0).count();
    sum.grid_seconds += std::chrono::duration<double>(t2 - t1).count();
    ++sum.frames;
  }
  if (!pcap.close()) throw std::runtime_error(pcap.path() + ": write failed");
  if (!poses) throw std::runtime_error(o.out_dir + "/poses.csv: write failed");
  return sum;
}

}  // namespace drivable::sim

// drivable-dump: the points of each rotation of a capture as CSV, or a per-rotation summary (see tools/dump/dump.h
// and docs/packet-sources.md).
#include <CLI/CLI.hpp>

#include <cstdio>

#include "tools/dump/dump.h"

int main(int argc, char** argv) {
  using drivable::tools::dump::DumpOptions;
  DumpOptions o;
  float cut = -1.0f;
  CLI::App app{"Decode a LiDAR capture and write the points of each rotation as CSV", "drivable-dump"};
  app.add_option("--pcap", o.pcap, "Capture file (pcap or pcapng)")->required();
  app.add_option("--sensor", o.sensor, "Sensor model identifier, e.g. vlp16, hdl32e, rs-helios")->required();
  app.add_option("--calibration", o.calibration, "Calibration file (Velodyne YAML/db.xml, RoboSense angle.csv)");
  app.add_option("--port", o.port, "Data port (default: the model's); the model's aux port is read as well")
      ->check(CLI::Range(1, 65535));
  app.add_option("--rotations", o.rotations, "Rotations to write (default: all)")->check(CLI::NonNegativeNumber);
  app.add_option("--csv", o.csv, "CSV output file, '-' for stdout (default: stdout unless --summary)");
  app.add_flag("--summary", o.summary, "Print per rotation: points, coverage, gaps, first/last azimuth");
  app.add_flag("--include-partial", o.include_partial, "Also write rotations that did not end at the cut");
  app.add_flag("--dual-layers", o.dual_layers, "Keep both returns of a dual-return stream");
  app.add_option("--rpm", o.rpm, "Spin rate that sizes the range image columns")->check(CLI::Range(300.0, 1200.0));
  app.add_option("--cut-deg", cut, "Rotation boundary azimuth in degrees (default: the 360/0 wrap)")
      ->check(CLI::Range(0.0f, 359.999f));
  CLI11_PARSE(app, argc, argv);
  if (cut >= 0.0f) o.cut_deg = cut;
  return drivable::tools::dump::run(o, stderr);
}

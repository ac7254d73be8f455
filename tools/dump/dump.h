// drivable-dump: decodes a capture with the driver registry and the scan assembler, and writes the points of each
// rotation as CSV (kCsvHeader) and/or a per-rotation summary. The CLI (main.cc) only parses options into
// DumpOptions; everything else is here so the logic reads in one place.
#pragma once

#include <cstdio>
#include <optional>
#include <string>

namespace drivable::tools::dump {

// The exact CSV header the issue specifies. ring = image row (0 = lowest elevation); x y z metres in the sensor
// frame (x forward, y left, z up); time_ns = absolute point time, ns since the epoch.
inline constexpr const char* kCsvHeader =
    "rotation,ring,column,azimuth_deg,elevation_deg,range_m,x,y,z,intensity,return,time_ns";

struct DumpOptions {
  std::string pcap;            // capture file (pcap or pcapng)
  std::string sensor;          // model identifier, e.g. "hdl32e"
  std::string calibration;     // empty = the model's built-in table (or its DIFOP)
  int port = 0;                // data port; 0 = the model's default
  int rotations = 0;           // rotations to write; 0 = all
  std::string csv;             // output file; "-" = stdout; empty = stdout unless summary is on
  bool summary = false;        // per-rotation summary lines on stdout (stderr when the CSV goes to stdout)
  bool include_partial = false;  // also write rotations that did not end at the cut (first, last, after a stall)
  bool dual_layers = false;    // keep both returns of dual-return streams (rows carry return = 0 / 1)
  double rpm = 600.0;          // spin rate that sizes the image columns (the assembler measures the real one)
  std::optional<float> cut_deg;  // rotation boundary; absent = azimuth wrap
};

// Exit status of run().
inline constexpr int kExitOk = 0;
inline constexpr int kExitSetup = 1;    // unknown model, unreadable capture, bad calibration, cannot write output
inline constexpr int kExitCapture = 2;  // the capture is truncated or corrupt (rotations before it were written)

// Runs the dump; messages (errors, final counters with --summary) go to `err`.
int run(const DumpOptions& options, std::FILE* err);

}  // namespace drivable::tools::dump

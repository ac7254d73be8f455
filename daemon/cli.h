// drivabled's command line (CLI11). Parsing only; what the options mean is applied in daemon/daemon.cc.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace drivable::daemon {

// sysexits.h values the daemon uses, so systemd units and scripts can tell failures apart.
inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 64;    // EX_USAGE: bad command line
inline constexpr int kExitNoInput = 66;  // EX_NOINPUT: replay file missing or unreadable
inline constexpr int kExitSoftware = 70; // EX_SOFTWARE: internal error
inline constexpr int kExitConfig = 78;   // EX_CONFIG: bad configuration, nothing started

struct CliOptions {
  std::string config_path;        // --config; empty = /etc/drivable/drivabled.yaml unless --sensor is given
  std::string check_config_path;  // --check-config
  std::string replay_path;        // --replay
  std::string speed = "max";      // --speed max | realtime | FACTOR (> 0)
  std::string sensor_model;       // --sensor: replay one sensor with every other setting at its default
  std::string calibration;        // --calibration
  std::string mount;              // --mount X,Y,Z,ROLL,PITCH,YAW (metres, degrees) for --sensor
  std::string output_pcap;        // --output-pcap: the datagrams that would go on the wire, as a pcap
  std::string report_json;        // --report FILE.json (the SVG plot goes next to it as FILE.svg)
  std::string cores;              // --cores ingest=0,perception=1,output=1: overrides runtime.threads cores
  std::string log_level;          // --log-level: overrides logging.level
  int lanes = 2;                  // --lanes 1 | 2: threads of the perception chain (docs/runtime.md, "Lanes")
};

struct CliResult {
  std::optional<CliOptions> options;  // set when the daemon should run
  int exit_code = kExitOk;            // used when options is empty (--help, --version, bad usage)
};

CliResult parse_cli(int argc, const char* const* argv);

}  // namespace drivable::daemon

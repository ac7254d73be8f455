#include "daemon/daemon.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "config/loader.h"
#include "daemon/daemon_config.h"
#include "daemon/logging.h"
#include "daemon/notify.h"
#include "daemon/signals.h"
#include "drivers/common/scan_assembler.h"
#include "pipeline/runtime/runtime.h"
#include "pipeline/runtime/sensor_setup.h"
#include "pipeline/stages/perception.h"

namespace drivable::daemon {
namespace {

using Clock = std::chrono::steady_clock;
namespace rt = pipeline::runtime;

void print_errors(const std::vector<config::ConfigError>& errors) {
  for (const auto& e : errors) std::fprintf(stderr, "%s\n", e.to_string().c_str());
  std::fprintf(stderr, "drivabled: %zu configuration error%s; nothing started\n", errors.size(),
               errors.size() == 1 ? "" : "s");
}

int check_config(const std::string& path) {
  auto loaded = config::load_config_file(path);
  if (!loaded.ok()) {
    print_errors(loaded.errors);
    return kExitConfig;
  }
  std::fputs(config::to_yaml(loaded.config).c_str(), stdout);
  return kExitOk;
}

// "max" -> 0, "realtime" -> 1, "2.5" -> 2.5; negative when malformed.
double parse_speed(const std::string& s) {
  if (s == "max") return 0.0;
  if (s == "realtime") return 1.0;
  try {
    std::size_t used = 0;
    const double f = std::stod(s, &used);
    return used == s.size() && f > 0.0 ? f : -1.0;
  } catch (const std::exception&) {
    return -1.0;
  }
}

// The mount part of the status line: the estimate when no mounting pose is configured, a warning when the configured
// pose disagrees with the ground.
std::string mount_status(const pipeline::MountEstimate& m, bool configured) {
  if (!m.valid) return configured ? "" : ", mount not estimated yet";
  const std::string ground = fmt::format("height {:.2f} m, roll {:.1f} deg, pitch {:.1f} deg", m.height_m,
                                         m.roll_deg, m.pitch_deg);
  if (!configured) return ", mount estimated from the ground: " + ground;
  if (m.disagrees) return ", CONFIGURED MOUNT DISAGREES WITH THE GROUND, which shows " + ground;
  return "";
}

// One line for systemd's STATUS= and the periodic log: sensors seen, scans/s, drops.
std::string status_line(const rt::RuntimeStatus& s, bool mount_configured) {
  std::size_t seen = 0;
  uint64_t rejected = 0;
  for (const auto& sensor : s.sensors) {
    seen += sensor.seen() ? 1 : 0;
    rejected += sensor.rejected_packets;
  }
  return fmt::format("sensors {}/{} seen, {:.1f} scans/s, {} processed, dropped {} behind + {} no-frame, "
                     "{} incomplete, {} bad packets, {} frames out{}",
                     seen, s.sensors.size(), s.scans_per_s, s.scans_processed, s.scans_dropped_behind,
                     s.scans_dropped_no_frame, s.scans_incomplete, rejected, s.frames_sent,
                     s.pose_source == rt::PoseSource::kNone ? ", no pose source (vehicle assumed still)" : "") +
         mount_status(s.mount, mount_configured);
}

// Logs once each time the configured mounting pose starts or stops disagreeing with the ground (a knocked sensor).
void warn_on_mount_change(const pipeline::MountEstimate& m, bool configured, bool& was_disagreeing) {
  if (!configured || m.disagrees == was_disagreeing) return;
  was_disagreeing = m.disagrees;
  if (m.disagrees) {
    spdlog::warn("the configured mounting pose disagrees with the ground for {} scans: the ground shows height {:.2f} m, "
                 "roll {:.1f} deg, pitch {:.1f} deg; check the sensor and sensors[].mount",
                 m.disagreeing_scans, m.height_m, m.roll_deg, m.pitch_deg);
  } else {
    spdlog::info("the configured mounting pose agrees with the ground again");
  }
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  if (!out) spdlog::error("cannot write {}", path);
}

void write_reports(const rt::Runtime& runtime, const std::string& json_path, bool to_stdout) {
  const auto report = runtime.report();
  if (to_stdout) std::fputs(rt::format_report_text(report).c_str(), stdout);
  if (json_path.empty()) return;
  write_text(json_path, rt::format_report_json(report));
  const auto svg = std::filesystem::path(json_path).replace_extension(".svg").string();
  write_text(svg, rt::format_report_svg(report));
  spdlog::info("latency report written to {} and {}", json_path, svg);
}

// SIGHUP: re-read the file; thresholds change live between scans, anything else is refused and logged.
void reload(const std::string& path, config::Config& running, rt::Runtime& runtime, ServiceNotifier& notifier) {
  notifier.reloading();
  auto loaded = config::load_config_file(path);
  if (!loaded.ok()) {
    for (const auto& e : loaded.errors) spdlog::error("reload: {}", e.to_string());
    spdlog::error("reload of {} refused: the configuration has errors; running configuration kept", path);
    notifier.reloaded();
    return;
  }
  const auto restart = config::restart_required_changes(running, loaded.config);
  if (!restart.empty()) {
    for (const auto& key : restart) spdlog::warn("reload: {} changed and needs a restart; not applied", key);
    spdlog::warn("reload of {} refused: restart drivabled to apply it", path);
    notifier.reloaded();
    return;
  }
  for (const auto& key : config::changed_live_keys(running, loaded.config)) spdlog::info("reload: {} applied", key);
  while (!runtime.reconfigure(loaded.config.perception)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  running.perception = loaded.config.perception;
  running.logging.level = loaded.config.logging.level;
  setup_logging(running.logging);
  notifier.reloaded();
}

int supervise(const CliOptions& options, config::Config& config) {
  const bool replaying = !options.replay_path.empty();
  const double speed = parse_speed(options.speed);
  if (speed < 0.0) {
    std::fprintf(stderr, "drivabled: --speed must be max, realtime or a positive factor, not '%s'\n", options.speed.c_str());
    return kExitUsage;
  }
  if (replaying && !std::filesystem::is_regular_file(options.replay_path)) {
    std::fprintf(stderr, "drivabled: replay file %s does not exist\n", options.replay_path.c_str());
    return kExitNoInput;
  }

  block_process_signals();  // before any thread starts, so only the supervisor sees them
  SignalWaiter signals;
  ServiceNotifier notifier;
  setup_logging(config.logging);

  std::unique_ptr<rt::Runtime> runtime;
  try {
    auto sensors = rt::make_sensor_setups(config);
    const drivers::ImageGeometry geometry = sensors.front().geometry;
    rt::RuntimeOptions ro;
    ro.output_pcap = options.output_pcap;
    ro.lock_memory = config.runtime.lock_memory;
    ro.lanes = options.lanes;
    ro.on_warning = [](const std::string& w) { spdlog::warn("{}", w); };
    runtime = std::make_unique<rt::Runtime>(
        config, std::move(sensors),
        [geometry](const config::Config& c) { return pipeline::make_perception_stages(c, geometry); }, ro);
    runtime->start();
    if (replaying) {
      rt::ReplayRequest request;
      request.pcap_path = options.replay_path;
      request.speed = speed;
      runtime->replay(request);
    } else {
      runtime->live();
    }
  } catch (const std::exception& e) {
    spdlog::error("start-up failed: {}", e.what());
    std::fprintf(stderr, "drivabled: start-up failed: %s\n", e.what());
    shutdown_logging();
    return kExitSoftware;
  }

  const bool mount_configured = config.sensors.front().mount.has_value();
  bool mount_disagreeing = false;
  notifier.ready(status_line(runtime->status(), mount_configured));
  spdlog::info("drivabled {} running: {} sensor{}, output to {}:{}{}", DRIVABLE_VERSION, config.sensors.size(),
               config.sensors.size() == 1 ? "" : "s", config.output.destination, config.output.port,
               replaying ? " (replay of " + options.replay_path + ")" : "");

  // The watchdog is fed only when every pipeline thread has moved since the last feed.
  const auto watchdog = notifier.watchdog_interval();
  const auto status_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config.logging.status_interval_s));
  auto tick = std::chrono::milliseconds(100);
  if (watchdog) tick = std::min(tick, std::chrono::duration_cast<std::chrono::milliseconds>(*watchdog / 4));
  tick = std::max(tick, std::chrono::milliseconds(5));
  uint64_t last_progress = runtime->progress();
  auto next_status = Clock::now() + status_period;
  bool stop_requested = false;
  while (!runtime->finished()) {
    const SignalEvent event = signals.wait(tick);
    if (event == SignalEvent::kStop && !stop_requested) {
      spdlog::info("stop requested: flushing frames in flight");
      notifier.stopping();
      runtime->request_stop();
      stop_requested = true;
    } else if (event == SignalEvent::kReload) {
      if (options.config_path.empty()) {
        spdlog::warn("SIGHUP ignored: no configuration file to reload (started with --sensor)");
      } else {
        reload(options.config_path, config, *runtime, notifier);
      }
    } else if (event == SignalEvent::kReport) {
      write_reports(*runtime, options.report_json, true);
    }
    const uint64_t progress = runtime->progress();
    if (watchdog && progress != last_progress) notifier.watchdog();
    last_progress = progress;
    warn_on_mount_change(runtime->status().mount, mount_configured, mount_disagreeing);
    if (Clock::now() >= next_status) {
      const auto line = status_line(runtime->status(), mount_configured);
      notifier.status(line);
      spdlog::info("{}", line);
      next_status += status_period;
    }
  }
  if (!stop_requested) notifier.stopping();
  runtime->wait();
  const auto final_status = runtime->status();
  if (!final_status.source_error.empty()) spdlog::error("input: {}", final_status.source_error);
  warn_on_mount_change(final_status.mount, mount_configured, mount_disagreeing);
  spdlog::info("{}", status_line(final_status, mount_configured));
  write_reports(*runtime, options.report_json, true);
  if (!options.output_pcap.empty()) std::printf("grid stream written to %s\n", options.output_pcap.c_str());
  if (!options.report_json.empty()) std::printf("latency report written to %s\n", options.report_json.c_str());
  std::printf("output sent to udp://%s:%u\n", config.output.destination.c_str(), config.output.port);
  shutdown_logging();
  return final_status.source_error.empty() ? kExitOk : kExitNoInput;
}

}  // namespace

int run_daemon(const CliOptions& options) {
  if (!options.check_config_path.empty()) return check_config(options.check_config_path);
  auto resolved = resolve_config(options);
  if (!resolved.ok()) {
    print_errors(resolved.errors);
    return kExitConfig;
  }
  return supervise(options, resolved.config);
}

}  // namespace drivable::daemon

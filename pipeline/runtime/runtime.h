// The staged real-time pipeline the daemon drives (docs/runtime.md):
//
//   ingest thread: packet source (pcap replay or UDP sockets) -> decoder -> ScanAssembler -> ready ring
//   perception thread: ready ring -> the stage list (data, from a factory) -> perceived ring; with a second lane
//     (perception-lane thread, stage_lanes.h) road and reachable of one scan run side by side
//   output thread: perceived ring -> GridEncoder -> GridSender (UDP + optional pcap) -> back to the frame pool
//
// Frames come from fixed pools (one per sensor, config.runtime.frames each) and travel as handles through
// boost::lockfree::spsc_queue rings; no queue grows. Live (and paced replay) never block the ingest side: when
// the pipeline falls behind, the perception thread processes only the newest waiting scan of each sensor and
// drops the older ones whole, counted. Replay at --speed max waits for a free frame instead, so every scan is
// processed and the output is byte-identical run to run.
//
// Construction and start/stop are setup code (may throw, allocate, log through the warning callback); after
// start-up the threads (and the perception lane) do not allocate, lock or make syscalls other than socket/pcap I/O,
// futex waits when idle, and the two clock reads per stage and scan of the CPU-time report (cpu_clock.h).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "config/config.h"
#include "drivers/common/decoder.h"
#include "drivers/common/pcap_reader.h"
#include "drivers/common/scan_assembler.h"
#include "pipeline/output/grid_encoder.h"
#include "pipeline/output/grid_sender.h"
#include "pipeline/runtime/chain_timing.h"
#include "pipeline/runtime/doorbell.h"
#include "pipeline/runtime/drop_policy.h"
#include "pipeline/runtime/frame_pool.h"
#include "pipeline/runtime/latency_histogram.h"
#include "pipeline/runtime/latency_report.h"
#include "pipeline/runtime/pose_provider.h"
#include "pipeline/runtime/stage_lanes.h"
#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/stage.h"

namespace drivable::pipeline::runtime {

// One sensor as the runtime needs it; built by the caller (the daemon uses drivers/registry: find_model,
// load_calibration, make_decoder, make_geometry; see make_sensor_setups() in sensor_setup.h).
struct SensorSetup {
  std::string id;                          // name in status and reports
  std::unique_ptr<drivers::Decoder> decoder;
  drivers::ImageGeometry geometry;         // range-image layout of this sensor's frames
  drivers::AssemblerOptions assembler;     // sensor_id is set by the runtime (configuration order)
  uint16_t data_port = 0;                  // UDP destination port of data packets (capture filter / socket)
  uint16_t aux_port = 0;                   // position / DIFOP packets; 0 = none
  config::SensorConfig config;             // bind address, multicast group, allowed sources, receive buffer
};

using StageFactory = std::function<StageList(const config::Config&)>;

struct RuntimeOptions {
  std::string output_pcap;      // --output-pcap: every output datagram also goes into this capture
  bool send_network = true;     // false: no UDP socket (tests, offline conversion)
  bool lock_memory = true;      // mlockall at start(); combined with config.runtime.lock_memory
  bool place_threads = true;    // apply config.runtime.threads (affinity, SCHED_FIFO)
  // 2: a perception-lane thread runs the reachable stage beside road (stage_lanes.h), unless the machine has a
  // single CPU; 1: the stages one by one.
  int lanes = 2;
  // Setup-time problems that do not stop the daemon (no SCHED_FIFO, mlockall refused): one call per problem.
  std::function<void(const std::string&)> on_warning;
};

struct ReplayRequest {
  std::string pcap_path;
  double speed = 0.0;       // 0 = as fast as possible (no drops); 1 = recorded pace; 2 = twice as fast
  std::string poses_csv;    // empty = poses.csv beside the capture if present, else no pose
};

struct SensorStatus {
  std::string id;
  uint64_t packets = 0;           // data packets decoded
  uint64_t aux_packets = 0;
  uint64_t rejected_packets = 0;  // decoder said no (any PacketError)
  uint64_t scans = 0;             // rotations published by the assembler
  uint64_t incomplete = 0;        // of which flushed before the cut
  uint64_t dropped_no_frame = 0;  // rotations dropped because every frame was in use
  [[nodiscard]] bool seen() const noexcept { return packets > 0; }
};

struct RuntimeStatus {
  std::vector<SensorStatus> sensors;
  uint64_t scans_in = 0;             // published by the assemblers
  uint64_t scans_processed = 0;      // went through every stage and out
  uint64_t scans_dropped_behind = 0; // dropped by the drop-oldest policy
  uint64_t scans_dropped_no_frame = 0;
  uint64_t scans_incomplete = 0;
  uint64_t frames_sent = 0;
  uint64_t datagrams = 0;
  uint64_t bytes = 0;
  uint64_t send_would_block = 0;
  uint64_t send_errors = 0;
  uint64_t encode_errors = 0;
  uint64_t unknown_port_packets = 0;  // capture packets to no configured port
  double scans_per_s = 0.0;           // processed scans over the time since start()
  PoseSource pose_source = PoseSource::kNone;
  uint64_t invalid_poses = 0;         // frames sent without a valid pose
  bool realtime = false;              // every requested SCHED_FIFO priority was granted
  std::string placement_problem;      // empty = affinity and priorities applied as configured
  bool running = false;
  bool finished = false;              // the source ended (replay) or stop completed, every frame flushed
  std::string source_error;           // pcap read error, socket error; empty = none
  uint64_t progress = 0;
  // The mount stage's view of the ground in the last scan sent (estimated height / roll / pitch when no mounting
  // pose is configured; what the ground shows, and whether it disagrees, when one is). Fields are read one by one
  // while scans go on, so they may mix two consecutive scans: a status display, not a measurement.
  pipeline::MountEstimate mount;
};

class Runtime {
 public:
  // Setup: builds the pools, stages (from `make_stages`), encoder and sender. Throws on any setup error.
  Runtime(const config::Config& config, std::vector<SensorSetup> sensors, const StageFactory& make_stages,
          RuntimeOptions options = {});
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  // Starts the perception and output threads (placed as configured). Call once, before replay() or live().
  void start();
  // Starts the ingest thread on a capture. Throws when the capture cannot be opened.
  void replay(const ReplayRequest& request);
  // Starts the ingest thread on the sensors' UDP ports (and the pose port if configured). Throws on socket errors.
  void live();
  // Async-signal-tolerant: sets a flag and wakes the threads. In-flight frames are flushed; threads end < 1 s.
  void request_stop() noexcept;
  // Blocks until the source ended (or a stop) and every frame is out; joins the threads. Idempotent.
  void wait();
  // True once wait() would not block.
  [[nodiscard]] bool finished() const noexcept { return output_done_.load(std::memory_order_acquire); }

  // Applied by the perception thread between two scans. Returns false if a previous change is still being read
  // (retry). Thread-safe against the pipeline; call from one control thread.
  bool reconfigure(const config::PerceptionConfig& perception);
  [[nodiscard]] uint64_t reconfigurations_applied() const noexcept { return reconfig_applied_.load(); }

  [[nodiscard]] RuntimeStatus status() const;
  [[nodiscard]] LatencyReport report() const;
  // Advances only while every pipeline thread is alive and getting through its loop (systemd watchdog).
  [[nodiscard]] uint64_t progress() const noexcept;

 private:
  struct Handoff {
    Frame* frame = nullptr;
    uint32_t sensor = 0;
    bool dropped = false;  // perceived ring only: a frame the drop policy discarded, to be recycled
  };
  using HandoffRing = boost::lockfree::spsc_queue<Handoff>;
  class Sink;
  struct Sensor;

  void perception_loop() noexcept;
  void output_loop() noexcept;
  void publish_mount(const pipeline::MountEstimate& m) noexcept;
  void replay_loop(double speed) noexcept;
  void live_loop() noexcept;
  // Routes a capture packet by destination port to its sensor's decoder.
  void ingest_captured(const drivers::Packet& packet) noexcept;
  void ingest(Sensor& sensor, bool aux, std::span<const uint8_t> payload, int64_t time_ns) noexcept;
  void apply_reconfiguration() noexcept;
  void finish_ingest(int64_t time_ns) noexcept;
  void place(std::thread& t, const std::string& name);
  void warn(const std::string& message);

  config::Config config_;
  RuntimeOptions options_;
  std::vector<std::unique_ptr<Sensor>> sensors_;
  StageList stages_;
  std::vector<std::string> stage_names_;
  std::unique_ptr<ChainTiming> chain_timing_;  // per-stage wall and CPU time, preemption, the chain as a whole
  std::vector<StageSample> stage_samples_;     // perception thread: the scan being processed, per stage
  std::unique_ptr<Lane> lane_;          // started by start() when options_.lanes >= 2 and there are 2+ CPUs
  std::unique_ptr<LaneRunner> runner_;  // built by start()
  LatencyHistogram queue_hist_;   // rotation complete -> perception took it
  LatencyHistogram output_hist_;  // last stage done -> last datagram handed to the kernel
  LatencyHistogram e2e_hist_;
  LatencyHistogram output_cpu_hist_;  // output thread's CPU time per scan (encode + send)
  std::atomic<uint64_t> output_preempted_{0};
  std::unique_ptr<HandoffRing> ready_;
  std::unique_ptr<HandoffRing> perceived_;
  Doorbell ready_bell_, perceived_bell_, free_bell_;
  std::unique_ptr<output::GridEncoder> encoder_;
  std::unique_ptr<output::GridSender> sender_;
  std::unique_ptr<PoseProvider> pose_;
  std::unique_ptr<drivers::PcapReader> reader_;  // replay source
  bool warned_placement_ = false;
  DropPolicy policy_ = DropPolicy::kDropOldest;
  std::vector<Handoff> batch_;    // perception's drain buffer, sized at construction
  std::vector<uint32_t> batch_sensor_;
  std::unique_ptr<bool[]> batch_keep_;

  std::thread ingest_, perception_, output_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  std::atomic<bool> ingest_done_{false};
  std::atomic<bool> perception_done_{false};
  std::atomic<bool> output_done_{false};
  std::atomic<uint64_t> ingest_beat_{0}, perception_beat_{0}, output_beat_{0};
  int64_t start_ns_ = 0;
  int64_t current_host_ns_ = 0;  // ingest thread: host monotonic receive time of the packet being decoded

  // Reconfiguration handoff: 0 idle, 1 written, 2 being applied, 3 being written.
  std::atomic<int> reconfig_state_{0};
  config::PerceptionConfig reconfig_value_;
  std::atomic<uint64_t> reconfig_applied_{0};

  // Counters written by one thread each, read by status().
  std::atomic<uint64_t> processed_{0}, dropped_behind_{0}, frames_sent_{0}, datagrams_{0}, bytes_{0};
  std::atomic<uint64_t> would_block_{0}, send_errors_{0}, encode_errors_{0}, unknown_port_{0}, invalid_poses_{0};
  std::atomic<bool> mount_valid_{false}, mount_disagrees_{false};
  std::atomic<double> mount_height_m_{0.0}, mount_roll_deg_{0.0}, mount_pitch_deg_{0.0}, mount_rms_m_{0.0};
  std::atomic<uint64_t> mount_disagreeing_scans_{0};
  uint64_t sequence_ = 0;  // output thread
  bool realtime_ = true;
  std::string placement_problem_;
  std::string source_error_;  // written by the ingest thread before ingest_done_ (release)
};

}  // namespace drivable::pipeline::runtime

#include "pipeline/runtime/runtime.h"

#include <poll.h>
#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "drivers/common/replay_clock.h"
#include "drivers/common/udp_source.h"
#include "pipeline/runtime/thread_placement.h"

namespace drivable::pipeline::runtime {

namespace {

constexpr auto kIdleWait = std::chrono::milliseconds(100);  // longest sleep of an idle thread: stop latency bound
constexpr int64_t kStallFlushNs = 300'000'000;              // live: a sensor silent this long ends its rotation
constexpr int kPollTimeoutMs = 100;

}  // namespace

struct Runtime::Sensor {
  SensorSetup setup;
  uint32_t index = 0;
  std::unique_ptr<FramePool> pool;
  std::unique_ptr<Sink> sink;
  std::unique_ptr<drivers::ScanAssembler> assembler;
  std::unique_ptr<drivers::UdpSource> data_source;
  std::unique_ptr<drivers::UdpSource> aux_source;
  std::atomic<uint64_t> packets{0}, aux_packets{0}, rejected{0}, scans{0}, incomplete{0}, no_frame{0};
  int64_t last_packet_host_ns = 0;  // ingest thread only
  uint64_t packets_in_rotation = 0;
};

// The assembler's side of the frame pool: hands out empty scans and publishes finished ones to perception.
class Runtime::Sink final : public drivers::ScanSink {
 public:
  Sink(Runtime& runtime, Sensor& sensor) : rt_(runtime), sensor_(sensor) {}

  drivers::Scan* acquire() noexcept override {
    Frame* f = sensor_.pool->acquire();
    // Replay at --speed max: wait for the pipeline instead of dropping, so every scan is processed.
    while (f == nullptr && rt_.policy_ == DropPolicy::kKeepAll && !rt_.stop_.load(std::memory_order_relaxed)) {
      const uint32_t seen = rt_.free_bell_.seen();
      f = sensor_.pool->acquire();
      if (f != nullptr) break;
      rt_.free_bell_.wait(seen, kIdleWait);
      rt_.ingest_beat_.fetch_add(1, std::memory_order_relaxed);
      f = sensor_.pool->acquire();
    }
    if (f == nullptr) {
      sensor_.no_frame.fetch_add(1, std::memory_order_relaxed);
      return nullptr;
    }
    return &f->scan;  // the assembler resets the scan's fields and clears its image
  }

  void publish(drivers::Scan& scan) noexcept override {
    Frame* f = sensor_.pool->frame_of(&scan);
    if (f == nullptr) return;  // not a scan this sink handed out: contract violation
    f->times = FrameTimes{};
    f->times.completed_ns = rt_.current_host_ns_;
    f->pose = rt_.pose_->pose_at(scan.end_time_ns);
    // Motion compensation needs the poses over the rotation; the grid is given at the end of it (f->pose).
    sample_motion([this](int64_t t) { return rt_.pose_->pose_at(t); }, scan.start_time_ns, scan.end_time_ns,
                  f->motion);
    sensor_.scans.fetch_add(1, std::memory_order_relaxed);
    if (!scan.complete) sensor_.incomplete.fetch_add(1, std::memory_order_relaxed);
    sensor_.packets_in_rotation = 0;
    // The ring holds every frame of every pool, so this push cannot fail.
    if (!rt_.ready_->push(Handoff{f, sensor_.index, false})) {
      sensor_.pool->release(f);
      return;
    }
    rt_.ready_bell_.ring();
  }

 private:
  Runtime& rt_;
  Sensor& sensor_;
};

Runtime::Runtime(const config::Config& config, std::vector<SensorSetup> sensors, const StageFactory& make_stages,
                 RuntimeOptions options)
    : config_(config), options_(std::move(options)) {
  if (sensors.empty()) throw std::invalid_argument("runtime: no sensor");
  if (sensors.size() > 32) throw std::invalid_argument("runtime: at most 32 sensors (sensor set is 32 bits)");
  const int frames = std::max(config.runtime.frames, 3);
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    auto s = std::make_unique<Sensor>();
    s->setup = std::move(sensors[i]);
    s->index = static_cast<uint32_t>(i);
    if (!s->setup.decoder) throw std::invalid_argument("runtime: sensor " + s->setup.id + " has no decoder");
    if (s->setup.data_port == 0) throw std::invalid_argument("runtime: sensor " + s->setup.id + " has no data port");
    s->setup.assembler.sensor_id = s->index;
    const auto& g = s->setup.geometry;
    if (g.rows <= 0 || g.cols <= 0 || g.layers <= 0) {
      throw std::invalid_argument("runtime: sensor " + s->setup.id + " has an empty image geometry");
    }
    s->pool = std::make_unique<FramePool>(config, ImageShape{g.rows, g.cols, g.layers}, frames, s->index);
    s->sink = std::make_unique<Sink>(*this, *s);
    s->assembler = std::make_unique<drivers::ScanAssembler>(g, s->setup.assembler, *s->sink);
    sensors_.push_back(std::move(s));
  }
  const std::size_t total = static_cast<std::size_t>(frames) * sensors_.size();
  ready_ = std::make_unique<HandoffRing>(total);
  perceived_ = std::make_unique<HandoffRing>(total);
  batch_.resize(total);
  batch_sensor_.resize(total);
  batch_keep_ = std::make_unique<bool[]>(total);

  if (make_stages) stages_ = make_stages(config_);
  for (const auto& st : stages_) {
    if (!st) throw std::invalid_argument("runtime: the stage factory returned an empty stage");
    stage_names_.emplace_back(st->name());
  }
  chain_timing_ = std::make_unique<ChainTiming>(stages_.size());
  stage_samples_.assign(stages_.size(), StageSample{});
  encoder_ = std::make_unique<output::GridEncoder>(config.grid, output::GridEncoderOptions::from(config.output));
  auto sender_options = output::GridSenderOptions::from(config.output, options_.output_pcap);
  sender_options.network = options_.send_network;
  sender_ = std::make_unique<output::GridSender>(sender_options);
  pose_ = std::make_unique<NoPoseProvider>();
}

Runtime::~Runtime() {
  request_stop();
  wait();
}

void Runtime::warn(const std::string& message) {
  if (options_.on_warning) options_.on_warning(message);
}

void Runtime::place(std::thread& t, const std::string& name) {
  if (!options_.place_threads) return;
  const auto r = apply_placement(t.native_handle(), placement_for(config_.runtime, name));
  realtime_ = realtime_ && r.realtime;
  if (r.problem.empty()) return;
  if (!placement_problem_.empty()) placement_problem_ += "; ";
  placement_problem_ += r.problem;
  if (!warned_placement_) {
    warned_placement_ = true;
    warn("thread placement: " + r.problem + " (running with normal scheduling; status lists every thread)");
  }
}

void Runtime::start() {
  if (started_.exchange(true)) throw std::logic_error("runtime: start() called twice");
  if (options_.lock_memory && config_.runtime.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    warn(std::string("mlockall refused (") + std::strerror(errno) + "): pages may be swapped out");
  }
  start_ns_ = monotonic_ns();
  // On a single CPU a second lane could only take turns with the first, at the cost of the hand-offs.
  if (options_.lanes >= 2 && std::thread::hardware_concurrency() != 1) {
    lane_ = std::make_unique<Lane>();
    place(lane_->thread(), "perception-lane");
  }
  // The daemon's stage factory builds the stages for the first sensor's image (daemon.cc).
  const auto& g = sensors_.front()->setup.geometry;
  runner_ = std::make_unique<LaneRunner>(stages_, lane_.get(), LaneRunner::Options{g.rows, g.cols});
  perception_ = std::thread([this] { perception_loop(); });
  place(perception_, "perception");
  output_ = std::thread([this] { output_loop(); });
  place(output_, "output");
}

void Runtime::replay(const ReplayRequest& request) {
  if (!started_) throw std::logic_error("runtime: replay() before start()");
  if (ingest_.joinable()) throw std::logic_error("runtime: a source is already running");
  drivers::PortFilter ports;
  for (const auto& s : sensors_) {
    ports.add(s->setup.data_port);
    if (s->setup.aux_port != 0) ports.add(s->setup.aux_port);
  }
  auto opened = drivers::PcapReader::open(request.pcap_path, ports);
  if (!opened.ok()) throw std::runtime_error(opened.error);
  reader_ = std::move(opened.reader);
  pose_ = request.poses_csv.empty() ? make_replay_pose_provider(request.pcap_path)
                                    : std::make_unique<CsvPoseProvider>(request.poses_csv);
  policy_ = request.speed > 0.0 ? DropPolicy::kDropOldest : DropPolicy::kKeepAll;
  const double speed = request.speed;
  ingest_ = std::thread([this, speed] { replay_loop(speed); });
  place(ingest_, "ingest");
}

void Runtime::live() {
  if (!started_) throw std::logic_error("runtime: live() before start()");
  if (ingest_.joinable()) throw std::logic_error("runtime: a source is already running");
  for (auto& s : sensors_) {
    drivers::UdpSourceOptions o;
    o.bind_address = s->setup.config.bind_address;
    o.port = s->setup.data_port;
    o.multicast_group = s->setup.config.multicast_group;
    o.receive_buffer_bytes = s->setup.config.receive_buffer_bytes;
    o.allowed_sources = s->setup.config.allowed_sources;
    s->data_source = std::make_unique<drivers::UdpSource>(o);
    if (s->setup.aux_port != 0) {
      o.port = s->setup.aux_port;
      o.receive_buffer_bytes = 0;
      s->aux_source = std::make_unique<drivers::UdpSource>(o);
    }
  }
  if (config_.pose_input.port != 0) {
    pose_ = std::make_unique<UdpPoseProvider>(config_.pose_input.bind_address, config_.pose_input.port);
  }
  policy_ = DropPolicy::kDropOldest;
  ingest_ = std::thread([this] { live_loop(); });
  place(ingest_, "ingest");
}

void Runtime::request_stop() noexcept {
  stop_.store(true, std::memory_order_relaxed);
  ready_bell_.ring();
  perceived_bell_.ring();
  free_bell_.ring();
}

void Runtime::wait() {
  if (ingest_.joinable()) {
    ingest_.join();
  } else {
    // No source was ever started: nothing will come, let the stage threads finish.
    ingest_done_.store(true, std::memory_order_release);
    ready_bell_.ring();
  }
  if (perception_.joinable()) perception_.join();
  if (lane_) lane_->stop();
  if (output_.joinable()) output_.join();
}

void Runtime::ingest(Sensor& s, bool aux, std::span<const uint8_t> payload, int64_t time_ns) noexcept {
  if (aux) {
    const bool was_nominal = s.setup.decoder->calibration().nominal;
    (void)s.setup.decoder->decode_aux(payload, time_ns);
    s.aux_packets.fetch_add(1, std::memory_order_relaxed);
    const auto& calibration = s.setup.decoder->calibration();
    if (was_nominal && !calibration.nominal) {
      // The sensor's own angle table (RoboSense DIFOP) replaced the nominal one: rows are re-sorted by the new
      // elevations from the next rotation on. Happens once per sensor, so the sort's scratch memory is acceptable.
      const auto& g = s.assembler->geometry();
      s.assembler->set_geometry(drivers::make_geometry(calibration, g.cols, g.layers));
      s.assembler->set_nominal_calibration(false);
    }
    return;
  }
  s.last_packet_host_ns = current_host_ns_;
  ++s.packets_in_rotation;
  if (s.setup.decoder->decode(payload, time_ns, *s.assembler) == drivers::PacketError::kNone) {
    s.packets.fetch_add(1, std::memory_order_relaxed);
  } else {
    s.rejected.fetch_add(1, std::memory_order_relaxed);
  }
}

void Runtime::ingest_captured(const drivers::Packet& p) noexcept {
  for (auto& s : sensors_) {
    if (p.dst_port == s->setup.data_port) return ingest(*s, false, p.payload, p.time_ns);
    if (s->setup.aux_port != 0 && p.dst_port == s->setup.aux_port) return ingest(*s, true, p.payload, p.time_ns);
  }
  unknown_port_.fetch_add(1, std::memory_order_relaxed);
}

void Runtime::replay_loop(double speed) noexcept {
  drivers::ReplayOptions ro;
  ro.speed = speed;
  drivers::ReplayClock clock(ro);
  drivers::Packet p;
  int64_t last_time = 0;
  while (!stop_.load(std::memory_order_relaxed)) {
    const auto st = reader_->next(p);
    if (st == drivers::ReadStatus::kEnd) break;
    if (st == drivers::ReadStatus::kError) {
      source_error_ = reader_->error().message;  // once, at the end of the run
      break;
    }
    if (clock.paced() && !clock.wait_for(p.time_ns, &stop_)) break;
    current_host_ns_ = monotonic_ns();
    ingest_captured(p);
    last_time = p.time_ns;
    ingest_beat_.fetch_add(1, std::memory_order_relaxed);
  }
  current_host_ns_ = monotonic_ns();
  for (auto& s : sensors_) s->assembler->flush(last_time);
  ingest_done_.store(true, std::memory_order_release);
  ready_bell_.ring();
}

void Runtime::live_loop() noexcept {
  // Socket table built once; poll() over every sensor socket so one silent sensor does not delay the others.
  struct Entry {
    Sensor* sensor;
    drivers::UdpSource* source;
    bool aux;
  };
  std::array<pollfd, 64> fds{};
  std::array<Entry, 64> entries{};
  std::size_t n = 0;
  for (auto& s : sensors_) {
    for (auto* src : {s->data_source.get(), s->aux_source.get()}) {
      if (src == nullptr || n == fds.size()) continue;
      fds[n] = pollfd{src->native_handle(), POLLIN, 0};
      entries[n] = Entry{s.get(), src, src == s->aux_source.get()};
      ++n;
    }
  }
  int64_t last_real = 0;
  while (!stop_.load(std::memory_order_relaxed)) {
    ingest_beat_.fetch_add(1, std::memory_order_relaxed);
    const int ready = ::poll(fds.data(), n, kPollTimeoutMs);
    const int64_t mono = monotonic_ns();
    const int64_t real = realtime_ns();
    last_real = real;
    if (ready > 0) {
      for (std::size_t k = 0; k < n; ++k) {
        if ((fds[k].revents & POLLIN) == 0) continue;
        for (const auto& p : entries[k].source->drain()) {
          // The kernel stamps in CLOCK_REALTIME; latency is measured on the monotonic clock.
          current_host_ns_ = std::min(mono, mono - (real - p.time_ns));
          ingest(*entries[k].sensor, entries[k].aux, p.payload, p.time_ns);
        }
      }
    }
    pose_->poll();
    for (auto& s : sensors_) {
      if (s->packets_in_rotation > 0 && mono - s->last_packet_host_ns > kStallFlushNs) {
        current_host_ns_ = mono;
        s->assembler->flush(real);
        s->packets_in_rotation = 0;
      }
    }
  }
  current_host_ns_ = monotonic_ns();
  for (auto& s : sensors_) s->assembler->flush(last_real);
  ingest_done_.store(true, std::memory_order_release);
  ready_bell_.ring();
}

void Runtime::apply_reconfiguration() noexcept {
  int expected = 1;
  if (!reconfig_state_.compare_exchange_strong(expected, 2, std::memory_order_acquire)) return;
  for (auto& st : stages_) st->reconfigure(reconfig_value_);
  reconfig_state_.store(0, std::memory_order_release);
  reconfig_applied_.fetch_add(1, std::memory_order_relaxed);
}

bool Runtime::reconfigure(const config::PerceptionConfig& perception) {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    int s = reconfig_state_.load(std::memory_order_acquire);
    if ((s == 0 || s == 1) && reconfig_state_.compare_exchange_strong(s, 3, std::memory_order_acquire)) {
      reconfig_value_ = perception;
      reconfig_state_.store(1, std::memory_order_release);
      ready_bell_.ring();  // an idle perception thread applies it now
      return true;
    }
    std::this_thread::yield();  // the perception thread is applying the previous change (a few stage calls)
  }
  return false;
}

void Runtime::perception_loop() noexcept {
  while (true) {
    perception_beat_.fetch_add(1, std::memory_order_relaxed);
    apply_reconfiguration();
    const uint32_t seen = ready_bell_.seen();
    std::size_t n = 0;
    Handoff h;
    while (n < batch_.size() && ready_->pop(h)) batch_[n++] = h;
    if (n == 0) {
      if (ingest_done_.load(std::memory_order_acquire)) {
        if (ready_->read_available() == 0) break;
        continue;
      }
      ready_bell_.wait(seen, kIdleWait);
      continue;
    }
    for (std::size_t i = 0; i < n; ++i) batch_sensor_[i] = batch_[i].sensor;
    select_scans(policy_, std::span<const uint32_t>(batch_sensor_.data(), n), std::span<bool>(batch_keep_.get(), n));
    for (std::size_t i = 0; i < n; ++i) {
      Handoff out = batch_[i];
      if (!batch_keep_[i]) {
        out.dropped = true;
        dropped_behind_.fetch_add(1, std::memory_order_relaxed);
      } else {
        Frame& f = *out.frame;
        const int64_t t = monotonic_ns();
        f.times.dequeued_ns = t;
        queue_hist_.record(t - f.times.completed_ns);
        const ChainSample whole = runner_->run_measured(f, stage_samples_);
        f.times.perceived_ns = monotonic_ns();
        chain_timing_->record(stage_samples_, f.times.perceived_ns - t, whole);
        apply_reconfiguration();  // between two scans, never during process()
      }
      (void)perceived_->push(out);  // capacity = every frame: cannot fail
      perceived_bell_.ring();
    }
  }
  perception_done_.store(true, std::memory_order_release);
  perceived_bell_.ring();
}

void Runtime::output_loop() noexcept {
  while (true) {
    output_beat_.fetch_add(1, std::memory_order_relaxed);
    const uint32_t seen = perceived_bell_.seen();
    Handoff h;
    if (!perceived_->pop(h)) {
      if (perception_done_.load(std::memory_order_acquire)) {
        if (perceived_->read_available() == 0) break;
        continue;
      }
      perceived_bell_.wait(seen, kIdleWait);
      continue;
    }
    if (!h.dropped) {
      Frame& f = *h.frame;
      const ThreadUsage used_before = ThreadUsage::now();
      output::GridFrameMeta meta;
      meta.sequence = sequence_;
      meta.scan_time_ns = f.scan.end_time_ns;
      meta.sensor_set = uint32_t{1} << (h.sensor & 31u);
      meta.pose = f.pose;
      meta.scan_complete = f.scan.complete;
      if (!f.pose.valid) invalid_poses_.fetch_add(1, std::memory_order_relaxed);
      publish_mount(f.perception.mount);
      if (encoder_->encode(f.grid, meta) == output::EncodeStatus::kOk) {
        // Capture-time stamps (scan end time: the capture's clock in replay) keep the output pcap deterministic.
        sender_->send(*encoder_, f.scan.end_time_ns);
        ++sequence_;
        const auto& c = sender_->counters();
        frames_sent_.store(c.frames, std::memory_order_relaxed);
        datagrams_.store(options_.send_network ? c.datagrams : c.pcap_datagrams, std::memory_order_relaxed);
        bytes_.fetch_add(encoder_->datagram_bytes_total(), std::memory_order_relaxed);
        would_block_.store(c.would_block, std::memory_order_relaxed);
        send_errors_.store(c.send_errors, std::memory_order_relaxed);
      } else {
        encode_errors_.fetch_add(1, std::memory_order_relaxed);
      }
      f.times.sent_ns = monotonic_ns();
      const ThreadUsage used = ThreadUsage::now() - used_before;
      output_cpu_hist_.record(used.cpu_ns);
      if (used.involuntary_switches > 0) output_preempted_.fetch_add(1, std::memory_order_relaxed);
      output_hist_.record(f.times.sent_ns - f.times.perceived_ns);
      e2e_hist_.record(f.times.sent_ns - f.times.completed_ns);
      processed_.fetch_add(1, std::memory_order_relaxed);
    }
    sensors_[h.sensor]->pool->release(h.frame);
    free_bell_.ring();
  }
  sender_->flush();
  output_done_.store(true, std::memory_order_release);
}

uint64_t Runtime::progress() const noexcept {
  uint64_t p = UINT64_MAX;
  const auto take = [&](const std::atomic<uint64_t>& beat, bool done) {
    if (!done) p = std::min(p, beat.load(std::memory_order_relaxed));
  };
  take(ingest_beat_, ingest_done_.load(std::memory_order_relaxed));
  take(perception_beat_, perception_done_.load(std::memory_order_relaxed));
  take(output_beat_, output_done_.load(std::memory_order_relaxed));
  // The lane serves the perception thread: it must stay alive while perception runs.
  if (lane_ && !perception_done_.load(std::memory_order_relaxed)) p = std::min(p, lane_->beat());
  if (p == UINT64_MAX) {  // everything finished: frozen at the total
    p = ingest_beat_.load() + perception_beat_.load() + output_beat_.load();
  }
  return p;
}

void Runtime::publish_mount(const pipeline::MountEstimate& m) noexcept {
  mount_height_m_.store(m.height_m, std::memory_order_relaxed);
  mount_roll_deg_.store(m.roll_deg, std::memory_order_relaxed);
  mount_pitch_deg_.store(m.pitch_deg, std::memory_order_relaxed);
  mount_rms_m_.store(m.rms_m, std::memory_order_relaxed);
  mount_disagrees_.store(m.disagrees, std::memory_order_relaxed);
  mount_disagreeing_scans_.store(m.disagreeing_scans, std::memory_order_relaxed);
  mount_valid_.store(m.valid, std::memory_order_relaxed);
}

RuntimeStatus Runtime::status() const {
  RuntimeStatus st;
  for (const auto& s : sensors_) {
    SensorStatus ss;
    ss.id = s->setup.id;
    ss.packets = s->packets.load(std::memory_order_relaxed);
    ss.aux_packets = s->aux_packets.load(std::memory_order_relaxed);
    ss.rejected_packets = s->rejected.load(std::memory_order_relaxed);
    ss.scans = s->scans.load(std::memory_order_relaxed);
    ss.incomplete = s->incomplete.load(std::memory_order_relaxed);
    ss.dropped_no_frame = s->no_frame.load(std::memory_order_relaxed);
    st.scans_in += ss.scans;
    st.scans_incomplete += ss.incomplete;
    st.scans_dropped_no_frame += ss.dropped_no_frame;
    st.sensors.push_back(ss);
  }
  st.scans_processed = processed_.load(std::memory_order_relaxed);
  st.scans_dropped_behind = dropped_behind_.load(std::memory_order_relaxed);
  st.frames_sent = frames_sent_.load(std::memory_order_relaxed);
  st.datagrams = datagrams_.load(std::memory_order_relaxed);
  st.bytes = bytes_.load(std::memory_order_relaxed);
  st.send_would_block = would_block_.load(std::memory_order_relaxed);
  st.send_errors = send_errors_.load(std::memory_order_relaxed);
  st.encode_errors = encode_errors_.load(std::memory_order_relaxed);
  st.unknown_port_packets = unknown_port_.load(std::memory_order_relaxed);
  st.invalid_poses = invalid_poses_.load(std::memory_order_relaxed);
  st.mount.valid = mount_valid_.load(std::memory_order_relaxed);
  st.mount.height_m = mount_height_m_.load(std::memory_order_relaxed);
  st.mount.roll_deg = mount_roll_deg_.load(std::memory_order_relaxed);
  st.mount.pitch_deg = mount_pitch_deg_.load(std::memory_order_relaxed);
  st.mount.rms_m = mount_rms_m_.load(std::memory_order_relaxed);
  st.mount.disagrees = mount_disagrees_.load(std::memory_order_relaxed);
  st.mount.disagreeing_scans = mount_disagreeing_scans_.load(std::memory_order_relaxed);
  if (started_ && start_ns_ != 0) {
    const double s = static_cast<double>(monotonic_ns() - start_ns_) / 1e9;
    st.scans_per_s = s > 0.0 ? static_cast<double>(st.scans_processed) / s : 0.0;
  }
  st.pose_source = pose_ ? pose_->source() : PoseSource::kNone;
  st.realtime = realtime_;
  st.placement_problem = placement_problem_;
  st.running = started_.load() && !output_done_.load();
  st.finished = output_done_.load(std::memory_order_acquire);
  if (ingest_done_.load(std::memory_order_acquire)) st.source_error = source_error_;
  st.progress = progress();
  return st;
}

LatencyReport Runtime::report() const {
  const RuntimeStatus st = status();
  LatencyReport r;
  r.end_to_end = e2e_hist_.snapshot();
  r.stages.push_back({"queue", queue_hist_.snapshot(), st.scans_dropped_behind + st.scans_dropped_no_frame});
  for (std::size_t k = 0; k < stages_.size(); ++k) r.stages.push_back({stage_names_[k], chain_timing_->stage_wall(k), 0});
  r.stages.push_back({"output", output_hist_.snapshot(), st.encode_errors});
  for (std::size_t k = 0; k < stages_.size(); ++k) {
    r.stage_cpu.push_back({stage_names_[k], chain_timing_->stage_cpu(k), chain_timing_->stage_preempted(k)});
  }
  r.stage_cpu.push_back({"output", output_cpu_hist_.snapshot(), output_preempted_.load(std::memory_order_relaxed)});
  r.chain = chain_timing_->chain();
  r.scans_processed = st.scans_processed;
  r.scans_dropped = st.scans_dropped_behind + st.scans_dropped_no_frame;
  r.scans_incomplete = st.scans_incomplete;
  r.output_frames = st.frames_sent;
  r.output_datagrams = st.datagrams;
  r.output_bytes = st.bytes;
  uint64_t rejected = 0;
  for (const auto& s : st.sensors) rejected += s.rejected_packets;
  r.drops_by_kind = {{"behind", st.scans_dropped_behind},     {"no_frame", st.scans_dropped_no_frame},
                     {"send_would_block", st.send_would_block}, {"send_error", st.send_errors},
                     {"encode_error", st.encode_errors},       {"rejected_packets", rejected},
                     {"unknown_port_packets", st.unknown_port_packets}};
  return r;
}

}  // namespace drivable::pipeline::runtime

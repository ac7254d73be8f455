// A second lane for the perception chain (docs/runtime.md, "Lanes"): one worker thread the perception thread hands a
// task to and waits for, and the runner that uses it to run two independent stages of one scan at the same time.
//
// After the ground stage, road (Eqs. 8-9, M2) and reachable (Section 3.1, M3) read the same ground outputs and write
// disjoint buffers (road: road_pixel, road_area; reachable: reach_mask, reachable), and fusion needs both; both only
// read step_cell (the E11 seam filter runs at the end of the ground stage). So road runs on the perception thread
// while reachable runs on the lane.
//
// Lane is setup code to build and destroy (starts / joins its thread); post() and wait() are hot path: no
// allocation, no lock, no exception; wait() spins briefly, then sleeps on a futex doorbell.
#pragma once

#include <atomic>
#include <cstdint>
#include <span>
#include <thread>
#include <vector>

#include "pipeline/runtime/cpu_clock.h"
#include "pipeline/runtime/doorbell.h"
#include "pipeline/stages/stage.h"

namespace drivable::pipeline::runtime {

// Work for the lane: a plain function and its argument (no std::function: nothing to allocate or copy).
struct LaneTask {
  void (*run)(void* context) noexcept = nullptr;
  void* context = nullptr;
};

// One worker thread. Single producer: one thread posts and waits; a task is posted only while the lane is idle.
class Lane {
 public:
  Lane();  // starts the worker thread
  ~Lane();  // stop()
  Lane(const Lane&) = delete;
  Lane& operator=(const Lane&) = delete;

  // Hands `task` to the lane and returns at once. Precondition: every earlier task was waited for.
  void post(LaneTask task) noexcept;
  // Returns when the last posted task has finished: spins up to kSpinNs, then sleeps on the doorbell.
  void wait() noexcept;
  // Ends and joins the worker once the posted task is done; idempotent. No post() afterwards.
  void stop() noexcept;
  // The worker, for thread placement (runtime::apply_placement).
  [[nodiscard]] std::thread& thread() noexcept { return thread_; }
  // Advances at least every 100 ms while the worker is alive (watchdog heartbeat).
  [[nodiscard]] uint64_t beat() const noexcept { return beat_.load(std::memory_order_relaxed); }

  // Long enough to catch a lane that finishes just after the poster (the wake-up of a sleeping poster costs tens of
  // microseconds), short enough not to burn a core that the lane's task still needs longer.
  static constexpr int64_t kSpinNs = 30'000;

 private:
  void loop() noexcept;

  LaneTask task_;
  alignas(64) std::atomic<uint32_t> posted_{0};  // tasks posted (poster thread writes)
  alignas(64) std::atomic<uint32_t> done_{0};    // tasks finished (worker writes)
  Doorbell work_bell_, done_bell_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> beat_{0};
  std::thread thread_;
};

// One stage's share of one scan, each read on the thread that ran the stage (docs/runtime.md, "CPU time and
// preemption").
struct StageSample {
  int64_t wall_ns = 0;               // monotonic clock, stage start -> stage end
  int64_t cpu_ns = 0;                // the thread's CPU time over the same interval
  int64_t involuntary_switches = 0;  // times the thread was preempted during the stage
};

// The run of one scan as a whole, over the perception thread and the lane.
struct ChainSample {
  // Perception thread from start to end (its wait for the lane included) plus the lane over its task; 0 = the
  // scan was never preempted.
  int64_t involuntary_switches = 0;
  // Time those threads stood runnable without a CPU (thread_run_delay_ns): the perception thread from start to
  // end, the lane since the end of its previous task, so that a wake-up that waits for a CPU counts (and, rarely,
  // a heartbeat wake-up between two scans).
  int64_t run_delay_ns = 0;
};

// Runs a stage list on one frame, with road and reachable side by side when a lane is given (see the top of this
// file); in the list's order, one stage after the other, without a lane or when the chain has no road stage
// directly followed by a reachable stage.
class LaneRunner {
 public:
  struct Options {
    // The image the stage list was built for (other images run in order: the road stage skips them).
    int image_rows = 0, image_cols = 0;
  };

  // `stages` and `lane` (nullptr = serial) must outlive the runner. Setup: finds the stages by name().
  LaneRunner(StageList& stages, Lane* lane, Options options);

  // Runs every stage on `frame`. stage_ns (size >= stages.size(), or empty) receives each stage's own duration in
  // ns, measured on the thread that ran it; stages side by side overlap in wall time.
  void run(Frame& frame, std::span<int64_t> stage_ns) noexcept;

  // Runs every stage on `frame` and fills samples[k] (size >= stages.size()) for stage k: wall time, thread CPU
  // time and involuntary switches, read in the thread that ran it (two syscalls per stage boundary, plus one
  // run-delay reading at each end of the run on both threads: ~10 us wall, ~4 us CPU per scan of eight stages on
  // this machine, cpu_clock_bench; run() makes none). Returns the run as a whole (ChainSample). With too small a
  // span, runs like run(frame, {}) and returns zeros.
  ChainSample run_measured(Frame& frame, std::span<StageSample> samples) noexcept;

  // True when run() forks: a lane was given and the chain has road directly followed by reachable.
  [[nodiscard]] bool forks() const noexcept { return lane_ != nullptr && road_ >= 0; }
  [[nodiscard]] int road_index() const noexcept { return road_; }
  [[nodiscard]] int reachable_index() const noexcept { return reachable_; }

 private:
  enum class Measure : uint8_t { kNone, kWall, kUsage };
  // A point on the running thread's clocks; only the readings `measure` asks for are taken.
  struct Mark {
    int64_t wall_ns = 0;
    ThreadUsage usage;
  };
  static Mark mark(Measure measure) noexcept;
  static StageSample between(const Mark& from, const Mark& to) noexcept;

  static void run_on_lane(void* self) noexcept;
  // Runs stages [begin, end) from `at` (a mark just taken), writing samples_; returns the mark after the last.
  Mark run_serial(std::size_t begin, std::size_t end, Frame& frame, Mark at) noexcept;
  // Returns zeros unless measure_ is kUsage.
  ChainSample run_all(Frame& frame) noexcept;

  StageList& stages_;
  Lane* lane_;
  Options options_;
  int road_ = -1, reachable_ = -1;
  std::vector<StageSample> samples_;  // this run's measurements, one per stage (sized by the constructor)
  Measure measure_ = Measure::kNone;  // of the current run: written before post, read by the lane
  Frame* lane_frame_ = nullptr;    // the frame the lane works on (written before post, read by the lane)
  StageSample lane_sample_;        // written by the lane, read after wait()
  int64_t lane_delay_ = 0;         // the lane's run delay over its last task and the wait before it (lane writes)
  int64_t lane_delay_mark_ = -1;   // lane only: its run delay at the end of its previous task; -1 = none yet
};

}  // namespace drivable::pipeline::runtime

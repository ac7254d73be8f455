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

  // True when run() forks: a lane was given and the chain has road directly followed by reachable.
  [[nodiscard]] bool forks() const noexcept { return lane_ != nullptr && road_ >= 0; }
  [[nodiscard]] int road_index() const noexcept { return road_; }
  [[nodiscard]] int reachable_index() const noexcept { return reachable_; }

 private:
  static void run_on_lane(void* self) noexcept;
  void run_serial(std::size_t begin, std::size_t end, Frame& frame, std::span<int64_t> stage_ns) noexcept;

  StageList& stages_;
  Lane* lane_;
  Options options_;
  int road_ = -1, reachable_ = -1;
  Frame* lane_frame_ = nullptr;    // the frame the lane works on (written before post, read by the lane)
  int64_t lane_ns_ = 0;            // written by the lane, read after wait()
};

}  // namespace drivable::pipeline::runtime

// After warm-up, the pipeline threads (ingest, perception, output) never call operator new: a counting global
// operator new hook counts every allocation made off the test's main thread, and a gate stage holds the pipeline
// at scan 3 while the test reads the count. Under AddressSanitizer the sanitizer's allocation hook counts instead
// (operator new and malloc alike).
#include <atomic>
#include <cstdlib>
#include <new>
#include <thread>

#include <gtest/gtest.h>

#include "test/pipeline/runtime/synthetic_capture.h"

namespace {

const std::thread::id g_main_thread = std::this_thread::get_id();  // static init runs on the main thread
std::atomic<uint64_t> g_pipeline_allocations{0};
std::atomic<bool> g_armed{false};  // set by the test: static initialisers before main() are not of interest

void count_allocation() {
  if (g_armed.load(std::memory_order_relaxed) && std::this_thread::get_id() != g_main_thread) {
    g_pipeline_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace

#if defined(__SANITIZE_ADDRESS__)
#define DRIVABLE_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DRIVABLE_ASAN 1
#endif
#endif

#if defined(DRIVABLE_ASAN)
// AddressSanitizer owns operator new and malloc; its allocation hook sees both (stricter: malloc counts too).
#include <sanitizer/allocator_interface.h>
namespace {
void on_malloc(const volatile void*, std::size_t) { count_allocation(); }
[[maybe_unused]] const int g_hooked = __sanitizer_install_malloc_and_free_hooks(on_malloc, nullptr);
}  // namespace
#else
#include "test/support/counting_operator_new.h"
#endif

namespace drivable::pipeline::runtime {
namespace {

struct Gate {
  std::atomic<int> scans{0};
  std::atomic<bool> reached{false};
  std::atomic<bool> open{false};
};

// Holds the perception thread at its `at`-th scan until the test opens the gate.
class GateStage final : public Stage {
 public:
  GateStage(Gate& gate, int at) : gate_(gate), at_(at) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "gate"; }
  void process(Frame&) noexcept override {
    if (gate_.scans.fetch_add(1) + 1 == at_) {
      gate_.reached.store(true);
      while (!gate_.open.load()) std::this_thread::yield();
    }
  }

 private:
  Gate& gate_;
  int at_;
};

TEST(RuntimeAllocation, NoOperatorNewOnPipelineThreadsAfterWarmUp) {
  g_armed.store(true);
  const auto capture = test::temp_path("alloc.pcap");
  test::write_vlp16_capture(capture, 20);
  config::Config c;
  c.output.port = 47401;
  c.output.height_layer = true;
  c.output.confidence_layer = true;
  c.runtime.frames = 4;
  c.runtime.lock_memory = false;
  Gate gate;
  StageFactory stages = [&gate](const config::Config&) {
    StageList l;
    l.push_back(std::make_unique<GateStage>(gate, 3));
    l.push_back(std::make_unique<test::ProjectStage>());
    return l;
  };
  std::vector<SensorSetup> sensors;
  sensors.push_back(test::vlp16_setup());
  RuntimeOptions o;
  o.output_pcap = test::temp_path("alloc-out.pcap").string();
  o.lock_memory = false;
  Runtime rt(c, std::move(sensors), stages, o);
  rt.start();
  ReplayRequest rq;
  rq.pcap_path = capture.string();
  rt.replay(rq);
  while (!gate.reached.load()) std::this_thread::yield();
  const uint64_t after_warm_up = g_pipeline_allocations.load();
  gate.open.store(true);
  rt.wait();
  const uint64_t at_end = g_pipeline_allocations.load();
  const auto st = rt.status();
  EXPECT_GE(st.scans_processed, 18u);  // the measured window covers every scan after the third
  EXPECT_EQ(at_end - after_warm_up, 0u) << "operator new calls on pipeline threads after warm-up";
  std::printf("pipeline-thread allocations: %llu during warm-up, %llu after (%llu scans)\n",
              static_cast<unsigned long long>(after_warm_up), static_cast<unsigned long long>(at_end - after_warm_up),
              static_cast<unsigned long long>(st.scans_processed));
}

}  // namespace
}  // namespace drivable::pipeline::runtime

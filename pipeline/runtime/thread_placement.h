// Where and how a stage thread runs: CPU affinity and SCHED_FIFO priority from config.runtime.threads.
// Setup code: called once per thread right after it is created; failures are values, reported once by the caller.
#pragma once

#include <pthread.h>

#include <string>
#include <vector>

#include "config/config.h"

namespace drivable::pipeline::runtime {

struct PlacementResult {
  bool pinned = false;        // affinity applied (or not requested)
  bool realtime = false;      // SCHED_FIFO applied (or not requested)
  std::string problem;        // empty = everything requested was applied
};

// The configured placement of thread `name`, or the documented default (ingest core 0 prio 50, perception core 1
// prio 40, perception-lane core 0 prio 40, output core 1 prio 30) when the list does not name it; cores beyond the
// machine's count wrap around.
config::StageThread placement_for(const config::RuntimeConfig& runtime, const std::string& name);

PlacementResult apply_placement(pthread_t thread, const config::StageThread& placement) noexcept;

}  // namespace drivable::pipeline::runtime

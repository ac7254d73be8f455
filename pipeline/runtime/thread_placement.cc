#include "pipeline/runtime/thread_placement.h"

#include <sched.h>

#include <cstring>
#include <thread>

namespace drivable::pipeline::runtime {

config::StageThread placement_for(const config::RuntimeConfig& runtime, const std::string& name) {
  for (const auto& t : runtime.threads) {
    if (t.name == name) return t;
  }
  config::StageThread d;
  d.name = name;
  if (name == "ingest") {
    d.core = 0;
    d.priority = 50;
  } else if (name == "perception") {
    d.core = 1;
    d.priority = 40;
  } else if (name == "output") {
    d.core = 1;
    d.priority = 30;
  } else if (name == "perception-lane") {
    // The perception thread's second lane (stage_lanes.h): on the ingest core, which is nearly idle while a scan is
    // perceived; below ingest so packet reception still comes first, as high as perception, whose scan it finishes.
    d.core = 0;
    d.priority = 40;
  }
  const int cpus = static_cast<int>(std::thread::hardware_concurrency());
  if (d.core >= 0 && cpus > 0) d.core %= cpus;
  return d;
}

PlacementResult apply_placement(pthread_t thread, const config::StageThread& placement) noexcept {
  PlacementResult r;
  r.pinned = true;
  r.realtime = true;
  if (placement.core >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(placement.core), &set);
    const int e = pthread_setaffinity_np(thread, sizeof(set), &set);
    if (e != 0) {
      r.pinned = false;
      r.problem = placement.name + ": cannot pin to core " + std::to_string(placement.core) + " (" + std::strerror(e) + ")";
    }
  }
  if (placement.priority > 0) {
    sched_param p{};
    p.sched_priority = placement.priority;
    const int e = pthread_setschedparam(thread, SCHED_FIFO, &p);
    if (e != 0) {
      r.realtime = false;
      if (!r.problem.empty()) r.problem += "; ";
      r.problem += placement.name + ": SCHED_FIFO priority " + std::to_string(placement.priority) + " refused (" +
                   std::strerror(e) + ")";
    }
  }
  return r;
}

}  // namespace drivable::pipeline::runtime

// Test helper: the lowest-numbered core this process may run on (its affinity mask), for tests that pin two
// threads to one core; -1 when the mask cannot be read.
#pragma once

#include <sched.h>

namespace drivable::test {

inline int first_allowed_core() {
  cpu_set_t mine;
  CPU_ZERO(&mine);
  if (sched_getaffinity(0, sizeof(mine), &mine) != 0) return -1;
  for (int core = 0; core < CPU_SETSIZE; ++core)
    if (CPU_ISSET(core, &mine)) return core;
  return -1;
}

}  // namespace drivable::test

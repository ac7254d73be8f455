// Start-up memory locking (mlockall): page faults on the hot path are what the pool's pre-touching avoids, and
// locking keeps the pages resident. Not permitted (no CAP_IPC_LOCK, small RLIMIT_MEMLOCK) is a warning, not an error.
#pragma once

#include <string>

namespace drivable::daemon {

struct MemoryLockResult {
  bool locked = false;
  std::string warning;  // why not, when not locked
};

MemoryLockResult lock_process_memory();

}  // namespace drivable::daemon

#include "daemon/memory_lock.h"

#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace drivable::daemon {

#if defined(__SANITIZE_ADDRESS__)
#define DRIVABLE_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DRIVABLE_ASAN 1
#endif
#endif

MemoryLockResult lock_process_memory() {
#ifdef DRIVABLE_ASAN
  // AddressSanitizer's shadow memory is terabytes of reserved address space; locking it would exhaust RAM.
  return {false, "mlockall skipped: built with AddressSanitizer"};
#endif
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return {true, {}};
  const int err = errno;
  return {false, std::string("mlockall failed (") + std::strerror(err) +
                     "): running with pageable memory; grant CAP_IPC_LOCK or raise LimitMEMLOCK for real-time use"};
}

}  // namespace drivable::daemon

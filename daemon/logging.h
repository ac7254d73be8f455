// spdlog set-up for the daemon: asynchronous (a bounded queue and one background thread, so a log call never
// waits on the console or the journal), to the journal when started by systemd, to stderr otherwise.
// Never called per packet or per scan: the hot path counts problems and the supervisor logs the counters.
#pragma once

#include <memory>
#include <string>

#include <spdlog/logger.h>

#include "config/config.h"

namespace drivable::daemon {

// Installs the default logger. Safe to call again (SIGHUP) to change the level.
void setup_logging(const config::LoggingConfig& logging);
// Flushes and stops the background thread (at exit).
void shutdown_logging();

// True when stderr is connected to the journal (systemd sets JOURNAL_STREAM) or NOTIFY_SOCKET is set.
bool started_by_systemd();

}  // namespace drivable::daemon

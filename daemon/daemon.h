// drivabled's life cycle: configuration, start-up (sockets bound and buffers allocated before READY=1), the
// supervisor loop (signals, watchdog from pipeline progress, status), and shutdown with the latency report.
#pragma once

#include "daemon/cli.h"

namespace drivable::daemon {

// Runs the daemon for parsed options; returns the process exit status (daemon/cli.h kExit*).
int run_daemon(const CliOptions& options);

}  // namespace drivable::daemon

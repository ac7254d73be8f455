#include "daemon/logging.h"

#include <spdlog/async.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>

#include <cstdlib>

namespace drivable::daemon {

bool started_by_systemd() {
  const char* journal = std::getenv("JOURNAL_STREAM");
  const char* notify = std::getenv("NOTIFY_SOCKET");
  return (journal != nullptr && *journal != '\0') || (notify != nullptr && *notify != '\0');
}

void setup_logging(const config::LoggingConfig& logging) {
  const auto level = spdlog::level::from_str(logging.level);
  if (auto existing = spdlog::get("drivabled")) {
    existing->set_level(level);
    return;
  }
  // 8192 messages of queue; when full the oldest is dropped rather than blocking the caller.
  spdlog::init_thread_pool(8192, 1);
  const bool journal = logging.target == config::LogTarget::kJournal ||
                       (logging.target == config::LogTarget::kAuto && started_by_systemd());
  spdlog::sink_ptr sink;
  if (journal) {
    sink = std::make_shared<spdlog::sinks::systemd_sink_mt>("drivabled");
  } else {
    sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  }
  auto logger = std::make_shared<spdlog::async_logger>("drivabled", sink, spdlog::thread_pool(),
                                                       spdlog::async_overflow_policy::overrun_oldest);
  logger->set_level(level);
  logger->flush_on(spdlog::level::warn);
  if (!journal) logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%-5l%$ %v");
  spdlog::register_logger(logger);
  spdlog::set_default_logger(logger);
}

void shutdown_logging() {
  if (auto logger = spdlog::default_logger()) logger->flush();
  spdlog::shutdown();
}

}  // namespace drivable::daemon

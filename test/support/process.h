// Runs a program of the build as a child process for end-to-end tests: arguments, extra environment,
// captured stdout/stderr (to files), exit status, and signals.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace drivable::test {

struct ProcessResult {
  int exit_code = -1;    // exit status, or -1 when killed by a signal
  int signal = 0;        // terminating signal, 0 if none
  std::string out;       // stdout
  std::string err;       // stderr
};

class ChildProcess {
 public:
  // Starts `argv[0]` with `argv`, the current environment plus `env` ("NAME=value" entries).
  ChildProcess(const std::vector<std::string>& argv, const std::vector<std::string>& env = {});
  ~ChildProcess();  // kills the child if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  void send_signal(int sig) const;
  // Waits for exit up to `timeout`; nullopt if still running.
  std::optional<ProcessResult> wait_for(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  std::string out_path_, err_path_;
  std::optional<ProcessResult> result_;
};

// Runs to completion (timeout: killed and reported as signal 9).
ProcessResult run_process(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                          const std::vector<std::string>& env = {});

std::string read_file(const std::string& path);

}  // namespace drivable::test

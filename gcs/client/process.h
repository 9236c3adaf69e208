// Child programs of `kestrel sim` / `kestrel demo`: started with posix_spawn, stopped with SIGINT,
// then SIGKILL after a grace period; their exit is reported in words.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace kestrel::gcs {

// Directory of the running executable (from /proc/self/exe).
std::string executable_dir();

class ChildProcess {
 public:
  // Starts argv[0] (a path) with the arguments; stdout and stderr go to `log_path` if not empty
  // (appended), else are inherited. Throws std::runtime_error naming the program if it cannot
  // start.
  ChildProcess(std::string name, std::vector<std::string> argv, const std::string& log_path = "");
  ~ChildProcess();  // stops it if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  // Non-blocking check; false once it has exited (then exit_description() says how).
  bool running();
  // "exited with status 1", "killed by signal 9 (Killed)"; "" while running.
  const std::string& exit_description() const { return exit_text_; }
  // 0 if it exited normally with status 0.
  bool exited_cleanly() const { return exited_ && clean_; }

  // SIGINT, wait up to grace_ns, then SIGKILL and wait. Returns true if it stopped within the
  // grace.
  bool stop(std::int64_t grace_ns);

 private:
  void record(int status);

  std::string name_;
  pid_t pid_ = -1;
  bool exited_ = false;
  bool clean_ = false;
  std::string exit_text_;
};

}  // namespace kestrel::gcs

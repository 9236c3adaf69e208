#include "gcs/client/process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace kestrel::gcs {

std::string executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return ".";
  return exe.parent_path().string();
}

ChildProcess::ChildProcess(std::string name, std::vector<std::string> argv,
                           const std::string& log_path)
    : name_(std::move(name)) {
  if (argv.empty()) throw std::invalid_argument(name_ + ": empty command line");
  if (access(argv[0].c_str(), X_OK) != 0) {
    throw std::runtime_error("cannot start " + name_ + ": " + argv[0] + ": " +
                             std::strerror(errno));
  }
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!log_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  // Own process group: a Ctrl-C on the terminal reaches only kestrel, which then stops the
  // children in order (daemon first) instead of all at once.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const int rc = posix_spawn(&pid_, args[0], &actions, &attr, args.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    pid_ = -1;
    throw std::runtime_error("cannot start " + name_ + " (" + argv[0] + "): " + std::strerror(rc));
  }
}

ChildProcess::~ChildProcess() {
  constexpr std::int64_t kGraceNs = 3'000'000'000;
  if (pid_ > 0 && !exited_) stop(kGraceNs);
}

void ChildProcess::record(int status) {
  exited_ = true;
  if (WIFEXITED(status)) {
    clean_ = WEXITSTATUS(status) == 0;
    exit_text_ = "exited with status " + std::to_string(WEXITSTATUS(status));
  } else if (WIFSIGNALED(status)) {
    clean_ = false;
    exit_text_ = "killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
                 strsignal(WTERMSIG(status)) + ")";
  } else {
    exit_text_ = "ended";
  }
}

bool ChildProcess::running() {
  if (pid_ <= 0 || exited_) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    record(status);
    return false;
  }
  return true;
}

bool ChildProcess::stop(std::int64_t grace_ns) {
  if (!running()) return true;
  kill(pid_, SIGINT);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(grace_ns);
  while (std::chrono::steady_clock::now() < deadline) {
    if (!running()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid_, SIGKILL);
  int status = 0;
  if (waitpid(pid_, &status, 0) == pid_) record(status);
  exit_text_ +=
      " (SIGKILL after " + std::to_string(grace_ns / 1'000'000) + " ms without stopping on SIGINT)";
  return false;
}

}  // namespace kestrel::gcs

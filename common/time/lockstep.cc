#include "common/time/lockstep.h"

#include <fcntl.h>
#include <linux/futex.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>
#include <stdexcept>
#include <thread>

namespace kestrel::time {
namespace {

static_assert(std::atomic<int64_t>::is_always_lock_free);
static_assert(std::atomic<uint32_t>::is_always_lock_free);
constexpr size_t kBlockBytes = 4096;
static_assert(sizeof(LockstepBlock) <= kBlockBytes);

// Waits on a 32-bit word shared between processes while it equals `expected`, for at most
// `timeout_ns`. Spurious returns are fine: every caller re-checks its condition.
void futex_wait(std::atomic<uint32_t>* word, uint32_t expected, int64_t timeout_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(timeout_ns % kNsPerS);
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(word), FUTEX_WAIT, expected, &ts, nullptr, 0);
}

void futex_wake(std::atomic<uint32_t>* word) {
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(word), FUTEX_WAKE, INT32_MAX, nullptr, nullptr, 0);
}

LockstepBlock* map_file(int fd, const std::string& path) {
  void* p = mmap(nullptr, kBlockBytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED) {
    throw std::runtime_error("lockstep: cannot map " + path + ": " + std::strerror(errno));
  }
  return static_cast<LockstepBlock*>(p);
}

bool process_alive(int32_t pid) { return pid > 0 && (kill(pid, 0) == 0 || errno == EPERM); }

constexpr int64_t kPollSliceNs = 10 * kNsPerMs;

}  // namespace

LockstepServer::LockstepServer(const std::string& path, int64_t start_ns) : path_(path) {
  int fd = open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) {
    throw std::runtime_error("lockstep: cannot create " + path + ": " + std::strerror(errno));
  }
  if (ftruncate(fd, kBlockBytes) != 0) {
    close(fd);
    throw std::runtime_error("lockstep: cannot size " + path + ": " + std::strerror(errno));
  }
  block_ = map_file(fd, path);
  close(fd);
  new (block_) LockstepBlock{};
  block_->sim_time_ns.store(start_ns);
  block_->consumer_done_ns.store(INT64_MIN);
  block_->sim_running.store(1);
  std::atomic_thread_fence(std::memory_order_seq_cst);
  block_->magic = LockstepBlock::kMagic;
}

LockstepServer::~LockstepServer() {
  stop();
  munmap(block_, kBlockBytes);
  unlink(path_.c_str());
}

void LockstepServer::publish(int64_t t_ns, const uint64_t (&tx_bytes)[LockstepBlock::kStreams]) {
  for (int i = 0; i < LockstepBlock::kStreams; ++i) {
    block_->sim_tx_bytes[i].store(tx_bytes[i], std::memory_order_relaxed);
  }
  block_->sim_time_ns.store(t_ns, std::memory_order_release);
  block_->sim_generation.fetch_add(1, std::memory_order_acq_rel);
  futex_wake(&block_->sim_generation);
}

bool LockstepServer::consumer_attached() const {
  return process_alive(block_->consumer_pid.load(std::memory_order_acquire));
}

LockstepServer::WaitResult LockstepServer::wait_for_consumer(int64_t t_ns,
                                                             int64_t wall_timeout_ns) {
  const int64_t deadline = monotonic_ns() + wall_timeout_ns;
  while (true) {
    const uint32_t gen = block_->consumer_generation.load(std::memory_order_acquire);
    if (block_->consumer_done_ns.load(std::memory_order_acquire) >= t_ns) return WaitResult::kDone;
    if (!consumer_attached()) return WaitResult::kNoConsumer;
    const int64_t left = deadline - monotonic_ns();
    if (left <= 0) return WaitResult::kTimeout;
    futex_wait(&block_->consumer_generation, gen, std::min(left, kPollSliceNs));
  }
}

bool LockstepServer::wait_for_attach(int64_t wall_timeout_ns) {
  const int64_t deadline = monotonic_ns() + wall_timeout_ns;
  while (!consumer_attached()) {
    const uint32_t gen = block_->consumer_generation.load(std::memory_order_acquire);
    const int64_t left = deadline - monotonic_ns();
    if (left <= 0) return false;
    futex_wait(&block_->consumer_generation, gen, std::min(left, kPollSliceNs));
  }
  return true;
}

uint64_t LockstepServer::consumer_tx_bytes(LockstepStream stream) const {
  return block_->consumer_tx_bytes[static_cast<int>(stream)].load(std::memory_order_acquire);
}

void LockstepServer::stop() {
  if (block_ == nullptr) return;
  block_->sim_running.store(0, std::memory_order_release);
  block_->sim_generation.fetch_add(1, std::memory_order_acq_rel);
  futex_wake(&block_->sim_generation);
}

LockstepClock::LockstepClock(const std::string& path, int64_t wall_timeout_ns) : path_(path) {
  const int64_t deadline = monotonic_ns() + wall_timeout_ns;
  int fd = -1;
  while (true) {
    fd = open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (fd >= 0) {
      if (lseek(fd, 0, SEEK_END) >= static_cast<off_t>(kBlockBytes)) break;
      close(fd);
      fd = -1;
    }
    if (monotonic_ns() > deadline) {
      throw std::runtime_error("lockstep: no simulator channel at " + path +
                               " (is kestrel-sim running with --lockstep " + path + "?)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  block_ = map_file(fd, path);
  close(fd);
  while (block_->magic != LockstepBlock::kMagic) {
    if (monotonic_ns() > deadline) {
      munmap(block_, kBlockBytes);
      throw std::runtime_error("lockstep: " + path + " is not a Kestrel lockstep channel");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  block_->consumer_done_ns.store(block_->sim_time_ns.load() - 1, std::memory_order_release);
  block_->consumer_pid.store(static_cast<int32_t>(getpid()), std::memory_order_release);
  block_->consumer_generation.fetch_add(1, std::memory_order_acq_rel);
  futex_wake(&block_->consumer_generation);
}

LockstepClock::~LockstepClock() {
  block_->consumer_pid.store(0, std::memory_order_release);
  block_->consumer_generation.fetch_add(1, std::memory_order_acq_rel);
  futex_wake(&block_->consumer_generation);
  munmap(block_, kBlockBytes);
}

int64_t LockstepClock::now_ns() const {
  return block_->sim_time_ns.load(std::memory_order_acquire);
}

bool LockstepClock::sleep_until_ns(int64_t t_ns) {
  for (int i = 0; i < LockstepBlock::kStreams; ++i) {
    block_->consumer_tx_bytes[i].store(pending_tx_[i], std::memory_order_relaxed);
  }
  block_->consumer_done_ns.store(t_ns - 1, std::memory_order_release);
  block_->consumer_generation.fetch_add(1, std::memory_order_acq_rel);
  futex_wake(&block_->consumer_generation);
  int64_t silent_since = monotonic_ns();
  int64_t last_seen = now_ns();
  while (true) {
    const uint32_t gen = block_->sim_generation.load(std::memory_order_acquire);
    const int64_t sim_now = now_ns();
    if (sim_now >= t_ns) return true;
    if (block_->sim_running.load(std::memory_order_acquire) == 0) return false;
    if (sim_now != last_seen) {
      last_seen = sim_now;
      silent_since = monotonic_ns();
    } else if (monotonic_ns() - silent_since > 10 * kNsPerS) {
      return false;
    }
    futex_wait(&block_->sim_generation, gen, kPollSliceNs);
  }
}

uint64_t LockstepClock::expected_rx_bytes(LockstepStream stream) const {
  return block_->sim_tx_bytes[static_cast<int>(stream)].load(std::memory_order_acquire);
}

void LockstepClock::report_tx_bytes(LockstepStream stream, uint64_t total_bytes) {
  pending_tx_[static_cast<int>(stream)] = total_bytes;
}

bool LockstepClock::simulator_running() const {
  return block_->sim_running.load(std::memory_order_acquire) != 0;
}

}  // namespace kestrel::time

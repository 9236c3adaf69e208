// Lockstep between the simulator and its consumer (kestreld): simulated time advances only as fast
// as the consumer consumes it, so that a seeded flight is the same flight every time and runs
// faster than real time when the machine allows.
//
// The channel is a small shared-memory file (e.g. /dev/shm/kestrel-m100.lockstep) created by the
// simulator (LockstepServer) and opened by the consumer (LockstepClock). Protocol:
//  - The simulator, at each step time t: writes its outgoing device bytes, then publish(t, tx):
//    the simulated time and, per byte stream (N1 serial, sensor), the total bytes written so far.
//    It then waits until the consumer is done up to t (wait_for_consumer(t)) and, before using the
//    consumer's input, reads until it has received the consumer's reported byte totals.
//  - The consumer's Clock is the simulated time. sleep_until_ns(t') declares "I have nothing to do
//    before t'" (done = t' - 1), reporting its own byte totals first, and returns once the
//    simulated time reaches t'. Before acting on device input at time t', the consumer reads its
//    devices until it has received expected_rx_bytes(stream): the bytes that the simulator wrote
//    up to that time (a pty delivers asynchronously, so "no byte yet" is not "no byte sent").
// Either side may go away: the simulator sees a dead consumer (pid check) and stops waiting; the
// consumer sees `sim_running == 0` and its sleeps return false.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "common/time/clock.h"

namespace kestrel::time {

/// Byte streams whose delivery the lockstep accounts for.
enum class LockstepStream : int { kN1Serial = 0, kSensor = 1, kCount = 4 };

/// The shared block (one page). All fields are written by one side only.
struct LockstepBlock {
  static constexpr uint64_t kMagic = 0x4b45535452454c31ULL;  // "KESTREL1"
  static constexpr int kStreams = static_cast<int>(LockstepStream::kCount);
  uint64_t magic;
  // Written by the simulator.
  std::atomic<int64_t> sim_time_ns;
  std::atomic<uint64_t> sim_tx_bytes[kStreams];
  std::atomic<uint32_t> sim_running;
  std::atomic<uint32_t> sim_generation;  // futex word: bumped at every publish
  // Written by the consumer.
  std::atomic<int64_t> consumer_done_ns;
  std::atomic<uint64_t> consumer_tx_bytes[kStreams];
  std::atomic<int32_t> consumer_pid;           // 0 when no consumer is attached
  std::atomic<uint32_t> consumer_generation;   // futex word: bumped at every report
};

/// The simulator's side: creates the file and owns the simulated time.
class LockstepServer {
 public:
  /// Creates (or truncates) the shared file at `path`; throws std::runtime_error on failure.
  LockstepServer(const std::string& path, int64_t start_ns);
  ~LockstepServer();
  LockstepServer(const LockstepServer&) = delete;
  LockstepServer& operator=(const LockstepServer&) = delete;

  /// Publishes the simulated time and the simulator's byte totals per stream.
  void publish(int64_t t_ns, const uint64_t (&tx_bytes)[LockstepBlock::kStreams]);

  enum class WaitResult { kDone, kNoConsumer, kTimeout };
  /// Waits until the consumer is done up to `t_ns`, the consumer is gone, or `wall_timeout_ns` of
  /// host time has passed. kNoConsumer at once if no consumer has ever attached.
  WaitResult wait_for_consumer(int64_t t_ns, int64_t wall_timeout_ns);
  /// Waits until a consumer attaches (or the timeout passes); true when one is attached.
  bool wait_for_attach(int64_t wall_timeout_ns);
  bool consumer_attached() const;
  /// The consumer's reported byte total on a stream (valid after wait_for_consumer returned kDone).
  uint64_t consumer_tx_bytes(LockstepStream stream) const;
  /// Marks the simulation as stopped (the consumer's sleeps return false).
  void stop();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  LockstepBlock* block_ = nullptr;
};

/// The consumer's side: a Clock that reads the simulator's time.
class LockstepClock final : public Clock {
 public:
  /// Opens the simulator's file at `path` (waits up to `wall_timeout_ns` for it to appear) and
  /// attaches as the consumer; throws std::runtime_error naming the path on failure.
  explicit LockstepClock(const std::string& path, int64_t wall_timeout_ns = 5 * kNsPerS);
  ~LockstepClock() override;
  LockstepClock(const LockstepClock&) = delete;
  LockstepClock& operator=(const LockstepClock&) = delete;

  int64_t now_ns() const override;
  /// Declares the consumer done until t_ns - 1, then waits for the simulated time to reach t_ns.
  /// Returns false if the simulator stopped or went silent for 10 s of host time.
  bool sleep_until_ns(int64_t t_ns) override;

  /// Bytes the simulator had written on `stream` as of the current simulated time.
  uint64_t expected_rx_bytes(LockstepStream stream) const;
  /// Reports the consumer's total bytes written on `stream` (sent with the next sleep).
  void report_tx_bytes(LockstepStream stream, uint64_t total_bytes);
  bool simulator_running() const;

 private:
  std::string path_;
  LockstepBlock* block_ = nullptr;
  uint64_t pending_tx_[LockstepBlock::kStreams] = {};
};

}  // namespace kestrel::time

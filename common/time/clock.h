// Time in Kestrel: int64 nanoseconds in one clock domain (../shared/STYLE.md #7).
//
// Every stage asks a Clock for "now"; no stage calls the system clock directly. On the vehicle the
// clock is the wall clock (CLOCK_REALTIME, ns since the Unix epoch, the stamp ROS 2 tools expect);
// against the simulator in lockstep it is the simulator's clock (see lockstep.h).
#pragma once

#include <atomic>
#include <cstdint>

namespace kestrel::time {

inline constexpr int64_t kNsPerS = 1'000'000'000;
inline constexpr int64_t kNsPerMs = 1'000'000;
inline constexpr int64_t kNsPerUs = 1'000;

/// Nanoseconds to seconds, for arithmetic (convert once, at the point of use).
constexpr double to_s(int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }
/// Seconds to nanoseconds, rounded to the nearest nanosecond.
constexpr int64_t from_s(double t_s) {
  return static_cast<int64_t>(t_s * 1e9 + (t_s >= 0.0 ? 0.5 : -0.5));
}

/// A source of "now" in one clock domain.
class Clock {
 public:
  virtual ~Clock() = default;
  /// The current time [ns] in this clock's domain.
  virtual int64_t now_ns() const = 0;
  /// Blocks until now_ns() >= t_ns, or until the clock is shut down. Returns false on shutdown.
  virtual bool sleep_until_ns(int64_t t_ns) = 0;
};

/// The host's wall clock: CLOCK_REALTIME ns since the Unix epoch. Sleeps on CLOCK_REALTIME with
/// absolute deadlines, so a periodic loop does not accumulate drift.
class WallClock final : public Clock {
 public:
  int64_t now_ns() const override;
  bool sleep_until_ns(int64_t t_ns) override;
};

/// A clock that moves only when told: for tests and for the simulator's own time.
/// sleep_until_ns() returns at once with false if the time has not been reached (nothing else
/// will move it from inside the sleeping thread); other threads may advance it.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(int64_t start_ns = 0) : t_ns_(start_ns) {}
  int64_t now_ns() const override { return t_ns_.load(std::memory_order_acquire); }
  bool sleep_until_ns(int64_t t_ns) override;
  void set_ns(int64_t t_ns) { t_ns_.store(t_ns, std::memory_order_release); }
  void advance_ns(int64_t dt_ns) { t_ns_.fetch_add(dt_ns, std::memory_order_acq_rel); }

 private:
  std::atomic<int64_t> t_ns_;
};

/// Monotonic host time [ns] for measuring durations (loop periods, timeouts) only; never a stamp.
int64_t monotonic_ns();

}  // namespace kestrel::time

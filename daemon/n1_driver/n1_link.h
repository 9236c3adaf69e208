// N1Link: the read-tick-write pump between a SerialPort and an N1Driver, with the lockstep byte
// barrier (common/time/lockstep.h). The one place where the driver meets I/O; a separate target
// (kestrel_n1_link) so that kestrel_n1_driver stays pure logic.
//
// Real time (WallClock), e.g. a 400 Hz loop in kestreld's N1 thread:
//   while (running) {
//     port.wait_readable(link.wait_budget_ns(clock.now_ns()));  // at most 2.5 ms
//     if (!link.step(clock.now_ns())) reopen_or_quit();          // false: the port hung up
//   }
// Lockstep (LockstepClock; open the port BEFORE attaching the clock, with flush_on_open = false):
//   for (int64_t t = clock.now_ns(); clock.sleep_until_ns(t += 2'500'000);) link.step(t);
// step() then first reads until the port has received every byte the simulator wrote up to now
// (expected_rx_bytes), so that the driver sees the same bytes at the same simulated time on every
// run, and reports the port's tx total for the simulator's next wait.
#pragma once

#include <cstdint>
#include <vector>

#include "common/time/lockstep.h"
#include "daemon/n1_driver/n1_driver.h"
#include "daemon/serial/serial_port.h"

namespace kestrel::daemon {

struct N1LinkOptions {
  int64_t period_ns = 2'500'000;               // the loop period (400 Hz: the N1's tick)
  // Longest host-time wait for the simulator's bytes in one step [ns]. After it the barrier
  // re-bases (counted): bytes lost before the port was opened must not stall every step.
  int64_t lockstep_rx_timeout_ns = 200'000'000;
  void validate() const;  // throws std::invalid_argument
};

struct N1LinkStats {
  uint64_t steps = 0;
  uint64_t reads = 0;              // read calls that returned bytes
  uint64_t barrier_waits = 0;      // steps that had to wait for the simulator's bytes
  uint64_t barrier_rebases = 0;    // waits that timed out and re-based the byte count
  uint64_t writes_queued = 0;      // driver output that waited in the port's queue
  uint64_t writes_dropped = 0;     // driver output the full port dropped
  uint64_t write_errors = 0;
};

class N1Link {
 public:
  /// `lockstep` may be null (real time). All references must outlive the link.
  N1Link(SerialPort& port, N1Driver& driver, time::LockstepClock* lockstep = nullptr, N1LinkOptions options = {});

  /// One loop iteration at `now_ns`: read (lockstep: until the barrier), feed, tick, write,
  /// report. Never blocks longer than the lockstep barrier timeout. False when the port hung up.
  bool step(int64_t now_ns);
  /// How long a real-time loop may sleep in wait_readable() before the next step [ns].
  int64_t wait_budget_ns(int64_t now_ns) const;

  const N1LinkStats& stats() const { return stats_; }

 private:
  void read_all();

  SerialPort& port_;
  N1Driver& driver_;
  time::LockstepClock* lockstep_;
  N1LinkOptions options_;
  N1LinkStats stats_;
  uint64_t rx_base_ = 0;  // simulator bytes that never reached the port (before it was opened)
  std::vector<uint8_t> buffer_;
};

}  // namespace kestrel::daemon

// N1Link: the daemon's serial pump, against the simulator's N1 emulator over a real pty, in real
// time and in lockstep (common/time/lockstep.h). In lockstep the same run gives the same bytes at
// the same simulated times: two runs are compared setpoint by setpoint.
#include "daemon/n1_driver/n1_link.h"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "common/time/clock.h"
#include "common/time/lockstep.h"
#include "tests/daemon/test_vehicle.h"

namespace kestrel::daemon {
namespace {

using testing::emulator_options;
using testing::TestVehicle;
constexpr int64_t kStepNs = 2'500'000;
constexpr int64_t kMs = 1'000'000;

struct PtyPair {
  int master = -1;
  std::string slave_path;
  PtyPair() {
    int slave = -1;
    char name[256] = {};
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty");
    struct termios tio {};
    ::tcgetattr(slave, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(slave, TCSANOW, &tio);
    ::close(slave);
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
    slave_path = name;
  }
  ~PtyPair() { ::close(master); }
};

struct RunRecord {
  std::vector<int64_t> setpoint_times_ns;  // simulated time at which the emulator applied them
  std::vector<float> setpoint_roll_deg;
  uint64_t broadcasts = 0;
  bool in_control = false;
  N1LinkStats link;
};

// The simulator's side of one lockstep run (thread A) and kestreld's N1 loop (thread B).
RunRecord run_lockstep(int64_t duration_ns, int run_index) {
  const std::string path = "/dev/shm/kestrel-test-n1link-" + std::to_string(::getpid()) + "-" +
                           std::to_string(run_index) + ".lockstep";
  const int64_t start_ns = 1'000'000'000;
  PtyPair pty;
  time::LockstepServer server(path, start_ns);
  time::ManualClock sim_clock(start_ns);
  N1DriverOptions options;
  TestVehicle vehicle(sim_clock);
  sim::N1Emulator emulator(vehicle, emulator_options(options));
  RunRecord record;
  std::atomic<bool> daemon_ok{true};

  std::thread daemon([&] {
    // Port first (no flush: every simulator byte counts), then the lockstep clock.
    SerialOptions so;
    so.path = pty.slave_path;
    so.flush_on_open = false;
    SerialPort port = SerialPort::open(so);
    time::LockstepClock clock(path);
    N1Driver driver(options, clock);
    N1Link link(port, driver, &clock);
    int64_t t = clock.now_ns();
    int step = 0;
    while (clock.sleep_until_ns(t += kStepNs)) {
      if (driver.in_control() && step % 8 == 0) {
        driver.set_attitude_setpoint({0.001 * step, 0.0, 28.4, 0.0});
      }
      ++step;
      if (!link.step(t)) daemon_ok = false;
    }
    record.broadcasts = driver.link_health().broadcasts;
    record.in_control = driver.in_control();
    record.link = link.stats();
  });

  EXPECT_TRUE(server.wait_for_attach(5'000 * kMs));
  // Before the first step: wait until the consumer is done with the start time (its first sleep),
  // so that it read now_ns() == start_ns. Without this the consumer's first step time races with
  // the simulator's first publish and two runs can differ by one step.
  EXPECT_EQ(server.wait_for_consumer(start_ns, 5'000 * kMs), time::LockstepServer::WaitResult::kDone);
  uint64_t sim_tx = 0, sim_rx = 0;
  std::vector<uint8_t> buf(4096);
  uint64_t tx[time::LockstepBlock::kStreams] = {};
  for (int64_t t = start_ns + kStepNs; t <= start_ns + duration_ns; t += kStepNs) {
    sim_clock.set_ns(t);
    // The daemon's bytes up to its last report, all of them, before acting.
    const uint64_t want = server.consumer_tx_bytes(time::LockstepStream::kN1Serial);
    const int64_t give_up = time::monotonic_ns() + 2'000 * kMs;
    while (sim_rx < want && time::monotonic_ns() < give_up) {
      const ssize_t n = ::read(pty.master, buf.data(), buf.size());
      if (n > 0) {
        sim_rx += static_cast<uint64_t>(n);
        emulator.feed(std::span<const uint8_t>(buf.data(), static_cast<size_t>(n)), t);
      }
    }
    EXPECT_EQ(sim_rx, want) << "at t = " << t;
    const std::vector<uint8_t> out = emulator.tick(t);
    if (!out.empty()) {
      EXPECT_EQ(::write(pty.master, out.data(), out.size()), static_cast<ssize_t>(out.size()));
      sim_tx += out.size();
    }
    tx[static_cast<int>(time::LockstepStream::kN1Serial)] = sim_tx;
    server.publish(t, tx);
    if (server.wait_for_consumer(t, 5'000 * kMs) != time::LockstepServer::WaitResult::kDone) {
      ADD_FAILURE() << "consumer did not finish t = " << t;
      break;
    }
  }
  server.stop();
  daemon.join();
  EXPECT_TRUE(daemon_ok.load());
  record.setpoint_times_ns = vehicle.setpoint_times_ns;
  for (const auto& s : vehicle.setpoints) record.setpoint_roll_deg.push_back(s.x);
  ::unlink(path.c_str());
  return record;
}

TEST(N1Link, LockstepRunsAreIdentical) {
  const RunRecord a = run_lockstep(2'000 * kMs, 0);
  const RunRecord b = run_lockstep(2'000 * kMs, 1);
  EXPECT_TRUE(a.in_control);
  // 2 s of 50 Hz broadcasts (the first few before the version reply are not decoded but counted).
  EXPECT_GE(a.broadcasts, 95u);
  EXPECT_GT(a.setpoint_times_ns.size(), 50u);
  EXPECT_EQ(a.link.barrier_rebases, 0u);
  EXPECT_EQ(a.setpoint_times_ns, b.setpoint_times_ns);
  EXPECT_EQ(a.setpoint_roll_deg, b.setpoint_roll_deg);
  EXPECT_EQ(a.broadcasts, b.broadcasts);
  // The stream is exactly 50 Hz in simulated time.
  for (size_t i = 1; i < a.setpoint_times_ns.size(); ++i) {
    EXPECT_EQ(a.setpoint_times_ns[i] - a.setpoint_times_ns[i - 1], 20 * kMs) << i;
  }
}

TEST(N1Link, RealTimePumpReachesControl) {
  PtyPair pty;
  time::WallClock clock;
  N1DriverOptions options;
  TestVehicle vehicle(clock);
  sim::N1Emulator emulator(vehicle, emulator_options(options));
  SerialPort port = SerialPort::open(pty.slave_path);
  N1Driver driver(options, clock);
  N1Link link(port, driver);
  std::vector<uint8_t> buf(4096);
  const int64_t limit = clock.now_ns() + 10'000 * kMs;  // a bound, not a timing assertion
  while (clock.now_ns() < limit && !(driver.in_control() && vehicle.setpoints.size() >= 10)) {
    const ssize_t n = ::read(pty.master, buf.data(), buf.size());
    if (n > 0) emulator.feed(std::span<const uint8_t>(buf.data(), static_cast<size_t>(n)), clock.now_ns());
    const std::vector<uint8_t> out = emulator.tick(clock.now_ns());
    if (!out.empty()) {
      ASSERT_EQ(::write(pty.master, out.data(), out.size()), static_cast<ssize_t>(out.size()));
    }
    if (driver.in_control()) driver.set_attitude_setpoint({0.0, 0.0, 28.4, 0.0});
    port.wait_readable(link.wait_budget_ns(clock.now_ns()));
    ASSERT_TRUE(link.step(clock.now_ns()));
  }
  EXPECT_TRUE(driver.in_control()) << driver.status().text;
  EXPECT_GE(vehicle.setpoints.size(), 10u);
  EXPECT_GT(link.stats().reads, 0u);
  EXPECT_EQ(link.stats().write_errors, 0u);
}

}  // namespace
}  // namespace kestrel::daemon

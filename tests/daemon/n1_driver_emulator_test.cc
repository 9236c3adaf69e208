// The N1 driver against the simulator's N1 emulator (sim/n1_emulator, the real peer of kestrel-sim)
// with a minimal vehicle behind it: first byte-to-byte in memory on a simulated clock, then through
// a real pseudo-terminal with SerialPort on the daemon's side.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <numbers>
#include <vector>

#include "common/time/clock.h"
#include "daemon/n1_driver/n1_driver.h"
#include "daemon/serial/serial_port.h"
#include "sim/n1_emulator/n1_emulator.h"
#include "tests/daemon/test_vehicle.h"

namespace kestrel::daemon {
namespace {

constexpr int64_t kStepNs = 2'500'000;
constexpr int64_t kMs = 1'000'000;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

using testing::emulator_options;
using testing::TestVehicle;

TEST(N1DriverWithEmulator, HandshakeStreamAuthorityAndTasksInMemory) {
  time::ManualClock clock(5'000 * kMs);
  N1DriverOptions options;
  TestVehicle vehicle(clock);
  sim::N1Emulator emulator(vehicle, emulator_options(options));
  N1Driver driver(options, clock);
  auto step = [&] {
    clock.advance_ns(kStepNs);
    const int64_t now = clock.now_ns();
    const std::vector<uint8_t> from_n1 = emulator.tick(now);
    driver.on_bytes(from_n1);
    const std::vector<uint8_t> to_n1 = driver.tick(now);
    emulator.feed(to_n1, now);
  };
  auto run_until = [&](auto pred, int64_t limit_ns) {
    for (int64_t t = 0; t < limit_ns && !pred(); t += kStepNs) step();
    return pred();
  };
  auto in_control = [&] { return driver.link_state() == LinkState::kStreaming && driver.in_control(); };

  ASSERT_TRUE(run_until(in_control, 2'000 * kMs)) << driver.status().text;
  EXPECT_TRUE(emulator.activated());
  EXPECT_TRUE(vehicle.in_control);
  EXPECT_EQ(driver.status().version_name, "SDK-v1.0 BETA M100-03.01.10.00");

  // One second of telemetry and setpoints at 50 Hz.
  AttitudeThrustSetpoint sp{5.0 * kRadPerDeg, 3.0 * kRadPerDeg, 28.4, 0.0};
  for (int i = 0; i < 400; ++i) {
    if (i % 8 == 0) driver.set_attitude_setpoint(sp);
    step();
  }
  EXPECT_NEAR(driver.link_health().broadcast_rate_hz, 50.0, 1.0);
  EXPECT_DOUBLE_EQ(driver.link_health().setpoint_rate_hz, 50.0);
  EXPECT_EQ(driver.link_health().broadcast_gaps, 0u);
  EXPECT_EQ(driver.link_health().crc16_errors + driver.link_health().crc32_errors, 0u);
  ASSERT_GE(vehicle.setpoints.size(), 49u);
  EXPECT_EQ(vehicle.setpoints.back().flag, 0x2A);
  EXPECT_FLOAT_EQ(vehicle.setpoints.back().x, 5.0f);
  EXPECT_FLOAT_EQ(vehicle.setpoints.back().y, -3.0f);
  EXPECT_NEAR(vehicle.setpoints.back().z, 8.945 + 0.7389 * 28.4, 1e-4);
  const N1Telemetry& t = driver.telemetry();
  EXPECT_EQ(t.battery_pct, 93);
  EXPECT_EQ(t.control_device, 2);
  EXPECT_TRUE(t.v_w_mps.isApprox(Eigen::Vector3d(0.5, 0.0, 0.1), 1e-6));

  // Take-off task: started.
  std::vector<TaskResult> results;
  ASSERT_TRUE(driver.request_task(N1Task::kTakeOff, [&](const TaskResult& r) { results.push_back(r); }));
  ASSERT_TRUE(run_until([&] { return !results.empty(); }, 500 * kMs));
  EXPECT_EQ(results[0].outcome, TaskOutcome::kStarted);
  ASSERT_EQ(vehicle.tasks.size(), 1u);

  // The pilot flips to P: lost; setpoints no longer reach the vehicle. Back to F: reacquired.
  vehicle.mode_f = false;
  ASSERT_TRUE(run_until([&] { return driver.authority_state() == AuthorityState::kLost; }, 500 * kMs))
      << driver.status().text;
  const size_t applied = vehicle.setpoints.size();
  for (int i = 0; i < 200; ++i) {
    if (i % 8 == 0) driver.set_attitude_setpoint(sp);
    step();
  }
  EXPECT_EQ(vehicle.setpoints.size(), applied);
  vehicle.mode_f = true;
  ASSERT_TRUE(run_until(in_control, 1'000 * kMs)) << driver.status().text;
  EXPECT_EQ(emulator.counters().setpoints_invalid, 0u);
  EXPECT_EQ(emulator.counters().decoder.crc16_errors + emulator.counters().decoder.crc32_errors, 0u);
}

TEST(N1DriverWithEmulator, OverARealPseudoTerminal) {
  int master = -1, slave = -1;
  char name[256] = {};
  ASSERT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  struct termios tio {};
  ::tcgetattr(slave, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(slave, TCSANOW, &tio);
  ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);

  time::WallClock clock;
  N1DriverOptions options;
  TestVehicle vehicle(clock);
  sim::N1Emulator emulator(vehicle, emulator_options(options));
  SerialPort port = SerialPort::open(name);
  ::close(slave);  // the port holds its own descriptor
  N1Driver driver(options, clock);

  std::vector<uint8_t> buf(4096);
  uint64_t emulator_tx = 0;
  auto loop_once = [&] {
    // Simulator side (master): read what the daemon wrote, answer.
    const int64_t now = clock.now_ns();
    while (true) {
      const ssize_t n = ::read(master, buf.data(), buf.size());
      if (n <= 0) break;
      emulator.feed(std::span<const uint8_t>(buf.data(), static_cast<size_t>(n)), now);
    }
    const std::vector<uint8_t> out = emulator.tick(now);
    if (!out.empty()) {
      ASSERT_EQ(::write(master, out.data(), out.size()), static_cast<ssize_t>(out.size()));
      emulator_tx += out.size();
    }
    // Daemon side: the read loop of kestreld.
    port.wait_readable(kStepNs);
    const size_t n = port.read_available(buf);
    if (n > 0) driver.on_bytes(std::span<const uint8_t>(buf.data(), n));
    const std::vector<uint8_t> to_n1 = driver.tick(clock.now_ns());
    if (!to_n1.empty()) {
      ASSERT_NE(port.write_all(to_n1), WriteResult::kError) << port.last_error();
    }
  };
  // Bounded by wall time only so that a broken link fails instead of hanging.
  const int64_t limit_ns = clock.now_ns() + 10'000 * kMs;
  while (clock.now_ns() < limit_ns && !(driver.in_control() && vehicle.setpoints.size() >= 25)) {
    if (driver.in_control()) driver.set_attitude_setpoint({0.0, 0.0, 28.4, 0.0});
    loop_once();
  }
  EXPECT_TRUE(driver.in_control()) << driver.status().text;
  EXPECT_GE(vehicle.setpoints.size(), 25u);
  EXPECT_EQ(driver.link_health().crc16_errors + driver.link_health().crc32_errors, 0u);
  // The port's byte totals are what the driver consumed and produced (the lockstep's counters).
  EXPECT_EQ(port.rx_bytes_total(), driver.link_health().rx_bytes);
  EXPECT_EQ(port.tx_bytes_total(), driver.link_health().tx_bytes);
  EXPECT_LE(port.rx_bytes_total(), emulator_tx);
  ::close(master);
}

}  // namespace
}  // namespace kestrel::daemon

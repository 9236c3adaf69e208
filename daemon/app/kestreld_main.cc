// kestreld: the onboard daemon. Opens the N1 serial link, runs the driver and the supervisor in
// one control loop, and bridges telemetry and commands to DDS. The same program flies the vehicle
// and the simulator: only the device path (and, for the simulator, an optional lockstep clock)
// differ.
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/msgs/topics.h"
#include "common/time/clock.h"
#include "common/time/lockstep.h"
#include "daemon/app/dds_bridge.h"
#include "daemon/n1_driver/n1_driver.h"
#include "daemon/n1_driver/n1_driver_options.h"
#include "daemon/serial/serial_port.h"
#include "daemon/supervisor/supervisor.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

using kestrel::time::kNsPerMs;
using kestrel::time::kNsPerS;

constexpr int64_t kStatusPeriodNs = 500 * kNsPerMs;   // status and link health at 2 Hz
constexpr int64_t kBarrierTimeoutNs = 2 * kNsPerS;    // lockstep: wait for the sim's bytes

struct Args {
  std::string n1_port;
  std::string vehicle{kestrel::msgs::kDefaultVehicle};
  std::string lockstep;
  std::string n1_config;
  int baud = 921600;
};

// Reads everything the port has into the driver.
void drain(kestrel::daemon::SerialPort& port, kestrel::daemon::N1Driver& driver) {
  uint8_t buffer[4096];
  while (true) {
    const size_t n = port.read_available(buffer);
    if (n == 0) return;
    driver.on_bytes({buffer, n});
  }
}

int run(const Args& args) {
  using namespace kestrel;
  if (auto err = dds::vehicle_name_error(args.vehicle)) {
    std::fprintf(stderr, "kestreld: --vehicle %s: %s\n", args.vehicle.c_str(), err->c_str());
    return 2;
  }
  daemon::N1DriverOptions n1_options;
  if (!args.n1_config.empty()) n1_options = daemon::load_n1_driver_options(args.n1_config);

  // The port opens first: in lockstep the simulator starts writing as soon as the clock attaches,
  // and those bytes are counted by the lockstep barrier, so the port must not flush them.
  daemon::SerialOptions serial_options;
  serial_options.path = args.n1_port;
  serial_options.baud = args.baud;
  serial_options.flush_on_open = args.lockstep.empty();
  daemon::SerialPort port = daemon::SerialPort::open(serial_options);

  std::unique_ptr<time::Clock> clock;
  time::LockstepClock* lockstep = nullptr;
  if (!args.lockstep.empty()) {
    auto ls = std::make_unique<time::LockstepClock>(args.lockstep);
    lockstep = ls.get();
    clock = std::move(ls);
  } else {
    clock = std::make_unique<time::WallClock>();
  }
  daemon::N1Driver driver(n1_options, *clock);
  daemon::Supervisor supervisor(daemon::SupervisorOptions{}, driver);
  dds::Participant participant;
  daemon::DdsBridge bridge(participant, args.vehicle);

  std::fprintf(stderr, "kestreld: vehicle %s, N1 on %s at %d baud, clock %s\n",
               args.vehicle.c_str(), args.n1_port.c_str(), args.baud,
               lockstep ? ("lockstep " + args.lockstep).c_str() : "wall");

  const int64_t start_ns = clock->now_ns();
  int64_t next_status_ns = start_ns;
  uint64_t published_sequence = 0;
  daemon::DaemonHealth health;
  health.port = args.n1_port;

  while (!g_stop) {
    int64_t now = clock->now_ns();
    int64_t deadline = std::min(driver.next_deadline_ns(), next_status_ns);
    if (lockstep) {
      if (deadline <= now) deadline = now + 1;
      lockstep->report_tx_bytes(time::LockstepStream::kN1Serial, port.tx_bytes_total());
      if (!lockstep->sleep_until_ns(deadline)) {
        std::fprintf(stderr, "kestreld: the simulator stopped; exiting\n");
        break;
      }
      // The simulator's bytes up to now are on their way through the pty: wait for all of them.
      const uint64_t expected = lockstep->expected_rx_bytes(time::LockstepStream::kN1Serial);
      const int64_t give_up = time::monotonic_ns() + kBarrierTimeoutNs;
      drain(port, driver);
      while (port.rx_bytes_total() < expected && time::monotonic_ns() < give_up) {
        port.wait_readable(kNsPerMs);
        drain(port, driver);
      }
    } else {
      if (deadline > now) port.wait_readable(deadline - now);
      drain(port, driver);
    }
    if (port.hung_up()) {
      std::fprintf(stderr, "kestreld: %s hung up: %s\n", args.n1_port.c_str(),
                   port.last_error().c_str());
      break;
    }
    now = clock->now_ns();

    for (const auto& request : bridge.take_commands()) supervisor.submit(request, now);
    supervisor.step(now);
    for (const auto& reply : supervisor.take_replies()) {
      std::fprintf(stderr, "kestreld: command %llu %s from %s: %s%s%s\n",
                   static_cast<unsigned long long>(reply.request_id),
                   daemon::command_kind_name(reply.kind), reply.source.c_str(),
                   daemon::command_state_name(reply.state), reply.reason.empty() ? "" : ": ",
                   reply.reason.c_str());
      bridge.publish_reply(reply);
    }

    const std::vector<uint8_t> out = driver.tick(now);
    if (!out.empty()) port.write_all(out);

    const daemon::N1Telemetry& telemetry = driver.telemetry();
    if (telemetry.sequence != published_sequence) {
      published_sequence = telemetry.sequence;
      bridge.publish_broadcast(telemetry, telemetry.stamp_ns);
    }
    if (now >= next_status_ns) {
      next_status_ns = now + kStatusPeriodNs;
      health.uptime_ns = now - start_ns;
      health.controller_state = supervisor.controller_state();
      bridge.publish_status(driver, health, now);
    }
  }
  port.flush(100 * kNsPerMs);
  std::fprintf(stderr, "kestreld: stopped\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"kestreld: the Kestrel onboard daemon (N1 link, supervisor, DDS bridge)"};
  Args args;
  app.add_option("--n1-port", args.n1_port, "Serial device of the N1 autopilot (tty or pty)")
      ->required();
  app.add_option("--vehicle", args.vehicle, "Vehicle name: the DDS namespace rt/<vehicle>/...")
      ->capture_default_str();
  app.add_option("--lockstep", args.lockstep,
                 "Run on the simulator's clock from this lockstep channel (kestrel-sim --lockstep)");
  app.add_option("--n1-config", args.n1_config, "N1 driver options (YAML, e.g. config/n1_driver.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--baud", args.baud, "Serial baud rate")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  try {
    return run(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kestreld: %s\n", e.what());
    return 1;
  }
}

// kestrel-sim: the simulated Matrice 100 and its N1 autopilot on a pseudo-terminal.
//
// Composes SimVehicle (physics and N1 flight controller, 400 Hz), N1Emulator (the serial
// protocol), PtyLink (the "UART"), an optional ControlServer (the simulator's own commands) and
// either the wall clock (real time x R) or the lockstep channel (common/time/lockstep.h). With
// zr300.enabled the simulated ZR300 (sim/zr300) serves its raw streams on a Unix socket, its bytes
// accounted in lockstep; --export-euroc writes a scenario as an ASL/EuRoC folder instead.
#include <signal.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "common/time/clock.h"
#include "common/time/lockstep.h"
#include "sim/app/control_commands.h"
#include "sim/app/control_server.h"
#include "sim/app/pty_link.h"
#include "sim/faults/fault_injector.h"
#include "sim/pilot/pilot.h"
#include "sim/n1_emulator/n1_emulator.h"
#include "sim/truth/truth_of_vehicle.h"
#include "sim/vehicle/scenario.h"
#include "sim/vehicle/vehicle.h"
#include "sim/zr300/euroc_export.h"
#include "sim/zr300/texture_loader.h"
#include "sim/zr300/zr300_service.h"

namespace {

using namespace kestrel;
using kestrel::time::LockstepServer;

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

constexpr int kControlServiceTicks = 4;           // service the control socket at 100 Hz
constexpr int64_t kWaitSliceNs = 200 * time::kNsPerMs;  // lockstep waits in slices (signals, control)
constexpr int kLockstepReadTimeoutMs = 2000;      // consumer's reported bytes must arrive by then
constexpr int kLockstepWriteTimeoutMs = 2000;
constexpr int64_t kRtfWindowNs = time::kNsPerS;

struct Options {
  std::string scenario;
  std::optional<uint64_t> seed;
  std::string pty_link;
  std::string lockstep;
  std::string vehicle = "m100";
  double duration_s = 0.0;
  double realtime_factor = 1.0;
  double lockstep_max_speed = 0.0;  // lockstep: at most this many simulated seconds per second (0: no cap)
  std::string control;  // empty: /tmp/kestrel-<vehicle>-sim.sock; "none": no control socket
  bool json = false;
  std::string truth;  // ground-truth page; empty: /dev/shm/kestrel-<vehicle>-truth; "none": none
  std::string zr300_socket;  // empty: /tmp/kestrel-<vehicle>-zr300.sock; "none": no ZR300
  std::string export_euroc;  // a folder: write the scenario as an ASL/EuRoC dataset and exit
  std::string faults;        // a fault file (sim/faults/fault.h); empty: none (commands still work)
  int nice = 0;              // added to the scheduling niceness before any thread starts
};

void install_signals() {
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

nlohmann::json zr300_stats_json(const sim::zr300::Zr300Service* zr300) {
  if (zr300 == nullptr) return nullptr;
  const auto& d = zr300->device().stats();
  const auto& n = zr300->server().stats();
  return {{"frames", d.frames_captured}, {"rendered", d.frames_rendered}, {"gyro", d.gyro_samples},
          {"accel", d.accel_samples}, {"clients", n.clients_accepted}, {"bytes_written", n.bytes_written},
          {"dropped_images", n.dropped_images}, {"dropped_motion", n.dropped_motion + n.dropped_sync}};
}

int run_export(const Options& opt, const sim::Scenario& scenario) {
  const int64_t wall0 = time::monotonic_ns();
  const auto texture = sim::zr300::make_ground_texture(scenario.zr300);
  const sim::zr300::ExportSummary s =
      sim::zr300::export_euroc(scenario, opt.export_euroc, opt.duration_s, *texture, &std::cerr);
  const double wall_s = time::to_s(time::monotonic_ns() - wall0);
  if (opt.json) {
    std::cout << nlohmann::json{{"event", "exported"}, {"dir", opt.export_euroc}, {"scenario", scenario.name},
                                {"seed", scenario.seed}, {"images", s.images}, {"imu_rows", s.imu_rows},
                                {"ground_truth_rows", s.ground_truth_rows}, {"sim_time_s", s.duration_s},
                                {"wall_time_s", wall_s}}
                     .dump()
              << std::endl;
  } else {
    std::cout << "kestrel-sim: exported " << s.duration_s << " s of scenario " << scenario.name << " (seed "
              << scenario.seed << ") to " << opt.export_euroc << ": " << s.images << " images, " << s.imu_rows
              << " IMU rows, " << s.ground_truth_rows << " ground-truth rows in " << wall_s << " s" << std::endl;
  }
  return 0;
}

int run(const Options& opt) {
  sim::Scenario scenario = opt.scenario.empty() ? sim::Scenario{} : sim::load_scenario(opt.scenario);
  if (opt.seed) scenario.seed = *opt.seed;
  if (!opt.export_euroc.empty()) return run_export(opt, scenario);
  const bool lockstep = !opt.lockstep.empty();
  // Simulated time starts at the wall time of the start (whole ms), so stamps look like the
  // vehicle's; the physics does not depend on it.
  const int64_t start_ns = time::WallClock().now_ns() / time::kNsPerMs * time::kNsPerMs;

  sim::SimVehicle vehicle(scenario, start_ns);
  sim::N1Emulator emulator(vehicle, sim::N1EmulatorOptions{});
  sim::FaultInjector faults(opt.faults.empty() ? sim::FaultScenario{} : sim::load_fault_scenario(opt.faults), start_ns);
  // Ground truth for `kestreld --odometry sim-truth` and tests (sim/truth/truth_page.h).
  std::unique_ptr<sim::TruthWriter> truth;
  if (opt.truth != "none") {
    truth = std::make_unique<sim::TruthWriter>(opt.truth.empty() ? sim::default_truth_path(opt.vehicle) : opt.truth);
    truth->write(sim::truth_sample(vehicle));
  }
  const std::string link = opt.pty_link.empty() ? "/tmp/kestrel-" + opt.vehicle + "-n1" : opt.pty_link;
  sim::PtyLink pty(link);
  std::unique_ptr<sim::ControlServer> control;
  const std::string control_path = opt.control.empty() ? "/tmp/kestrel-" + opt.vehicle + "-sim.sock"
                                   : opt.control == "none"  ? ""
                                                            : opt.control;
  if (!control_path.empty()) control = std::make_unique<sim::ControlServer>(control_path);
  std::unique_ptr<LockstepServer> server;
  if (lockstep) server = std::make_unique<LockstepServer>(opt.lockstep, start_ns);
  // The ZR300: its raw streams on a socket; the body's motion from the physics or a script.
  const std::string zr300_path = !scenario.zr300.enabled || opt.zr300_socket == "none" ? ""
                                 : opt.zr300_socket.empty() ? vi::default_socket_path(opt.vehicle)
                                                            : opt.zr300_socket;
  std::unique_ptr<sim::zr300::GroundTexture> texture;
  std::unique_ptr<sim::zr300::ScriptedMotion> scripted;
  std::unique_ptr<sim::zr300::Zr300Service> zr300;
  if (scenario.motion.scripted()) {
    // The whole vehicle follows the script (telemetry, truth, ZR300), not only the camera.
    scripted = std::make_unique<sim::zr300::ScriptedMotion>(sim::zr300::ScriptedMotion::from_mission_file(
        scenario.motion.mission, start_ns, scenario.motion.start_hold_s, scenario.motion.end_hold_s,
        scenario.vehicle.gravity_mps2));
    vehicle.set_kinematic_script([motion = scripted.get()](int64_t t_ns) {
      const sim::zr300::BodyState b = motion->state_at(t_ns);
      return sim::KinematicSample{b.p_w_b_m, b.v_w_b_mps, b.a_w_b_mps2, b.q_w_b, b.w_b_radps};
    });
  }
  if (!zr300_path.empty()) {
    texture = sim::zr300::make_ground_texture(scenario.zr300);
    zr300 = std::make_unique<sim::zr300::Zr300Service>(scenario, start_ns, *texture, zr300_path, scripted.get());
    zr300->set_filter(&faults);
  }

  sim::SimPilot pilot;  // the remote's simulated pilot (control socket: pilot excite)
  sim::SimRunInfo info;
  info.vehicle = opt.vehicle;
  info.pty_path = pty.slave_path();
  info.link_path = link;
  info.clock = lockstep ? "lockstep" : "realtime";
  info.lockstep_path = opt.lockstep;
  auto handler = [&](const std::string& line) {
    if (line.rfind("pilot", 0) == 0) return sim::handle_pilot_command(line, pilot, vehicle.truth());
    if (line.rfind("fault", 0) == 0) {
      return sim::handle_fault_command(line, faults, time::to_s(vehicle.now_ns() - start_ns));
    }
    return sim::handle_control_command(line, vehicle, &emulator, info);
  };
  auto service_control = [&] {
    if (control) control->service(handler);
  };

  char factor[32];
  std::snprintf(factor, sizeof factor, "%g", opt.realtime_factor);
  const std::string mode = lockstep ? "lockstep on " + opt.lockstep
                           : opt.realtime_factor > 0.0 ? std::string("real time x") + factor
                                                       : std::string("as fast as possible");
  if (opt.json) {
    std::cout << nlohmann::json{{"event", "started"}, {"vehicle", opt.vehicle}, {"pty", pty.slave_path()},
                                {"pty_link", link}, {"clock", info.clock}, {"lockstep", opt.lockstep},
                                {"realtime_factor", opt.realtime_factor}, {"control", control_path},
                                {"scenario", scenario.name}, {"seed", scenario.seed}, {"zr300", zr300_path}}
                     .dump()
              << std::endl;
  } else {
    std::cout << "kestrel-sim: vehicle " << opt.vehicle << ", N1 on " << link << " -> "
              << pty.slave_path() << " (921600 8N1), " << mode << ", scenario " << scenario.name
              << ", seed " << scenario.seed
              << (control_path.empty() ? "" : ", control socket " + control_path)
              << (zr300_path.empty() ? "" : ", ZR300 on " + zr300_path) << std::endl;
  }

  auto wait_for_consumer_attach = [&]() -> bool {
    std::cerr << "kestrel-sim: waiting for a lockstep consumer on " << opt.lockstep
              << " (start kestreld with --lockstep " << opt.lockstep << ")" << std::endl;
    while (!g_stop && !info.stop_requested) {
      if (server->wait_for_attach(kWaitSliceNs)) {
        std::cerr << "kestrel-sim: consumer attached" << std::endl;
        return true;
      }
      service_control();
    }
    return false;
  };
  if (lockstep && !wait_for_consumer_attach()) return 0;
  // Nothing is written before the consumer's first sleep: it attaches before it opens the serial
  // port (and may flush it on open), so bytes of an earlier step could be lost to its accounting.
  if (lockstep) {
    while (!g_stop && !info.stop_requested &&
           server->wait_for_consumer(start_ns, kWaitSliceNs) == LockstepServer::WaitResult::kTimeout) {
      service_control();
    }
  }

  uint64_t tx[time::LockstepBlock::kStreams] = {};
  uint64_t rx_total = 0;
  uint64_t dropped_tx = 0;
  std::string rx;
  const int64_t wall0 = time::monotonic_ns();
  int64_t rtf_wall0 = wall0, rtf_sim0 = vehicle.now_ns();
  const int64_t end_ns = opt.duration_s > 0.0 ? start_ns + time::from_s(opt.duration_s) : INT64_MAX;

  while (!g_stop && !info.stop_requested && vehicle.now_ns() < end_ns) {
    pilot.step(vehicle);
    for (const std::string& note : pilot.take_notes()) std::cerr << "kestrel-sim: " << note << std::endl;
    vehicle.step();
    faults.step(vehicle.now_ns(), vehicle);
    for (const std::string& note : faults.take_notes()) std::cerr << "kestrel-sim: " << note << std::endl;
    if (truth && !faults.truth_frozen()) truth->write(sim::truth_sample(vehicle));
    const int64_t t = vehicle.now_ns();
    std::vector<uint8_t> out = emulator.tick(t);
    faults.filter_to_daemon(out);
    if (!out.empty()) {
      const size_t n = lockstep ? pty.write_all(out, kLockstepWriteTimeoutMs) : pty.write_some(out);
      tx[static_cast<int>(time::LockstepStream::kN1Serial)] += n;
      dropped_tx += out.size() - n;
    }
    if (zr300) {
      zr300->step(t, vehicle.truth());
      tx[static_cast<int>(time::LockstepStream::kSensor)] = zr300->lockstep_tx_bytes();
    }
    rx.clear();
    if (lockstep) {
      server->publish(t, tx);
      while (true) {
        const auto r = server->wait_for_consumer(t, kWaitSliceNs);
        if (r == LockstepServer::WaitResult::kDone) break;
        if (g_stop || info.stop_requested) break;
        if (r == LockstepServer::WaitResult::kNoConsumer) {
          std::cerr << "kestrel-sim: the lockstep consumer went away" << std::endl;
          if (!wait_for_consumer_attach()) break;
          // A new consumer (a restarted kestreld) counts its serial bytes from zero.
          tx[static_cast<int>(time::LockstepStream::kN1Serial)] = 0;
          rx_total = 0;
        }
        service_control();
      }
      const uint64_t expected = server->consumer_tx_bytes(time::LockstepStream::kN1Serial);
      const int64_t read_deadline = time::monotonic_ns() + kLockstepReadTimeoutMs * time::kNsPerMs;
      rx_total += pty.read_available(rx);
      while (rx_total < expected && time::monotonic_ns() < read_deadline && !g_stop) {
        pty.wait_readable(10);
        rx_total += pty.read_available(rx);
      }
      if (rx_total < expected) {
        std::cerr << "kestrel-sim: " << expected - rx_total
                  << " bytes reported by the consumer did not arrive; going on" << std::endl;
        rx_total = expected;
      }
      if (opt.lockstep_max_speed > 0.0) {
        // Lockstep still decides what happens; this only caps how fast, so that an observer
        // outside the lockstep (a test, a person) can follow the flight.
        const int64_t due = wall0 + static_cast<int64_t>(static_cast<double>(t - start_ns) /
                                                         opt.lockstep_max_speed);
        const int64_t left_ns = due - time::monotonic_ns();
        if (left_ns > 0) {
          timespec ts{static_cast<time_t>(left_ns / time::kNsPerS), static_cast<long>(left_ns % time::kNsPerS)};
          nanosleep(&ts, nullptr);
        }
      }
    } else if (opt.realtime_factor > 0.0) {
      const int64_t due = wall0 + static_cast<int64_t>(static_cast<double>(t - start_ns) /
                                                       opt.realtime_factor);
      const int64_t left_ns = due - time::monotonic_ns();
      if (left_ns > 0) {
        timespec ts{static_cast<time_t>(left_ns / time::kNsPerS), static_cast<long>(left_ns % time::kNsPerS)};
        nanosleep(&ts, nullptr);
      }
      rx_total += pty.read_available(rx);
    } else {
      rx_total += pty.read_available(rx);
    }
    faults.filter_from_daemon(rx);
    if (!rx.empty()) {
      emulator.feed(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(rx.data()), rx.size()), t);
    }
    if (vehicle.tick() % kControlServiceTicks == 0) {
      const int64_t wall = time::monotonic_ns();
      if (wall - rtf_wall0 >= kRtfWindowNs) {
        info.real_time_factor = static_cast<double>(t - rtf_sim0) / static_cast<double>(wall - rtf_wall0);
        rtf_wall0 = wall;
        rtf_sim0 = t;
      }
      service_control();
    }
  }
  if (server) server->stop();
  const double sim_s = time::to_s(vehicle.now_ns() - start_ns);
  const double wall_s = time::to_s(time::monotonic_ns() - wall0);
  if (opt.json) {
    std::cout << nlohmann::json{{"event", "stopped"}, {"sim_time_s", sim_s}, {"wall_time_s", wall_s},
                                {"real_time_factor", wall_s > 0 ? sim_s / wall_s : 0.0},
                                {"rx_bytes", rx_total}, {"tx_bytes", tx[0]}, {"tx_dropped", dropped_tx},
                                {"zr300", zr300_stats_json(zr300.get())}}
                     .dump()
              << std::endl;
  } else {
    std::cout << "kestrel-sim: stopped after " << sim_s << " s simulated in " << wall_s
              << " s (real-time factor " << (wall_s > 0 ? sim_s / wall_s : 0.0) << "), " << rx_total
              << " bytes in, " << tx[0] << " out, " << dropped_tx << " dropped" << std::endl;
    if (zr300) {
      const auto& d = zr300->device().stats();
      const auto& n = zr300->server().stats();
      std::cout << "kestrel-sim: ZR300: " << d.frames_captured << " frames (" << d.frames_rendered
                << " rendered), " << d.gyro_samples << " gyro, " << d.accel_samples << " accel; socket: "
                << n.clients_accepted << " clients, " << n.bytes_written << " bytes written, dropped "
                << n.dropped_images << " images, " << n.dropped_motion + n.dropped_sync << " motion/sync"
                << std::endl;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{"kestrel-sim: the simulated Matrice 100 with its N1 autopilot on a pseudo-terminal"};
  app.add_option("--scenario", opt.scenario, "Scenario file (YAML, see sim/scenarios/README.md)")
      ->check(CLI::ExistingFile);
  app.add_option("--seed", opt.seed, "Seed (overrides the scenario's)");
  app.add_option("--pty-link", opt.pty_link, "Symlink to the pty slave (default /tmp/kestrel-<vehicle>-n1)");
  app.add_option("--lockstep", opt.lockstep, "Run in lockstep with a consumer on this shared file");
  app.add_option("--vehicle", opt.vehicle, "Vehicle name")->default_str("m100");
  app.add_option("--duration", opt.duration_s, "Stop after this many simulated seconds (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--realtime-factor", opt.realtime_factor,
                 "Simulated seconds per wall second in real-time mode (0: as fast as possible)")
      ->check(CLI::NonNegativeNumber)
      ->default_str("1");
  app.add_option("--lockstep-max-speed", opt.lockstep_max_speed,
                 "In lockstep, at most this many simulated seconds per wall second (0: no cap)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--control", opt.control,
                 "UNIX socket for the simulator's commands (status, mode, wind, rc); default "
                 "/tmp/kestrel-<vehicle>-sim.sock, 'none' for no socket");
  app.add_flag("--json", opt.json, "Print the start and stop lines as JSON");
  app.add_option("--truth", opt.truth,
                 "Ground-truth page (shared memory) written every step; default "
                 "/dev/shm/kestrel-<vehicle>-truth, 'none' for none");
  app.add_option("--zr300-socket", opt.zr300_socket,
                 "UNIX socket for the ZR300 raw streams when the scenario enables it; default "
                 "/tmp/kestrel-<vehicle>-zr300.sock, 'none' for no ZR300");
  app.add_option("--export-euroc", opt.export_euroc,
                 "Write the scenario as an ASL/EuRoC folder here (as fast as possible, no pty) and exit; "
                 "--duration 0: a scripted motion's length, else 60 s");
  app.add_option("--faults", opt.faults,
                 "Fault file: faults injected at simulated times (sim/faults/fault.h; more on the control "
                 "socket: fault KIND key=value ...)")
      ->check(CLI::ExistingFile);
  app.add_option("--nice", opt.nice,
                 "Lower the simulator's CPU priority by this much (0-19; the stand-in hardware should "
                 "not take the CPU from the daemon it serves when both share a machine)")
      ->check(CLI::Range(0, 19));
  CLI11_PARSE(app, argc, argv);
  if (opt.nice > 0) {
    // The calling thread only (Linux); every thread the simulator starts afterwards inherits it.
    errno = 0;
    const int now = getpriority(PRIO_PROCESS, 0);
    if (errno == 0 && setpriority(PRIO_PROCESS, 0, now + opt.nice) != 0) {
      std::cerr << "kestrel-sim: --nice " << opt.nice << ": " << std::strerror(errno) << std::endl;
    }
  }
  install_signals();
  try {
    return run(opt);
  } catch (const std::exception& e) {
    std::cerr << "kestrel-sim: " << e.what() << std::endl;
    return 1;
  }
}

// kestrel: the terminal ground station. Thin: parses the command line and calls kestrel_gcs_client.
//   kestrel status | sim | takeoff | land | hold | goto | demo   (each with --help and --json)
//   kestrel record OUT.mcap | log recover IN OUT | log info FILE
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <optional>
#include <string>
#include <thread>

#include "common/dds/error.h"
#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/log/mcap_reader.h"
#include "common/msgs/topics.h"
#include "gcs/client/command.h"
#include "gcs/client/campaign.h"
#include "gcs/client/demo.h"
#include "gcs/client/flight_campaign.h"
#include "gcs/client/exit_codes.h"
#include "gcs/client/interrupt.h"
#include "gcs/calib_cli/calib_cli.h"
#include "gcs/client/mission_cli.h"
#include "gcs/client/mission_transfer.h"
#include "gcs/client/names.h"
#include "gcs/client/pair_cli.h"
#include "gcs/client/sim_fleet.h"
#include "gcs/client/sim_runner.h"
#include "gcs/client/preflight.h"
#include "gcs/client/status.h"
#include "gcs/recorder/log_info.h"
#include "common/recorder/recorder.h"
#include "gcs/review/review_cli.h"
#include "gcs/watch/watch_cli.h"

namespace {

using namespace kestrel;
using namespace kestrel::gcs;

constexpr std::int64_t kNsPerS = 1'000'000'000;

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int usage_error(const std::string& what) {
  std::fprintf(stderr, "kestrel: %s\n", what.c_str());
  return kExitUsage;
}

// Validates the vehicle name as a usage error.
std::optional<int> check_vehicle(const std::string& vehicle) {
  if (auto e = dds::vehicle_name_error(vehicle)) return usage_error(*e);
  return std::nullopt;
}

// ---------------------------------------------------------------- status
struct StatusArgs {
  std::string vehicle;
  double timeout_s = 3.0;
  bool json = false;
  bool watch = false;
};

int cmd_status(const StatusArgs& a) {
  if (!a.vehicle.empty()) {
    if (auto rc = check_vehicle(a.vehicle)) return *rc;
  }
  if (!(a.timeout_s >= 0)) return usage_error("--timeout must be >= 0");
  dds::Participant participant;
  StatusMonitor monitor(participant, a.vehicle);
  const double start = steady_s();
  // Without --watch: return once every vehicle found has reported, and discovery has been quiet for
  // this long (so that a second vehicle is not missed), or at the timeout.
  constexpr double kSettleS = 0.5;
  double last_news = start;
  std::size_t known = 0;
  for (;;) {
    const auto changed = monitor.poll(20'000'000);
    if (monitor.vehicles().size() != known) {
      known = monitor.vehicles().size();
      last_news = steady_s();
    }
    if (a.watch) {
      if (a.json) {
        for (const std::string& v : changed) {
          const VehicleView& view = monitor.vehicles().at(v);
          if (view.status) std::cout << to_json(view).dump() << std::endl;
        }
      } else if (!changed.empty()) {
        std::cout << "\033[2J\033[H" << format_table(monitor.vehicles()) << std::flush;
      }
      if (interrupted()) return monitor.vehicles().empty() ? kExitTimeout : kExitOk;
      if (a.timeout_s > 0 && steady_s() - start > a.timeout_s) break;
      continue;
    }
    const double now = steady_s();
    const bool settled = !a.vehicle.empty() || now - last_news > kSettleS;
    if ((monitor.complete() && settled) || now - start > a.timeout_s || interrupted()) break;
  }
  std::size_t seen = 0;
  for (const auto& [v, view] : monitor.vehicles()) seen += view.status ? 1 : 0;
  if (!a.watch) {
    if (a.json) {
      for (const auto& [v, view] : monitor.vehicles()) {
        if (view.status) std::cout << to_json(view).dump() << "\n";
      }
      std::cout << std::flush;
    } else if (seen > 0) {
      std::cout << format_table(monitor.vehicles());
    }
  }
  if (seen == 0) {
    const std::string who =
        a.vehicle.empty() ? "no vehicle" : "no status of vehicle '" + a.vehicle + "'";
    std::fprintf(stderr, "kestrel status: %s seen within %.1f s (DDS domain %u)\n", who.c_str(),
                 a.timeout_s, participant.domain_id());
    return kExitTimeout;
  }
  return kExitOk;
}

// ---------------------------------------------------------------- commands
struct CommandArgs {
  std::string vehicle = std::string(msgs::kDefaultVehicle);
  double timeout_s = 10.0;
  bool wait_done = false;
  bool json = false;
  double height_m = NAN;
};

int cmd_command(std::uint8_t kind, const CommandArgs& a) {
  if (auto rc = check_vehicle(a.vehicle)) return *rc;
  if (!(a.timeout_s > 0)) return usage_error("--timeout must be > 0");
  if (!std::isnan(a.height_m) && !(a.height_m > 0 && a.height_m <= 120)) {
    return usage_error("--height must be in (0, 120] m");
  }
  dds::Participant participant;
  CommandClient client(participant, a.vehicle);
  CommandRequest req;
  req.kind = kind;
  req.target_height_m = a.height_m;
  const CommandResult r = client.run(req, a.wait_done, to_ns(a.timeout_s));
  if (a.json) {
    std::cout << to_json(r).dump() << std::endl;
  } else {
    std::printf("%s %s: %s%s%s (%.2f s)\n", a.vehicle.c_str(), r.kind.c_str(), to_string(r.outcome),
                r.reason.empty() ? "" : ": ", r.reason.c_str(), r.elapsed_s);
  }
  return exit_code(r.outcome);
}

// ---------------------------------------------------------------- goto
struct GotoArgs {
  CommandArgs command;
  double x_m = NAN, y_m = NAN, z_m = NAN;
  double yaw_deg = NAN;
};

int cmd_goto(GotoArgs a) {
  if (auto rc = check_vehicle(a.command.vehicle)) return *rc;
  if (!(a.command.timeout_s > 0)) return usage_error("--timeout must be > 0");
  if (!std::isfinite(a.x_m) || !std::isfinite(a.y_m) || !std::isfinite(a.z_m)) {
    return usage_error("X Y Z must be finite numbers (m, world frame)");
  }
  if (!std::isnan(a.yaw_deg) && !std::isfinite(a.yaw_deg)) return usage_error("--yaw must be finite");
  dds::Participant participant;
  CommandClient client(participant, a.command.vehicle);
  CommandRequest req;
  req.kind = kestrel_msgs_msg_dds__Command_Constants_KIND_GOTO;
  req.x_w_m = a.x_m;
  req.y_w_m = a.y_m;
  req.z_w_m = a.z_m;
  req.yaw_w_rad = std::isnan(a.yaw_deg) ? NAN : a.yaw_deg * M_PI / 180.0;
  const CommandResult r = client.run(req, a.command.wait_done, to_ns(a.command.timeout_s));
  if (a.command.json) {
    nlohmann::json j = to_json(r);
    j["goal_w_m"] = {a.x_m, a.y_m, a.z_m};
    j["goal_yaw_deg"] = std::isnan(a.yaw_deg) ? nlohmann::json(nullptr) : nlohmann::json(a.yaw_deg);
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("%s goto (%.2f, %.2f, %.2f): %s%s%s (%.2f s)\n", a.command.vehicle.c_str(), a.x_m,
                a.y_m, a.z_m, to_string(r.outcome), r.reason.empty() ? "" : ": ", r.reason.c_str(),
                r.elapsed_s);
  }
  return exit_code(r.outcome);
}

// ---------------------------------------------------------------- sim
struct SimArgs {
  SimOptions sim;
  int vehicles = 1;
  std::optional<std::uint64_t> seed;
  bool quiet = false;
  bool json = false;
};

int cmd_sim(SimArgs a) {
  a.sim.seed = a.seed;
  a.sim.log_to_files = a.quiet || a.json;
  if (auto e = a.sim.validate()) return usage_error(*e);
  if (a.vehicles < 1) return usage_error("--vehicles must be >= 1");
  SimFleet fleet(a.sim, a.vehicles);
  const std::string who = a.vehicles == 1 ? "vehicle " + a.sim.vehicle
                                          : std::to_string(a.vehicles) + " vehicles";
  auto event = [&](const std::string& what, const std::string& detail) {
    if (a.json) {
      nlohmann::json vehicles = nlohmann::json::array();
      for (const auto& r : fleet.runners()) {
        vehicles.push_back({{"pty_link", r->pty_link()}, {"run_dir", r->run_dir()}});
      }
      for (std::size_t i = 0; i < vehicles.size(); ++i) vehicles[i]["vehicle"] = fleet.vehicles()[i];
      std::cout << nlohmann::json{{"event", what},
                                  {"detail", detail},
                                  {"vehicle", fleet.vehicles().front()},
                                  {"pty_link", fleet.runners().front()->pty_link()},
                                  {"run_dir", fleet.runners().front()->run_dir()},
                                  {"vehicles", vehicles}}
                       .dump()
                << std::endl;
    } else {
      std::fprintf(stderr, "kestrel sim: %s%s%s\n", what.c_str(), detail.empty() ? "" : ": ",
                   detail.c_str());
    }
  };
  try {
    fleet.start();
  } catch (const std::exception& e) {
    event("failed", e.what());
    fleet.stop();
    return interrupted() ? kExitInterrupted : kExitChildFailed;
  }
  std::string where;
  for (std::size_t i = 0; i < fleet.runners().size(); ++i) {
    const SimRunner& r = *fleet.runners()[i];
    where += (i ? ", " : "") + fleet.vehicles()[i] + " on " + r.pty_link() +
             (a.sim.lockstep ? " (lockstep " + r.lockstep_path() + ")" : "");
  }
  event("running", "kestrel-sim and kestreld for " + who + ": " + where + "; Ctrl-C stops");
  int rc = kExitOk;
  while (!interrupted()) {
    if (auto died = fleet.check()) {
      event("child died", *died);
      rc = kExitChildFailed;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const auto notes = fleet.stop();
  for (const std::string& n : notes) event("stop", n);
  if (rc == kExitOk && !notes.empty()) rc = kExitChildFailed;
  event("stopped", rc == kExitOk ? "cleanly" : "with errors");
  return rc;
}

// ---------------------------------------------------------------- demo
struct DemoArgs {
  DemoOptions demo;
  std::optional<std::uint64_t> seed;
  bool json = false;
  bool keep_logs = false;
  bool campaign = false;  // the control campaign instead of the take-off/hold/land demo
  bool quick = false;     // the shorter campaign (implies campaign)
  std::string root;       // source tree of the campaign's files
  bool in_process = false;  // the in-process campaign (gcs/client/campaign.h)
  FlightCampaignOptions flights;  // the campaign through the programs (flight_campaign.h)
};

int cmd_campaign(const DemoArgs& a) {
  if (!a.in_process) {
    FlightCampaignOptions f = a.flights;
    f.quick = a.quick;
    f.root_dir = a.root.empty() ? default_campaign_root() : a.root;
    if (a.seed) f.seed = *a.seed;
    return run_flight_campaign_command(f, a.json, std::cout, std::cerr);
  }
  CampaignOptions o;
  o.quick = a.quick;
  o.root_dir = a.root.empty() ? default_campaign_root() : a.root;
  if (!std::filesystem::exists(o.root_dir + "/config/nmpc.yaml")) {
    return usage_error("--root " + o.root_dir + ": no config/nmpc.yaml there (the source tree)");
  }
  if (!a.json) {
    std::fprintf(stderr, "kestrel demo: control campaign (%s), 3 tasks x 3 conditions, on the "
                         "simulator's ground truth\n", a.quick ? "quick" : "full");
  }
  const CampaignResult r = run_campaign(o);
  if (a.json) std::cout << to_json(r).dump() << std::endl;
  else std::cout << format_campaign_table(r);
  return kExitOk;
}

int cmd_demo(DemoArgs a) {
  if (a.campaign || a.quick) return cmd_campaign(a);
  a.demo.sim.seed = a.seed;
  a.demo.sim.log_to_files = true;
  if (auto e = a.demo.validate()) return usage_error(*e);
  const DemoReport r = run_demo(a.demo, a.json ? nullptr : stderr);
  if (a.json) {
    std::cout << to_json(r).dump() << std::endl;
  } else {
    std::cout << format_report(r);
    if (!r.ok && !r.run_dir.empty())
      std::cout << "  logs of kestrel-sim and kestreld in " << r.run_dir << "\n";
  }
  if (r.ok && !a.keep_logs && !r.run_dir.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(r.run_dir, ec);
  }
  return r.exit_code;
}

// ---------------------------------------------------------------- record
struct RecordArgs {
  std::string out;
  std::string vehicle;  // "" = every vehicle
  double duration_s = 0;
  std::vector<std::string> config_files;
  bool json = false;
};

int cmd_record(const RecordArgs& a) {
  if (!a.vehicle.empty()) {
    if (auto rc = check_vehicle(a.vehicle)) return *rc;
  }
  if (!(a.duration_s >= 0)) return usage_error("--duration must be >= 0");
  log::RecorderOptions options;
  options.vehicle = a.vehicle;
  for (const std::string& f : a.config_files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) return usage_error("--config " + f + ": cannot read the file");
    std::ostringstream text;
    text << in.rdbuf();
    options.config[std::filesystem::path(f).filename().string()] = text.str();
  }
  dds::Participant participant;
  log::Recorder recorder(participant, options);
  recorder.open(a.out);
  if (!a.json) {
    std::fprintf(stderr, "kestrel record: recording %s to %s%s; Ctrl-C stops\n",
                 a.vehicle.empty() ? "every vehicle" : ("vehicle " + a.vehicle).c_str(),
                 a.out.c_str(),
                 a.duration_s > 0 ? (" for " + std::to_string(a.duration_s) + " s").c_str() : "");
  }
  const double start = steady_s();
  while (!interrupted()) {
    if (a.duration_s > 0 && steady_s() - start >= a.duration_s) break;
    recorder.spin_once(100'000'000);
  }
  const log::RecordingSummary s = recorder.close();
  if (a.json) {
    std::cout << to_json(s).dump() << std::endl;
  } else {
    std::cout << format_summary(s) << std::flush;
  }
  if (s.messages == 0) {
    std::fprintf(stderr, "kestrel record: no message received (DDS domain %u)\n",
                 participant.domain_id());
    return kExitTimeout;
  }
  return kExitOk;
}

// ---------------------------------------------------------------- log
struct LogArgs {
  std::string in;
  std::string out;
  bool json = false;
};

int cmd_log_recover(const LogArgs& a) {
  if (std::filesystem::absolute(a.in) == std::filesystem::absolute(a.out)) {
    return usage_error("log recover: IN and OUT must be different files");
  }
  const log::RecoverReport r = log::recover(a.in, a.out);
  if (r.valid_bytes <= log::mcap::kMagic.size()) {
    std::fprintf(stderr, "kestrel log recover: %s is not an MCAP file (%s); nothing recovered\n",
                 a.in.c_str(), r.stop_error ? r.stop_error->message().c_str() : "no Header");
    std::error_code ec;
    std::filesystem::remove(a.out, ec);
    return kExitFailure;
  }
  if (a.json) {
    nlohmann::json skipped = nlohmann::json::array();
    for (const auto& e : r.skipped) skipped.push_back(e.message());
    nlohmann::json j = {{"input", a.in},
                        {"output", a.out},
                        {"input_bytes", r.input_bytes},
                        {"valid_bytes", r.valid_bytes},
                        {"input_complete", r.input_complete},
                        {"messages", r.messages},
                        {"chunks", r.chunks},
                        {"damaged_chunks", r.damaged_chunks},
                        {"schemas", r.schemas},
                        {"channels", r.channels},
                        {"attachments", r.attachments},
                        {"metadata", r.metadata},
                        {"skipped", skipped}};
    j["stop_error"] = r.stop_error ? nlohmann::json(r.stop_error->message()) : nlohmann::json();
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << a.in << " -> " << a.out << ": " << r.summary() << std::endl;
  }
  return kExitOk;
}

int cmd_log_info(const LogArgs& a) {
  const LogInfo info = inspect_log(a.in);
  if (!info.is_mcap) {
    std::fprintf(stderr, "kestrel log info: %s is not an MCAP file: %s\n", a.in.c_str(),
                 info.stream_error.c_str());
    return kExitFailure;
  }
  if (a.json) {
    std::cout << to_json(info).dump() << std::endl;
  } else {
    std::cout << format_log_info(info) << std::flush;
  }
  return kExitOk;
}

void add_vehicle(CLI::App* app, std::string& vehicle, const std::string& help) {
  app->add_option("--vehicle", vehicle, help);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "kestrel: the ground station of the Kestrel drone stack (vehicles on DDS domain "
      "ROS_DOMAIN_ID)"};
  app.require_subcommand(1);
  app.footer(kExitCodeHelp);

  StatusArgs status;
  CLI::App* status_cmd =
      app.add_subcommand("status", "Show every vehicle's status and link health");
  status_cmd->add_option("--vehicle", status.vehicle,
                         "Only this vehicle (default: every vehicle seen)");
  status_cmd
      ->add_option("--timeout", status.timeout_s,
                   "Seconds to listen (with --watch: 0 = until Ctrl-C)")
      ->capture_default_str();
  status_cmd->add_flag("--json", status.json, "One JSON object per vehicle and line");
  status_cmd->add_flag("--watch", status.watch, "Keep printing updates");
  status_cmd->footer(kExitCodeHelp);

  PreflightArgs preflight;
  CLI::App* preflight_cmd = app.add_subcommand(
      "preflight", "Is the vehicle ready for autonomous flight? (pre-arm checks: calibration, estimator, ...)");
  preflight_cmd->add_option("--vehicle", preflight.vehicle, "Vehicle name")->capture_default_str();
  preflight_cmd->add_option("--timeout", preflight.timeout_s, "Seconds to wait for the vehicle's status")
      ->capture_default_str();
  preflight_cmd->add_flag("--json", preflight.json, "One JSON object");
  preflight_cmd->footer(kExitCodeHelp);

  SimArgs sim;
  CLI::App* sim_cmd =
      app.add_subcommand("sim", "Run kestrel-sim and kestreld locally until Ctrl-C");
  sim_cmd->add_option("--scenario", sim.sim.scenario, "Scenario file (YAML) for kestrel-sim")
      ->check(CLI::ExistingFile);
  sim_cmd->add_option("--seed", sim.seed, "Random seed of the simulation");
  sim_cmd->add_flag("--lockstep", sim.sim.lockstep,
                    "Simulated time advances only as fast as kestreld consumes it");
  add_vehicle(sim_cmd, sim.sim.vehicle,
              "Vehicle name (topic namespace; with --vehicles N: <name>_1 .. <name>_N)");
  sim_cmd->add_option("--vehicles", sim.vehicles,
                      "Number of simulated vehicles on the DDS domain, each with its own "
                      "kestrel-sim and kestreld")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  sim_cmd->add_option("--bin-dir", sim.sim.bin_dir,
                      "Folder of kestrel-sim and kestreld (default: beside kestrel)");
  sim_cmd->add_option("--daemon-arg", sim.sim.daemon_args,
                      "Pass an option to kestreld (repeatable), e.g. --daemon-arg=--odometry "
                      "--daemon-arg=sim-truth --daemon-arg=--calibration "
                      "--daemon-arg=config/calibration/m100_sim.yaml")
      ->allow_extra_args(false);
  sim_cmd->add_flag("--quiet", sim.quiet, "Children's output to log files in the run folder");
  sim_cmd->add_flag("--json", sim.json, "Events as JSON lines (implies --quiet)");
  sim_cmd->footer(kExitCodeHelp);

  CommandArgs takeoff, land, hold;
  auto add_command = [&](const char* name, const char* help, CommandArgs& args) {
    CLI::App* c = app.add_subcommand(name, help);
    add_vehicle(c, args.vehicle, "Vehicle name");
    c->add_option("--timeout", args.timeout_s,
                  "Seconds to wait for the vehicle and its acknowledgement")
        ->capture_default_str();
    c->add_flag("--wait", args.wait_done, "Wait until done (not only accepted)");
    c->add_flag("--json", args.json, "Result as one JSON object");
    c->footer(kExitCodeHelp);
    return c;
  };
  CLI::App* takeoff_cmd = add_command(
      "takeoff",
      "Take off with the autopilot's task (then, for another --height, climb with the NMPC)",
      takeoff);
  takeoff_cmd->add_option("--height", takeoff.height_m,
                          "Height above ground to reach, m (default: the daemon's)");
  CLI::App* land_cmd = add_command("land", "Land with the autopilot's task", land);
  CLI::App* hold_cmd = add_command("hold", "Hover at the current position", hold);
  GotoArgs goto_args;
  CLI::App* goto_cmd = add_command(
      "goto", "Fly to a point in the world frame (x north, y west, z up, m) with the NMPC",
      goto_args.command);
  goto_cmd->add_option("X", goto_args.x_m, "North, m")->required();
  goto_cmd->add_option("Y", goto_args.y_m, "West, m")->required();
  goto_cmd->add_option("Z", goto_args.z_m, "Up (height above the take-off point), m")->required();
  goto_cmd->add_option("--yaw", goto_args.yaw_deg,
                       "Heading, deg counter-clockwise from north (default: keep)");
  goto_cmd->get_option("--timeout")->default_str("10");

  DemoArgs demo;
  CLI::App* demo_cmd =
      app.add_subcommand("demo", "Take off, hold and land a simulated vehicle; print a summary");
  demo_cmd->add_option("--scenario", demo.demo.sim.scenario, "Scenario file for kestrel-sim")
      ->check(CLI::ExistingFile);
  demo_cmd->add_option("--seed", demo.seed, "Random seed of the simulation");
  demo_cmd->add_flag("--lockstep", demo.demo.sim.lockstep,
                     "Run the simulator in lockstep with kestreld");
  add_vehicle(demo_cmd, demo.demo.sim.vehicle, "Vehicle name");
  demo_cmd->add_option("--bin-dir", demo.demo.sim.bin_dir,
                       "Folder of kestrel-sim and kestreld (default: beside kestrel)");
  demo_cmd->add_flag("--attach", demo.demo.attach,
                     "Fly a vehicle that is already running (start nothing)");
  demo_cmd->add_option("--height", demo.demo.takeoff_height_m, "Take-off height, m")
      ->capture_default_str();
  demo_cmd->add_option("--hold", demo.demo.hold_s, "Seconds to hold in the air")
      ->capture_default_str();
  demo_cmd
      ->add_option("--ready-timeout", demo.demo.ready_timeout_s,
                   "Seconds to wait for link and authority")
      ->capture_default_str();
  demo_cmd
      ->add_option("--step-timeout", demo.demo.step_timeout_s,
                   "Seconds allowed for take-off and for landing")
      ->capture_default_str();
  demo_cmd->add_flag("--keep-logs", demo.keep_logs,
                     "Keep the children's logs after a successful run");
  demo_cmd->add_flag("--json", demo.json, "Summary as one JSON object (no progress lines)");
  demo_cmd->add_flag("--campaign", demo.campaign,
                     "Fly the paper's campaign (hover, step, trajectory x indoor, indoor_wind, "
                     "outdoor, and the long square) with kestrel-sim + kestreld in lockstep, record "
                     "every flight and print the control and estimation tables beside the paper's");
  demo_cmd->add_flag("--quick", demo.quick, "The shorter campaign (implies --campaign)");
  demo_cmd->add_option("--odometry", demo.flights.odometry,
                       "Campaign: kestreld's odometry, vio (VIO + fusion: the full stack) or sim-truth "
                       "(the simulator's ground truth)")
      ->check(CLI::IsMember({"sim-truth", "vio"}))
      ->capture_default_str();
  demo_cmd->add_option("--out", demo.flights.out_dir,
                       "Campaign: folder of the flight logs (MCAP), missions and campaign.json "
                       "(default campaign-<odometry>[-quick])");
  demo_cmd->add_option("--jobs", demo.flights.jobs, "Campaign: flights at once")->capture_default_str();
  demo_cmd->add_option("--sim-nice", demo.flights.sim_nice,
                       "Campaign: start kestrel-sim this much nicer (0-19), so the simulators yield the "
                       "CPU to the daemons whose latency is measured (and to every other program)")
      ->check(CLI::Range(0, 19))
      ->capture_default_str();
  demo_cmd->add_option("--only", demo.flights.only,
                       "Campaign: fly only these experiments (repeatable: hover/indoor, step/outdoor, square, ...)");
  demo_cmd->add_option("--vio-config", demo.flights.vio_config,
                       "Campaign with --odometry vio: one VIO parameter set for every flight (default: "
                       "config/vio_indoor.yaml indoors, config/vio_outdoor.yaml outdoors)")
      ->check(CLI::ExistingFile);
  demo_cmd->add_option("--params", demo.flights.vehicle_params,
                       "Campaign: kestreld --vehicle-params FILE (the identified model of kestrel "
                       "calib sysid -o)")
      ->check(CLI::ExistingFile);
  demo_cmd->add_flag("--in-process", demo.in_process,
                     "Campaign: the in-process variant (simulator physics + the daemon's position "
                     "stage on ground truth, no programs, no logs)");
  demo_cmd->add_option("--root", demo.root,
                       "Source tree with config/, sim/scenarios/, missions/ (default: the one "
                       "kestrel was built from)");
  demo_cmd->footer(kExitCodeHelp);

  MissionCommands mission(app);  // mission validate | plan | import-plan
  MissionTransferCommands mission_transfer(app);  // mission upload | start | ... | run
  CalibCommands calib(app);      // calib import-kalibr
  PairCommands pair(app);        // pair keygen | show | add | list | revoke

  RecordArgs record;
  CLI::App* record_cmd = app.add_subcommand(
      "record",
      "Record telemetry to an MCAP file (ROS 2 profile: CDR straight from DDS, .msg schemas, zstd "
      "chunks of ~1 s) until Ctrl-C or --duration");
  record_cmd->add_option("OUT", record.out, "Output file (.mcap), created or truncated")
      ->required();
  record_cmd->add_option("--vehicle", record.vehicle,
                         "Only this vehicle (default: every vehicle seen, also those appearing later)");
  record_cmd->add_option("--duration", record.duration_s, "Seconds to record (0 = until Ctrl-C)")
      ->capture_default_str();
  record_cmd->add_option("--config", record.config_files,
                         "Configuration / calibration file to store in the log (repeatable)")
      ->check(CLI::ExistingFile);
  record_cmd->add_flag("--json", record.json,
                       "Summary as one JSON object (per-topic message counts) at the end");
  record_cmd->footer(
      "Ctrl-C (or SIGTERM) stops the recording and closes the file cleanly; the message count per "
      "topic is printed at the end. A recorder killed harder (kill -9, crash) loses at most the "
      "last ~1 s chunk: `kestrel log recover` makes the rest readable.\n"
      "Exit status 3 when no message was received.\n\n" +
      std::string(kExitCodeHelp));

  CLI::App* log_cmd = app.add_subcommand("log", "Inspect and repair MCAP logs");
  log_cmd->require_subcommand(1);
  log_cmd->footer(kExitCodeHelp);
  LogArgs recover_args;
  CLI::App* recover_cmd = log_cmd->add_subcommand(
      "recover",
      "Rebuild a complete, indexed MCAP file from a truncated or crashed one (everything in "
      "complete chunks is kept)");
  recover_cmd->add_option("IN", recover_args.in, "Damaged input file")
      ->required()
      ->check(CLI::ExistingFile);
  recover_cmd->add_option("OUT", recover_args.out, "Output file, created or truncated")->required();
  recover_cmd->add_flag("--json", recover_args.json, "Report as one JSON object");
  recover_cmd->footer(kExitCodeHelp);
  LogArgs info_args;
  CLI::App* info_cmd = log_cmd->add_subcommand(
      "info",
      "Channels, schemas, message counts, time range, metadata and attachments of an MCAP file "
      "(from its summary, or by streaming it when the summary is missing)");
  info_cmd->add_option("FILE", info_args.in, "MCAP file")->required()->check(CLI::ExistingFile);
  info_cmd->add_flag("--json", info_args.json, "As one JSON object");
  info_cmd->footer(kExitCodeHelp);

  ReviewCommands review(app, *log_cmd);  // review | log export
  WatchCommands watch(app);              // watch

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  install_interrupt_handlers();
  try {
    if (status_cmd->parsed()) return cmd_status(status);
    if (preflight_cmd->parsed()) {
      if (auto rc = check_vehicle(preflight.vehicle)) return *rc;
      return run_preflight(preflight, std::cout, std::cerr);
    }
    if (sim_cmd->parsed()) return cmd_sim(sim);
    if (takeoff_cmd->parsed())
      return cmd_command(kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF, takeoff);
    if (land_cmd->parsed())
      return cmd_command(kestrel_msgs_msg_dds__Command_Constants_KIND_LAND, land);
    if (hold_cmd->parsed())
      return cmd_command(kestrel_msgs_msg_dds__Command_Constants_KIND_HOLD, hold);
    if (goto_cmd->parsed()) return cmd_goto(goto_args);
    if (demo_cmd->parsed()) return cmd_demo(demo);
    if (record_cmd->parsed()) return cmd_record(record);
    if (recover_cmd->parsed()) return cmd_log_recover(recover_args);
    if (info_cmd->parsed()) return cmd_log_info(info_args);
    if (auto rc = mission.run()) return *rc;
    if (auto rc = mission_transfer.run()) return *rc;
    if (auto rc = review.run()) return *rc;
    if (auto rc = watch.run()) return *rc;
    if (auto rc = calib.run()) return *rc;
    if (auto rc = pair.run()) return *rc;
  } catch (const std::invalid_argument& e) {
    return usage_error(e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kestrel: %s\n", e.what());
    return kExitFailure;
  }
  return kExitUsage;
}

// `kestrel demo`: take off, hold, land with the autopilot's own tasks, watched over DDS.
//   1. start the simulated vehicle (as `kestrel sim`), unless attaching to a running one;
//   2. wait for VehicleStatus_ with link up and control authority obtained;
//   3. takeoff, wait until AutopilotState_ says in the air (flight status 3) and height > min;
//   4. hold for hold_s, 5. land, wait until on the ground (flight status 1 or 5, height < 0.3 m);
//   6. summary: times, max height, broadcast rate; stop the children.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "gcs/client/sim_runner.h"

namespace kestrel::gcs {

struct DemoOptions {
  SimOptions sim;
  bool attach = false;             // use a vehicle already running (no children started)
  double takeoff_height_m = 1.2;   // requested take-off height
  double airborne_height_m = 0.8;  // "airborne" once height exceeds this
  double landed_height_m = 0.3;    // "on the ground" below this (and flight status 1/5)
  double hold_s = 3.0;
  double ready_timeout_s = 30.0;  // link up + authority
  double step_timeout_s = 40.0;   // each of take-off and landing
  double ack_timeout_s = 5.0;

  std::optional<std::string> validate() const;
};

struct DemoReport {
  bool ok = false;
  std::string failure;      // why it failed ("" if ok)
  std::string failed_step;  // "start", "ready", "takeoff", "hold", "land", "stop"
  int exit_code = 0;
  double ready_s = NAN;    // from start to link up + authority
  double takeoff_s = NAN;  // takeoff command to airborne
  double hold_s = NAN;
  double landing_s = NAN;  // land command to on the ground
  double total_s = NAN;
  double max_height_m = 0;
  double broadcast_rate_hz = NAN;           // AutopilotState_ samples/s seen by us while flying
  double reported_broadcast_rate_hz = NAN;  // last VehicleStatus_ broadcast_rate_hz
  std::uint64_t autopilot_samples = 0;
  std::string run_dir;
};
nlohmann::json to_json(const DemoReport& report);
std::string format_report(const DemoReport& report);

// Runs the demo; progress lines go to `progress` (nullptr: silent).
DemoReport run_demo(const DemoOptions& options, std::FILE* progress);

}  // namespace kestrel::gcs

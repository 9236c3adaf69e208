// The commands of kestrel-sim's control socket, answered with one line of JSON each:
//   status                      ground truth and run state (see status_json)
//   mode F|P|A                  flips the remote's mode switch (leaving F drops onboard control)
//   wind none|calm|fan|outdoor  switches the wind preset
//   rc ROLL PITCH YAW THROTTLE  remote sticks, each -1..1 (roll right +, pitch forward +,
//                               yaw clockwise +, throttle up +)
//   config                      the effective scenario as YAML (in "yaml")
//   quit                        stops the simulator
//   fault KIND key=value ...    injects a fault now (sim/faults/fault.h; handled by kestrel-sim's
//   fault list                  main with its FaultInjector), or lists them
//   pilot excite [key=value ...] the simulated pilot flies the identification excitation on the
//   pilot stop | pilot status   sticks in A (sim/pilot/pilot.h; handled by kestrel-sim's main)
//   help                        lists the commands
// Errors: {"ok": false, "error": "..."}.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "sim/n1_emulator/n1_emulator.h"
#include "sim/vehicle/vehicle.h"

namespace kestrel::sim {

struct SimRunInfo {
  std::string vehicle = "m100";
  std::string pty_path;
  std::string link_path;
  std::string clock = "realtime";  // or "lockstep"
  std::string lockstep_path;
  double real_time_factor = 0.0;   // measured: simulated s per wall s over the last second
  bool stop_requested = false;
};

/// Ground truth: w frame (x north, y west, z up) and NED, attitude, thrust, battery, wind, N1 state.
nlohmann::json status_json(const SimVehicle& vehicle, const N1Emulator* emulator,
                           const SimRunInfo& info);

/// Handles one command line; returns the JSON reply (one line).
std::string handle_control_command(const std::string& line, SimVehicle& vehicle,
                                   const N1Emulator* emulator, SimRunInfo& info);

}  // namespace kestrel::sim

// The paper's flight campaign (Sa et al. 2018, Sec. VI, Tables I and II) flown through the real
// programs: for each experiment, kestrel-sim (lockstep, the condition's scenario: wind and sensor
// settings, seeded) and kestreld (--odometry SOURCE, --publish-sim-truth) are started, the mission
// is flown over DDS with the ground station's client (`kestrel mission run --wait`'s code,
// gcs/client/mission_transfer.h) while the recorder (`kestrel record`'s code) writes every topic
// into <out>/<experiment>.mcap; the tables are then computed from the recorded logs with the
// review code (gcs/review/flight_review.h):
//   control     reference (control/reference) vs ground truth (sim/ground_truth),
//   estimation  estimate (odometry) vs ground truth,
// RMS in the paper's layout (pose, x, y, z in m; roll, pitch, yaw in deg) over the experiment's
// window, and the long square's drift in % of its flown length.
//
// Experiments (missions written to <out>/missions/, each starting with a 5 s settling hold at the
// take-off point that the window leaves out):
//   hover       (0, 0, 1.2) held 60 s (quick: 15 s);
//   step        missions/examples/step_response.yaml: the reference jumps to each goal (the paper's
//               "goal position manually chosen to excite all axes"; the error accumulates while the
//               vehicle reaches it), 5 steps of 10 s (quick: 2);
//   trajectory  missions/examples/trajectory_gentle.yaml, minimum snap (quick: its first 3
//               waypoints and back);
// each under indoor (sim/scenarios/hover_indoor.yaml), indoor_wind (fan_indoor.yaml) and outdoor
// (outdoor_wind.yaml); plus the long flight: missions/examples/square_15m.yaml (15 m x 3 laps,
// 1.288 m) outdoors (quick: one 5 m lap). Drift (the paper's "offset between taking-off and
// landing positions"): |(p_est(land) - p_est(takeoff)) - (p_gt(land) - p_gt(takeoff))| over the
// mission (take-off to landed) divided by the ground-truth path length.
//
// Windows are in the daemon's (simulated) clock: from the mission's RUNNING state (recorded
// kestrel/mission_progress) plus the plan's settling time, to the end of the planned trajectory.
//
// Determinism: lockstep, seeded scenarios (seed = campaign seed * 100 + experiment index), and
// kestreld --lockstep-hold-for-mission (the simulated time stands still from "ready" until the
// mission starts, so the wall-clock time of the upload does not move the flight).
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gcs/review/flight_review.h"

namespace kestrel::gcs {

struct FlightCampaignOptions {
  std::string root_dir;  // the source tree: config/, sim/scenarios/, missions/examples/
  std::string bin_dir;   // kestrel-sim and kestreld ("" = the folder of this executable)
  std::string out_dir;   // logs, missions, campaign.json (created)
  std::string odometry = "vio";  // kestreld --odometry: vio (the full stack) | sim-truth (ground truth)
  bool quick = false;
  std::uint64_t seed = 1;
  int jobs = 2;  // experiments flown at once (each is kestrel-sim + kestreld)
  double lockstep_max_speed = 0;  // simulated s per wall s, 0: as fast as possible
  int sim_nice = 0;  // kestrel-sim --nice (0-19): the simulators yield the CPU to the daemons
  std::vector<std::string> only;  // experiment names ("hover/indoor", "square"); empty: all
  double experiment_timeout_s = 900;  // wall time per experiment
  std::string vehicle_params;  // kestreld --vehicle-params (kestrel calib sysid -o), "" = the configs'
  std::string vio_config;      // with vio: one VIO parameter set for every flight, "" = config/vio_indoor.yaml
                               // indoors and config/vio_outdoor.yaml outdoors

  std::optional<std::string> validate() const;  // empty when valid, else why
};

struct ExperimentResult {
  std::string name;       // "hover/indoor", ..., "square"
  std::string task;       // hover | step | trajectory | square
  std::string condition;  // indoor | indoor_wind | outdoor
  std::uint64_t seed = 0;
  std::string log;        // the MCAP
  std::string error;      // "" when flown and evaluated
  std::string odometry_source;  // as the daemon's status said
  review::RmsTable control, estimation;
  double window_s = 0;          // evaluated duration (simulated)
  double mission_s = 0;         // take-off to landed (simulated)
  double path_length_m = NAN;   // ground truth over the mission
  double drift_m = NAN, drift_percent = NAN;
  // Mean horizontal force over the window [N]: the simulator's (sim/air_force) and the
  // disturbance observer's estimate (control/external_wrench); NaN when not in the log.
  double air_force_true_N = NAN, air_force_observer_N = NAN;
  // kestreld's image exposure -> setpoint latency (kestrel/status) over the window, VIO flights:
  // the median of the status messages' p50 and the largest of their p99 [ms]; NaN without.
  double image_latency_p50_ms = NAN, image_latency_p99_ms = NAN;
  // The daemon's share of it (the frame read from the VI sensor -> the setpoint written), the same way.
  double image_arrival_latency_p50_ms = NAN, image_arrival_latency_p99_ms = NAN;
  double wall_s = 0;
  std::uint64_t messages = 0;
};

struct FlightCampaignResult {
  std::string odometry;
  bool quick = false;
  std::uint64_t seed = 0;
  std::string out_dir;
  std::vector<ExperimentResult> experiments;
  double drift_percent = NAN;  // the square's
  double wall_s = 0;
  bool ok() const;  // every experiment flown and evaluated
};

/// Flies the campaign (progress lines on `progress` when given). Throws std::runtime_error for a
/// missing file or an invalid mission; a flight that fails is reported in its ExperimentResult.
FlightCampaignResult run_flight_campaign(const FlightCampaignOptions& options, std::ostream* progress);

/// Evaluates one recorded flight (used by run_flight_campaign; exposed for tests and re-analysis):
/// fills control, estimation, windows, drift from the log `r.log`. The window runs from
/// window_from_s to window_to_s after the mission's RUNNING state (the planned trajectory's time).
void evaluate_flight_log(ExperimentResult& r, double window_from_s, double window_to_s);

/// {"control": {TASK: {COND: {AXIS: rms}}}, "estimation": {...}, "drift_percent": v} plus
/// "paper_control", "paper_estimation", "odometry_source", "experiments" (per flight details).
nlohmann::json to_json(const FlightCampaignResult& result);
/// The paper's two tables with ours beside the paper's, the drift, the odometry source in the header.
std::string format_flight_campaign(const FlightCampaignResult& result);

/// `kestrel demo --campaign|--quick [--json]`: runs it, prints the tables (or the JSON on `out`)
/// and the wall time; progress on `err` unless json. Exit code 0 when every flight was flown and
/// evaluated, 1 otherwise, 2 for invalid options.
int run_flight_campaign_command(FlightCampaignOptions options, bool json, std::ostream& out,
                                std::ostream& err);

}  // namespace kestrel::gcs

// `kestrel mission validate | plan | import-plan`: mission files on the ground station.
//
// The logic runs without a vehicle or DDS: it loads mission files through kestrel_mission_format
// (every diagnostic with file:line:column and field), plans them into the reference trajectory and
// imports QGroundControl .plan files. The run_* functions write their report to `out` (and notes to
// `err`) and return an exit code of gcs/client/exit_codes.h:
//   0 (kExitOk)      the mission is valid / planned / imported
//   1 (kExitFailure) the mission is invalid or cannot be read; the CSV/YAML cannot be written
//   2 (kExitUsage)   a bad option value (e.g. --origin)
// MissionCommands registers the subcommands on a CLI11 app, so gcs/app/main.cc only adds two lines.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "missions/format/mission.h"
#include "missions/format/qgc_plan.h"

namespace kestrel::gcs {

struct MissionValidateArgs {
  std::string file;
  bool json = false;
};

struct MissionPlanArgs {
  std::string file;
  bool json = false;
  std::string csv_path;       // empty: no CSV
  double csv_rate_hz = 50.0;  // sampling rate of the CSV reference
};

struct MissionImportArgs {
  std::string file;      // the .plan
  std::string origin;    // "LAT,LON,ALT": degrees, degrees, metres AMSL (world origin)
  std::string out_path;  // the mission YAML; empty: printed to stdout (text mode)
  std::string name;      // mission name (default: the .plan's file name)
  std::optional<double> max_height_m;    // geofence.max_height_m (default: the importer's)
  std::optional<double> max_distance_m;  // geofence.max_distance_m
  bool json = false;
};

// Statistics of one trajectory segment, sampled every 5 ms (and at its end).
struct SegmentSummary {
  int index = 0;
  int from_waypoint = -1;  // mission waypoint index the segment starts at (-1: the take-off point)
  int to_waypoint = -1;    // and ends at
  bool hold = false;       // a stationary hold (or a step of `reference: step`)
  double t_start_s = 0.0;
  double t_end_s = 0.0;
  double length_m = 0.0;
  double peak_speed_mps = 0.0;
  double peak_accel_mps2 = 0.0;
  double peak_tilt_deg = 0.0;  // atan2(|a_xy|, g + a_z), the thrust direction from vertical
  double peak_yaw_rate_degps = 0.0;
};

struct PlanSummary {
  int waypoints = 0;
  int repeat = 1;
  double duration_s = 0.0;
  double path_length_m = 0.0;
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
  double max_tilt_deg = 0.0;
  double max_yaw_rate_degps = 0.0;
  std::vector<SegmentSummary> segments;
};

// Per-segment and overall peaks of a planned mission.
PlanSummary summarize_plan(const missions::Mission& mission, const missions::MissionPlan& plan);

// {"line", "column", "field", "kind", "message", "text"} of one diagnostic.
nlohmann::json to_json(const missions::Diagnostic& d);
// Mission, geofence and (without segments) trajectory summary.
nlohmann::json summary_json(const missions::Mission& mission, const PlanSummary& summary);

// Writes the sampled reference (t_s, x_m, y_m, z_m, vx_mps, vy_mps, vz_mps, ax_mps2, ay_mps2,
// az_mps2, yaw_rad (unwrapped), yaw_rate_radps) every 1/rate_hz from 0 plus the final time, with a
// header line. Returns the number of data rows; throws std::runtime_error when it cannot write.
std::size_t write_reference_csv(const missions::Trajectory& trajectory, double rate_hz,
                                const std::string& path);

// "LAT,LON,ALT" -> origin; std::nullopt with `error` set when malformed or out of range.
std::optional<missions::GeodeticOrigin> parse_origin(const std::string& text, std::string* error);

int run_mission_validate(const MissionValidateArgs& args, std::ostream& out, std::ostream& err);
int run_mission_plan(const MissionPlanArgs& args, std::ostream& out, std::ostream& err);
int run_mission_import(const MissionImportArgs& args, std::ostream& out, std::ostream& err);

// Registers `mission validate|plan|import-plan` on `app`; run() after parsing returns the exit code
// when one of them was given (std::nullopt otherwise). Must outlive the parse (options bind to it).
class MissionCommands {
 public:
  explicit MissionCommands(CLI::App& app);
  MissionCommands(const MissionCommands&) = delete;
  MissionCommands& operator=(const MissionCommands&) = delete;

  std::optional<int> run() const;

 private:
  CLI::App* validate_cmd_ = nullptr;
  CLI::App* plan_cmd_ = nullptr;
  CLI::App* import_cmd_ = nullptr;
  MissionValidateArgs validate_;
  MissionPlanArgs plan_;
  MissionImportArgs import_;
};

}  // namespace kestrel::gcs

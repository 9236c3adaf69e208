// Options of the position-control stage (daemon/flight): odometry freshness, goto shaping and
// completion, and the geofence a goal must lie in. config/flight.yaml holds these values.
#pragma once

#include <string>

#include "common/config/config.h"
#include "common/config/writer.h"

namespace kestrel::flight {

struct FlightOptions {
  // Odometry older than this (at the control step) is lost: nothing is flown on it.
  double odometry_timeout_s = 0.1;
  // A fused state that holds a new camera (VIO) pose runs a control step at once and its setpoint
  // goes out at once (N1 driver send_setpoint_now), besides the periodic 50 Hz steps: the image
  // reaches the autopilot without waiting for the next slot. false: periodic steps only.
  bool step_on_new_pose = true;
  // Goto: minimum-snap trajectory from the current position (at rest) to the goal within these
  // limits (missions/trajectory), then a hold at the goal.
  double goto_max_speed_mps = 1.0;
  double goto_max_accel_mps2 = 1.0;
  double goto_max_yaw_rate_radps = 0.8;
  // Done: within these tolerances continuously for settle_s, after the trajectory's end.
  double position_tolerance_m = 0.1;
  double yaw_tolerance_deg = 5.0;
  double settle_s = 1.0;
  // Geofence (world frame, origin = the take-off point): a goal outside is rejected.
  double geofence_min_height_m = 0.3;
  double geofence_max_height_m = 10.0;
  double geofence_max_distance_m = 30.0;  // horizontal, from the origin

  void validate() const;  // std::invalid_argument naming the field
  static FlightOptions load(config::Reader r);
  void save(config::Writer w) const;
  std::string to_yaml() const { return config::to_yaml(*this); }
};

// File format (all keys optional, unknown keys are errors):
//   odometry_timeout_s, step_on_new_pose
//   goto: {max_speed_mps, max_accel_mps2, max_yaw_rate_radps, position_tolerance_m,
//          yaw_tolerance_deg, settle_s}
//   geofence: {min_height_m, max_height_m, max_distance_m}
FlightOptions load_flight_options(const std::string& path);
FlightOptions parse_flight_options(const std::string& yaml_text,
                                   const std::string& source_name = "<flight options>");

}  // namespace kestrel::flight

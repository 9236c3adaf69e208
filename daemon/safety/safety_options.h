// Options of kestreld's safety stage (daemon/safety): which failsafes are on, their thresholds
// and timeouts, the action each one takes, and the pre-arm checks. config/safety.yaml documents
// every key; all keys are optional (the defaults below), unknown keys are errors, and errors name
// FILE:LINE:COL: key.path (common/config).
#pragma once

#include <cstdint>
#include <string>

#include "common/config/config.h"
#include "common/config/writer.h"

namespace kestrel::safety {

/// What a failsafe does. Ordered by severity: a failsafe only ever escalates (hold < return <
/// land); kReport only reports.
enum class Action : uint8_t { kReport = 0, kHold = 1, kReturn = 2, kLand = 3 };
const char* action_name(Action a);  // "report", "hold", "return", "land"
const config::EnumNames<Action>& action_names();

struct GcsLinkOptions {
  bool enabled = true;
  double hold_after_s = 3.0;   // no ground-station heartbeat this long in the air: hold
  double land_after_s = 30.0;  // ... this long: land
};

struct EstimatorOptions {
  bool enabled = true;
  double max_age_s = 0.2;                 // the latest state older than this: unhealthy
  double max_position_std_m = 0.5;        // beyond: unhealthy
  double diverged_position_std_m = 3.0;   // beyond: diverged
  double max_innovation_ratio = 10.0;     // beyond (x the gate): diverged
  double hold_s = 3.0;                    // hold on the fused state at most this long, then land
};

struct AutopilotOptions {
  bool enabled = true;  // report link / authority losses and stop the position controller
};

struct BatteryOptions {
  bool enabled = true;
  double low_pct = 30.0;
  Action low_action = Action::kReturn;
  double critical_pct = 15.0;
  Action critical_action = Action::kLand;
};

/// A cylinder around the take-off point (world frame: x north, y west, z up).
struct GeofenceOptions {
  bool enabled = true;
  double max_height_m = 10.0;
  double max_distance_m = 30.0;  // horizontal, from the origin
  Action action = Action::kLand;
};

struct AttitudeOptions {
  bool enabled = true;
  double max_tilt_deg = 35.0;  // roll or pitch beyond this ...
  double for_s = 0.5;          // ... this long
  Action action = Action::kLand;
};

struct TrackingOptions {
  bool enabled = true;
  double max_error_m = 1.5;  // |p - p_reference| beyond this while the position controller flies ...
  double for_s = 2.0;        // ... this long
  Action action = Action::kHold;
};

struct PrearmOptions {
  bool require_calibration = true;     // with position control: an actuator calibration loaded
  bool require_estimator = true;       // with position control: estimator initialised and healthy
  double min_broadcast_rate_hz = 40.0; // N1 telemetry rate (nominal 50 Hz)
  double min_battery_pct = 40.0;
  // With position control and a calibration: refused while it is stale (daemon/calibration/
  // calibration_age.h): the actuator calibration or the identified model older than this [days]
  // (<= 0: no limit); shipped or hand-made values (never written by a procedure) when required.
  double max_calibration_age_days = 90.0;
  bool require_procedure_calibration = false;
};

struct SafetyOptions {
  GcsLinkOptions gcs_link;
  EstimatorOptions estimator;
  AutopilotOptions autopilot;
  BatteryOptions battery;
  GeofenceOptions geofence;
  AttitudeOptions attitude;
  TrackingOptions tracking;
  PrearmOptions prearm;

  void validate() const;  // std::invalid_argument naming the key
  static SafetyOptions load(config::Reader r);
  void save(config::Writer w) const;
  std::string to_yaml() const { return config::to_yaml(*this); }
};

/// Throws config::Error (FILE:LINE:COL: key.path: what).
SafetyOptions load_safety_options(const std::string& path);
SafetyOptions parse_safety_options(const std::string& yaml_text,
                                   const std::string& source_name = "<safety options>");

}  // namespace kestrel::safety

// The safety stage of kestreld: watches the ground-station link, the estimator's health, the
// autopilot link and control authority, the battery, the geofence, the attitude and the tracking
// error, and decides the failsafe response; it also runs the pre-arm checks and gates the
// operator's commands while a failsafe is engaged. Pure logic: no I/O, no threads, no clock of
// its own; the daemon feeds SafetyInputs every control step and executes the events (safety_stage.h
// does that against the supervisor).
//
// Failsafes (each configurable, safety_options.h) and their responses:
//   gcs_link_lost        heartbeats stopped (armed by the first heartbeat; a "closing" heartbeat
//                        disarms): hold after hold_after_s, land after land_after_s.
//   estimator_unhealthy  stale, not tracking or too uncertain: hold on the fused state for at
//                        most hold_s, then land.
//   estimator_diverged   the source says so, or its uncertainty / innovations are beyond the
//                        divergence bounds: land at once on the autopilot's own estimate, the
//                        position controller off (never keep flying a diverged estimate).
//   autopilot_link_lost  no N1 telemetry; authority_lost: the remote left F or the autopilot took
//                        control back: the position controller stops (no setpoints), reported;
//                        the driver re-acquires as the protocol allows and the vehicle then holds
//                        on the autopilot (zero velocity) until the operator commands.
//   battery_low / battery_critical, geofence_breach, attitude_excessive, tracking_error: the
//                        configured action (report, hold, return, land).
// Only in the air do failsafes engage; on the ground they are reported (and refuse take-off).
// An engaged failsafe is latched: it only escalates (hold < return < land). It clears when the
// vehicle is on the ground with no condition left, or when the operator sends a command after
// every condition has cleared (the command is the confirmation, e.g. the GCS link is back).
// While a condition is active, operator commands less severe than its action are refused.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "daemon/safety/estimator_health.h"
#include "daemon/safety/safety_options.h"
#include "missions/format/mission.h"

namespace kestrel::safety {

enum class Failsafe : uint8_t {
  kGcsLink,
  kEstimatorUnhealthy,
  kEstimatorDiverged,
  kAutopilotLink,
  kAuthority,
  kBatteryLow,
  kBatteryCritical,
  kGeofence,
  kAttitude,
  kTracking,
};
inline constexpr int kFailsafeCount = 10;
const char* failsafe_name(Failsafe f);  // "gcs_link_lost", "estimator_unhealthy", ...

/// One evaluation's view of the vehicle (filled by the daemon from the driver, the supervisor and
/// the odometry source).
struct SafetyInputs {
  int64_t now_ns = 0;
  bool airborne = false;            // in the air (flight status in air, above take-off height)
  bool on_ground = true;            // flight status standby/landed, low
  bool autopilot_link_up = false;   // N1 telemetry streaming
  std::string link_state;           // the driver's name for the link state, for reasons
  bool in_control = false;          // the onboard computer holds control authority
  bool control_wanted = false;      // ... and wants it (not released by the operator)
  std::string authority_state;      // the driver's name for it, for reasons
  bool rc_valid = false;
  bool rc_mode_f = true;            // the remote's mode switch in F
  double broadcast_rate_hz = 0.0;
  bool battery_valid = false;
  double battery_pct = NAN;
  bool attitude_valid = false;
  double roll_rad = 0.0, pitch_rad = 0.0;   // body in world (ZYX Euler)
  bool position_control = false;    // kestreld flies with a position controller (odometry source)
  bool calibration_present = false; // the actuator calibration is loaded
  std::vector<std::string> calibration_problems;  // what is stale (daemon/calibration/calibration_age.h)
  std::optional<Eigen::Vector3d> p_w_m;  // the position estimate (world, from the take-off point)
  double height_m = NAN;            // the autopilot's height above the take-off point (fallback)
  std::optional<Eigen::Vector3d> reference_p_w_m;  // the position controller's reference, when it flies
  EstimatorHealth estimator;
};

/// A response for the daemon to execute now.
/// One failed pre-arm check: what it concerns ("autopilot", "battery", "calibration",
/// "estimator", "geofence", "failsafe") and why, in words.
struct PrearmFailure {
  std::string category;
  std::string reason;
};

struct FailsafeEvent {
  Failsafe cause = Failsafe::kGcsLink;
  Action action = Action::kReport;
  bool stop_position_control = false;  // autopilot hold: no setpoints from our estimate
  std::string reason;
  int64_t stamp_ns = 0;
};

/// What an operator command would do, for the gate.
enum class CommandIntent : uint8_t { kTakeOff, kMove, kHold, kReturn, kLand, kOther };

class SafetyMonitor {
 public:
  explicit SafetyMonitor(SafetyOptions options);

  /// The geofence of the mission being flown (its max height, max distance from its home, optional
  /// polygon, and its breach action), enforced with the configured cylinder while set; nullptr
  /// when no mission flies.
  void set_mission_fence(const missions::Geofence* fence, const Eigen::Vector2d& home_w_m,
                         const std::string& mission_name);

  /// A ground-station heartbeat (source: the station's id). `closing`: the station leaves cleanly.
  void on_gcs_heartbeat(const std::string& source, bool closing, int64_t now_ns);
  /// Evaluates every failsafe; returns the responses to execute now (escalations, stops).
  std::vector<FailsafeEvent> step(const SafetyInputs& in);

  /// Why an operator command is refused now (pre-arm checks for take-off, an engaged failsafe),
  /// or nothing. A command let through after every condition cleared confirms and clears the latch.
  std::optional<std::string> gate(CommandIntent intent, int64_t now_ns);
  /// The pre-arm checks on the last inputs: empty when ready to take off.
  std::vector<PrearmFailure> prearm_failures() const;

  /// The engaged (latched) failsafe, if any.
  const std::optional<FailsafeEvent>& engaged() const { return engaged_; }
  /// "none", or the engaged response: "hold", "return", "land", "autopilot_hold".
  std::string state_name() const;
  /// One line: the engaged failsafe and every active condition with its reason ("" if none).
  std::string summary() const;
  /// Failsafes whose condition holds now.
  std::vector<Failsafe> active() const;
  bool is_active(Failsafe f) const { return conditions_[static_cast<int>(f)].active; }
  /// Log lines since the last call (onsets, escalations, clearings).
  std::vector<std::string> take_notes();
  const SafetyOptions& options() const { return options_; }

 private:
  struct Condition {
    bool active = false;
    int64_t since_ns = 0;
    std::string reason;
  };
  void set_condition(Failsafe f, bool active, const std::string& reason, int64_t now_ns);
  std::string mission_fence_breach(const Eigen::Vector3d& p_w_m) const;

  std::optional<missions::Geofence> mission_fence_;
  Eigen::Vector2d mission_home_w_m_ = Eigen::Vector2d::Zero();
  std::string mission_name_;
  bool breach_by_mission_ = false;  // the active geofence condition is the mission's
  std::optional<std::string> estimator_problem(const SafetyInputs& in, bool* diverged) const;
  Action required_action(const SafetyInputs& in, Failsafe* cause) const;

  SafetyOptions options_;
  Condition conditions_[kFailsafeCount];
  std::map<std::string, int64_t> heartbeats_;  // live ground stations, last heartbeat [ns]
  int64_t last_heartbeat_ns_ = -1;
  bool gcs_armed_ = false;
  int64_t over_tilt_since_ns_ = -1, over_error_since_ns_ = -1;
  std::optional<FailsafeEvent> engaged_;
  bool had_link_ = false, had_control_ = false;
  bool stopped_ = false;  // position control stopped by a link / authority / divergence event
  SafetyInputs last_;
  std::vector<std::string> notes_;
};

}  // namespace kestrel::safety

#include "daemon/safety/safety_monitor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "common/time/clock.h"

namespace kestrel::safety {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

Action to_action(missions::BreachAction a) {
  switch (a) {
    case missions::BreachAction::kHold: return Action::kHold;
    case missions::BreachAction::kReturn: return Action::kReturn;
    case missions::BreachAction::kLand: break;
  }
  return Action::kLand;
}

Action intent_severity(CommandIntent i) {
  switch (i) {
    case CommandIntent::kHold: return Action::kHold;
    case CommandIntent::kReturn: return Action::kReturn;
    case CommandIntent::kLand: return Action::kLand;
    default: return Action::kReport;
  }
}

}  // namespace

const char* failsafe_name(Failsafe f) {
  switch (f) {
    case Failsafe::kGcsLink: return "gcs_link_lost";
    case Failsafe::kEstimatorUnhealthy: return "estimator_unhealthy";
    case Failsafe::kEstimatorDiverged: return "estimator_diverged";
    case Failsafe::kAutopilotLink: return "autopilot_link_lost";
    case Failsafe::kAuthority: return "authority_lost";
    case Failsafe::kBatteryLow: return "battery_low";
    case Failsafe::kBatteryCritical: return "battery_critical";
    case Failsafe::kGeofence: return "geofence_breach";
    case Failsafe::kAttitude: return "attitude_excessive";
    case Failsafe::kTracking: return "tracking_error";
  }
  return "unknown";
}

SafetyMonitor::SafetyMonitor(SafetyOptions options) : options_(std::move(options)) { options_.validate(); }

void SafetyMonitor::on_gcs_heartbeat(const std::string& source, bool closing, int64_t now_ns) {
  if (closing) {
    heartbeats_.erase(source);
    if (heartbeats_.empty() && gcs_armed_) {
      gcs_armed_ = false;
      notes_.push_back("ground station " + source + " closed the link cleanly: link failsafe disarmed");
    }
    return;
  }
  if (!gcs_armed_) notes_.push_back("ground-station heartbeat from " + source + ": link failsafe armed");
  heartbeats_[source] = now_ns;
  gcs_armed_ = true;
  last_heartbeat_ns_ = std::max(last_heartbeat_ns_, now_ns);
}

void SafetyMonitor::set_condition(Failsafe f, bool active, const std::string& reason, int64_t now_ns) {
  Condition& c = conditions_[static_cast<int>(f)];
  if (active && !c.active) {
    c.since_ns = now_ns;
    notes_.push_back(std::string("condition ") + failsafe_name(f) + ": " + reason);
  } else if (!active && c.active) {
    notes_.push_back(std::string("condition ") + failsafe_name(f) + " cleared");
  }
  c.active = active;
  c.reason = active ? reason : "";
}

std::optional<std::string> SafetyMonitor::estimator_problem(const SafetyInputs& in, bool* diverged) const {
  const EstimatorOptions& o = options_.estimator;
  const EstimatorHealth& e = in.estimator;
  *diverged = false;
  if (e.diverged) {
    *diverged = true;
    return e.source + " reports divergence";
  }
  if (std::isfinite(e.position_std_m) && e.position_std_m > o.diverged_position_std_m) {
    *diverged = true;
    return format("position 1-sigma %.2f m > %.2f m (diverged)", e.position_std_m, o.diverged_position_std_m);
  }
  if (std::isfinite(e.innovation_ratio) && e.innovation_ratio > o.max_innovation_ratio) {
    *diverged = true;
    return format("innovation %.1f x its gate > %.1f (diverged)", e.innovation_ratio, o.max_innovation_ratio);
  }
  if (!e.initialised || e.stamp_ns < 0) return e.source + " not initialised";
  const double age_s = time::to_s(in.now_ns - e.stamp_ns);
  if (age_s > o.max_age_s) {
    return "odometry from " + e.source + format(" %.2f s old > %.2f s", age_s, o.max_age_s);
  }
  if (!e.tracking) return e.source + " lost tracking";
  if (std::isfinite(e.position_std_m) && e.position_std_m > o.max_position_std_m) {
    return format("position 1-sigma %.2f m > %.2f m", e.position_std_m, o.max_position_std_m);
  }
  return std::nullopt;
}

Action SafetyMonitor::required_action(const SafetyInputs& in, Failsafe* cause) const {
  Action best = Action::kReport;
  auto consider = [&](Failsafe f, Action a) {
    if (conditions_[static_cast<int>(f)].active && a > best) {
      best = a;
      *cause = f;
    }
  };
  const int64_t now = in.now_ns;
  auto held_s = [&](Failsafe f) { return time::to_s(now - conditions_[static_cast<int>(f)].since_ns); };
  consider(Failsafe::kGcsLink,
           held_s(Failsafe::kGcsLink) + options_.gcs_link.hold_after_s >= options_.gcs_link.land_after_s
               ? Action::kLand
               : Action::kHold);
  consider(Failsafe::kEstimatorDiverged, Action::kLand);
  consider(Failsafe::kEstimatorUnhealthy,
           held_s(Failsafe::kEstimatorUnhealthy) >= options_.estimator.hold_s ? Action::kLand : Action::kHold);
  consider(Failsafe::kBatteryLow, options_.battery.low_action);
  consider(Failsafe::kBatteryCritical, options_.battery.critical_action);
  consider(Failsafe::kGeofence, breach_by_mission_ && mission_fence_ ? to_action(mission_fence_->breach_action)
                                                                    : options_.geofence.action);
  consider(Failsafe::kAttitude, options_.attitude.action);
  consider(Failsafe::kTracking, options_.tracking.action);
  return best;
}

std::vector<FailsafeEvent> SafetyMonitor::step(const SafetyInputs& in) {
  std::vector<FailsafeEvent> events;
  const int64_t now = in.now_ns;
  last_ = in;

  // Ground-station link.
  {
    const double age_s = last_heartbeat_ns_ < 0 ? 0.0 : time::to_s(now - last_heartbeat_ns_);
    const bool lost = options_.gcs_link.enabled && gcs_armed_ && age_s > options_.gcs_link.hold_after_s;
    set_condition(Failsafe::kGcsLink, lost, format("no ground-station heartbeat for %.1f s", age_s), now);
  }
  // Estimator (only where a position controller flies on it).
  {
    bool diverged = false;
    std::optional<std::string> problem;
    if (options_.estimator.enabled && in.position_control) problem = estimator_problem(in, &diverged);
    // Not initialised on the ground is the normal start, not a condition (pre-arm reports it).
    const bool relevant = problem && (in.estimator.initialised || !in.on_ground);
    set_condition(Failsafe::kEstimatorDiverged, relevant && diverged, problem.value_or(""), now);
    set_condition(Failsafe::kEstimatorUnhealthy, relevant && !diverged, problem.value_or(""), now);
  }
  // Autopilot link and control authority.
  {
    const bool link_lost = options_.autopilot.enabled && had_link_ && !in.autopilot_link_up;
    if (in.autopilot_link_up) had_link_ = true;
    set_condition(Failsafe::kAutopilotLink, link_lost, "no N1 telemetry (link " + in.link_state + ")", now);
    if (in.in_control) had_control_ = true;
    if (!in.control_wanted) had_control_ = false;
    const bool lost = options_.autopilot.enabled && in.autopilot_link_up && had_control_ && !in.in_control;
    std::string why = "control authority " + in.authority_state;
    if (in.rc_valid && !in.rc_mode_f) why += ": the remote's mode switch is out of F";
    set_condition(Failsafe::kAuthority, lost, why, now);
  }
  // Battery.
  {
    const bool on = options_.battery.enabled && in.battery_valid && std::isfinite(in.battery_pct);
    set_condition(Failsafe::kBatteryCritical, on && in.battery_pct <= options_.battery.critical_pct,
                  format("battery %.0f %% <= %.0f %%", in.battery_pct, options_.battery.critical_pct), now);
    set_condition(Failsafe::kBatteryLow, on && in.battery_pct <= options_.battery.low_pct,
                  format("battery %.0f %% <= %.0f %%", in.battery_pct, options_.battery.low_pct), now);
  }
  // Geofence: a cylinder around the take-off point.
  {
    const GeofenceOptions& g = options_.geofence;
    Eigen::Vector3d p(0.0, 0.0, std::isfinite(in.height_m) ? in.height_m : 0.0);
    if (in.p_w_m) p = *in.p_w_m;
    const double horizontal_m = p.head<2>().norm();
    std::string why;
    if (p.z() > g.max_height_m) why = format("height %.2f m > %.2f m", p.z(), g.max_height_m);
    if (horizontal_m > g.max_distance_m) {
      why = format("%.2f m from the take-off point > %.2f m", horizontal_m, g.max_distance_m);
    }
    bool by_mission = false;
    if ((!g.enabled || why.empty()) && mission_fence_) {
      why = mission_fence_breach(p);
      by_mission = !why.empty();
    } else if (!g.enabled) {
      why.clear();
    }
    if (!conditions_[static_cast<int>(Failsafe::kGeofence)].active) breach_by_mission_ = by_mission;
    set_condition(Failsafe::kGeofence, !why.empty(), why, now);
  }
  // Attitude.
  {
    const AttitudeOptions& a = options_.attitude;
    const double tilt_deg = std::max(std::abs(in.roll_rad), std::abs(in.pitch_rad)) * kRadToDeg;
    const bool over = a.enabled && in.attitude_valid && in.airborne && tilt_deg > a.max_tilt_deg;
    if (!over) over_tilt_since_ns_ = -1;
    else if (over_tilt_since_ns_ < 0) over_tilt_since_ns_ = now;
    const bool long_enough = over && time::to_s(now - over_tilt_since_ns_) >= a.for_s;
    set_condition(Failsafe::kAttitude, long_enough,
                  format("tilt %.1f deg > %.1f deg for %.1f s", tilt_deg, a.max_tilt_deg, a.for_s), now);
  }
  // Tracking error of the position controller.
  {
    const TrackingOptions& t = options_.tracking;
    double error_m = 0.0;
    const bool have = in.p_w_m && in.reference_p_w_m;
    if (have) error_m = (*in.p_w_m - *in.reference_p_w_m).norm();
    const bool over = t.enabled && have && in.airborne && error_m > t.max_error_m;
    if (!over) over_error_since_ns_ = -1;
    else if (over_error_since_ns_ < 0) over_error_since_ns_ = now;
    const bool long_enough = over && time::to_s(now - over_error_since_ns_) >= t.for_s;
    set_condition(Failsafe::kTracking, long_enough,
                  format("tracking error %.2f m > %.2f m for %.1f s", error_m, t.max_error_m, t.for_s), now);
  }

  // Losing the autopilot link or authority: stop the position controller (once per onset).
  for (Failsafe f : {Failsafe::kAutopilotLink, Failsafe::kAuthority}) {
    const Condition& c = conditions_[static_cast<int>(f)];
    const bool onset = c.active && c.since_ns == now;
    if (!onset) continue;
    FailsafeEvent e{f, Action::kHold, true, c.reason, now};
    events.push_back(e);
    if (!engaged_ || engaged_->action <= Action::kHold) engaged_ = e;
    stopped_ = true;
  }
  const bool control_back = in.autopilot_link_up && in.in_control;
  if (stopped_ && control_back && !is_active(Failsafe::kAutopilotLink) && !is_active(Failsafe::kAuthority)) {
    stopped_ = false;
    if (engaged_ && engaged_->action > Action::kHold && in.airborne) {
      // Control is back during a return or landing: run it again.
      FailsafeEvent again = *engaged_;
      again.stamp_ns = now;
      again.reason += " (again: control re-acquired)";
      events.push_back(again);
    } else {
      notes_.push_back("control re-acquired: holding on the autopilot until the operator commands");
    }
  }

  if (in.airborne) {
    Failsafe cause = Failsafe::kGcsLink;
    const Action need = required_action(in, &cause);
    if (need >= Action::kHold && (!engaged_ || need > engaged_->action)) {
      const bool stop = cause == Failsafe::kEstimatorDiverged ||
                        (cause == Failsafe::kEstimatorUnhealthy && need == Action::kLand);
      FailsafeEvent e{cause, need, stop, conditions_[static_cast<int>(cause)].reason, now};
      notes_.push_back(std::string("failsafe ") + failsafe_name(cause) + ": " + action_name(need) + " (" +
                       e.reason + ")");
      engaged_ = e;
      events.push_back(std::move(e));
    }
  } else if (in.on_ground && engaged_) {
    notes_.push_back(std::string("failsafe ") + failsafe_name(engaged_->cause) + " cleared: on the ground");
    engaged_.reset();
    stopped_ = false;
  }
  return events;
}

void SafetyMonitor::set_mission_fence(const missions::Geofence* fence, const Eigen::Vector2d& home_w_m,
                                      const std::string& mission_name) {
  if (fence) {
    mission_fence_ = *fence;
  } else {
    mission_fence_.reset();
  }
  mission_home_w_m_ = home_w_m;
  mission_name_ = mission_name;
}

std::string SafetyMonitor::mission_fence_breach(const Eigen::Vector3d& p) const {
  const missions::Geofence& m = *mission_fence_;
  const std::string who = "mission '" + mission_name_ + "' fence: ";
  if (p.z() > m.max_height_m) return who + format("height %.2f m > %.2f m", p.z(), m.max_height_m);
  const double d_m = (p.head<2>() - mission_home_w_m_).norm();
  if (d_m > m.max_distance_m) return who + format("%.2f m from its home > %.2f m", d_m, m.max_distance_m);
  if (!m.polygon_contains(p.head<2>())) {
    return who + format("(%.2f, %.2f) outside its polygon", p.x(), p.y());
  }
  return "";
}

std::vector<PrearmFailure> SafetyMonitor::prearm_failures() const {
  const SafetyInputs& in = last_;
  const PrearmOptions& p = options_.prearm;
  std::vector<PrearmFailure> out;
  if (!in.autopilot_link_up) out.push_back({"autopilot", "no N1 telemetry"});
  else if (in.broadcast_rate_hz < p.min_broadcast_rate_hz) {
    out.push_back({"autopilot", format("N1 telemetry at %.1f Hz < %.1f Hz", in.broadcast_rate_hz,
                                       p.min_broadcast_rate_hz)});
  }
  if (!in.battery_valid || !std::isfinite(in.battery_pct)) {
    out.push_back({"battery", "battery level unknown"});
  } else if (in.battery_pct < p.min_battery_pct) {
    out.push_back({"battery", format("battery %.0f %% < %.0f %%", in.battery_pct, p.min_battery_pct)});
  }
  if (in.position_control) {
    if (p.require_calibration && !in.calibration_present) {
      out.push_back({"calibration", "no actuator calibration loaded (kestreld --calibration)"});
    }
    if (p.require_calibration && in.calibration_present) {
      for (const std::string& why : in.calibration_problems) {
        out.push_back({"calibration", "stale calibration: " + why});
      }
    }
    bool diverged = false;
    if (p.require_estimator) {
      if (auto why = estimator_problem(in, &diverged)) out.push_back({"estimator", "estimator: " + *why});
    }
  }
  const GeofenceOptions& g = options_.geofence;
  if (g.enabled) {
    if (!(g.max_height_m > 0.0 && g.max_distance_m > 0.0)) {
      out.push_back({"geofence", "geofence invalid"});
    }
    if (in.p_w_m && in.p_w_m->head<2>().norm() > g.max_distance_m) {
      out.push_back({"geofence", "outside the geofence"});
    }
  }
  for (Failsafe f : {Failsafe::kBatteryCritical, Failsafe::kGeofence, Failsafe::kEstimatorDiverged}) {
    if (is_active(f)) {
      out.push_back({"failsafe", std::string(failsafe_name(f)) + ": " +
                                     conditions_[static_cast<int>(f)].reason});
    }
  }
  return out;
}

std::optional<std::string> SafetyMonitor::gate(CommandIntent intent, int64_t now_ns) {
  if (intent == CommandIntent::kOther) return std::nullopt;
  if (intent == CommandIntent::kTakeOff) {
    const std::vector<PrearmFailure> failures = prearm_failures();
    if (!failures.empty()) {
      std::string why = "take-off refused: pre-arm checks failed: ";
      for (size_t i = 0; i < failures.size(); ++i) why += (i ? "; " : "") + failures[i].reason;
      return why;
    }
  }
  // A heartbeat that arrived with this command counts (the last step may predate it).
  if (is_active(Failsafe::kGcsLink) && last_heartbeat_ns_ >= 0 &&
      time::to_s(now_ns - last_heartbeat_ns_) <= options_.gcs_link.hold_after_s) {
    set_condition(Failsafe::kGcsLink, false, "", now_ns);
  }
  SafetyInputs in = last_;
  in.now_ns = now_ns;
  Failsafe cause = Failsafe::kGcsLink;
  const Action need = required_action(in, &cause);
  if (need >= Action::kHold && intent_severity(intent) < need) {
    return std::string("failsafe ") + failsafe_name(cause) + " (" + action_name(need) + "): " +
           conditions_[static_cast<int>(cause)].reason + "; only commands at least as safe as " +
           action_name(need) + " are accepted until it clears";
  }
  if (engaged_ && need < Action::kHold) {
    notes_.push_back(std::string("operator confirmed: failsafe ") + failsafe_name(engaged_->cause) + " cleared");
    engaged_.reset();
    stopped_ = false;
  }
  return std::nullopt;
}

std::string SafetyMonitor::state_name() const {
  if (!engaged_) return "none";
  if (engaged_->stop_position_control && engaged_->action == Action::kHold) return "autopilot_hold";
  return action_name(engaged_->action);
}

std::vector<Failsafe> SafetyMonitor::active() const {
  std::vector<Failsafe> out;
  for (int i = 0; i < kFailsafeCount; ++i) {
    if (conditions_[i].active) out.push_back(static_cast<Failsafe>(i));
  }
  return out;
}

std::string SafetyMonitor::summary() const {
  std::string s;
  if (engaged_) s = std::string(failsafe_name(engaged_->cause)) + ": " + state_name() + " (" + engaged_->reason + ")";
  for (Failsafe f : active()) {
    if (engaged_ && engaged_->cause == f) continue;
    s += (s.empty() ? "" : "; ") + std::string(failsafe_name(f)) + ": " + conditions_[static_cast<int>(f)].reason;
  }
  return s;
}

std::vector<std::string> SafetyMonitor::take_notes() { return std::exchange(notes_, {}); }

}  // namespace kestrel::safety

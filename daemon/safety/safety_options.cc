#include "daemon/safety/safety_options.h"

#include <cmath>
#include <stdexcept>

namespace kestrel::safety {
namespace {

void require(bool ok, const std::string& key, const std::string& what) {
  if (!ok) throw std::invalid_argument(key + ": " + what);
}
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool percent(double v) { return std::isfinite(v) && v >= 0.0 && v <= 100.0; }

const config::Range kPositive = config::Range::greater_than(0.0);
const config::Range kPercent{0.0, 100.0};

}  // namespace

const char* action_name(Action a) {
  switch (a) {
    case Action::kReport: return "report";
    case Action::kHold: return "hold";
    case Action::kReturn: return "return";
    case Action::kLand: return "land";
  }
  return "unknown";
}

const config::EnumNames<Action>& action_names() {
  static const config::EnumNames<Action> names = {
      {"report", Action::kReport}, {"hold", Action::kHold}, {"return", Action::kReturn}, {"land", Action::kLand}};
  return names;
}

void SafetyOptions::validate() const {
  require(positive(gcs_link.hold_after_s), "gcs_link.hold_after_s", "must be > 0");
  require(positive(gcs_link.land_after_s) && gcs_link.land_after_s > gcs_link.hold_after_s,
          "gcs_link.land_after_s", "must be > hold_after_s");
  require(positive(estimator.max_age_s), "estimator.max_age_s", "must be > 0");
  require(positive(estimator.max_position_std_m), "estimator.max_position_std_m", "must be > 0");
  require(positive(estimator.diverged_position_std_m) &&
              estimator.diverged_position_std_m > estimator.max_position_std_m,
          "estimator.diverged_position_std_m", "must be > max_position_std_m");
  require(positive(estimator.max_innovation_ratio), "estimator.max_innovation_ratio", "must be > 0");
  require(std::isfinite(estimator.hold_s) && estimator.hold_s >= 0.0, "estimator.hold_s", "must be >= 0");
  require(percent(battery.low_pct), "battery.low_pct", "must be in [0, 100]");
  require(percent(battery.critical_pct) && battery.critical_pct < battery.low_pct, "battery.critical_pct",
          "must be in [0, low_pct)");
  require(battery.critical_action >= battery.low_action, "battery.critical_action",
          "must be at least as severe as low_action");
  require(positive(geofence.max_height_m), "geofence.max_height_m", "must be > 0");
  require(positive(geofence.max_distance_m), "geofence.max_distance_m", "must be > 0");
  require(positive(attitude.max_tilt_deg) && attitude.max_tilt_deg < 90.0, "attitude.max_tilt_deg",
          "must be in (0, 90)");
  require(std::isfinite(attitude.for_s) && attitude.for_s >= 0.0, "attitude.for_s", "must be >= 0");
  require(positive(tracking.max_error_m), "tracking.max_error_m", "must be > 0");
  require(std::isfinite(tracking.for_s) && tracking.for_s >= 0.0, "tracking.for_s", "must be >= 0");
  require(std::isfinite(prearm.min_broadcast_rate_hz) && prearm.min_broadcast_rate_hz >= 0.0,
          "prearm.min_broadcast_rate_hz", "must be >= 0");
  require(percent(prearm.min_battery_pct), "prearm.min_battery_pct", "must be in [0, 100]");
  require(std::isfinite(prearm.max_calibration_age_days), "prearm.max_calibration_age_days",
          "must be a number (<= 0: no limit)");
}

SafetyOptions SafetyOptions::load(config::Reader r) {
  SafetyOptions o;
  {
    config::Reader g = r.optional_child("gcs_link");
    o.gcs_link.enabled = g.optional<bool>("enabled", o.gcs_link.enabled);
    o.gcs_link.hold_after_s = g.optional<double>("hold_after_s", o.gcs_link.hold_after_s, kPositive);
    o.gcs_link.land_after_s = g.optional<double>("land_after_s", o.gcs_link.land_after_s, kPositive);
    if (!(o.gcs_link.land_after_s > o.gcs_link.hold_after_s)) {
      throw g.error("land_after_s", "must be > hold_after_s");
    }
  }
  {
    config::Reader e = r.optional_child("estimator");
    EstimatorOptions& x = o.estimator;
    x.enabled = e.optional<bool>("enabled", x.enabled);
    x.max_age_s = e.optional<double>("max_age_s", x.max_age_s, kPositive);
    x.max_position_std_m = e.optional<double>("max_position_std_m", x.max_position_std_m, kPositive);
    x.diverged_position_std_m = e.optional<double>("diverged_position_std_m", x.diverged_position_std_m, kPositive);
    x.max_innovation_ratio = e.optional<double>("max_innovation_ratio", x.max_innovation_ratio, kPositive);
    x.hold_s = e.optional<double>("hold_s", x.hold_s, config::Range::at_least(0.0));
    if (!(x.diverged_position_std_m > x.max_position_std_m)) {
      throw e.error("diverged_position_std_m", "must be > max_position_std_m");
    }
  }
  {
    config::Reader a = r.optional_child("autopilot");
    o.autopilot.enabled = a.optional<bool>("enabled", o.autopilot.enabled);
  }
  {
    config::Reader b = r.optional_child("battery");
    BatteryOptions& x = o.battery;
    x.enabled = b.optional<bool>("enabled", x.enabled);
    x.low_pct = b.optional<double>("low_pct", x.low_pct, kPercent);
    x.low_action = b.optional_enum("low_action", x.low_action, action_names());
    x.critical_pct = b.optional<double>("critical_pct", x.critical_pct, kPercent);
    x.critical_action = b.optional_enum("critical_action", x.critical_action, action_names());
    if (!(x.critical_pct < x.low_pct)) throw b.error("critical_pct", "must be < low_pct");
    if (x.critical_action < x.low_action) {
      throw b.error("critical_action", "must be at least as severe as low_action");
    }
  }
  {
    config::Reader g = r.optional_child("geofence");
    GeofenceOptions& x = o.geofence;
    x.enabled = g.optional<bool>("enabled", x.enabled);
    x.max_height_m = g.optional<double>("max_height_m", x.max_height_m, kPositive);
    x.max_distance_m = g.optional<double>("max_distance_m", x.max_distance_m, kPositive);
    x.action = g.optional_enum("action", x.action, action_names());
  }
  {
    config::Reader a = r.optional_child("attitude");
    AttitudeOptions& x = o.attitude;
    x.enabled = a.optional<bool>("enabled", x.enabled);
    x.max_tilt_deg = a.optional<double>("max_tilt_deg", x.max_tilt_deg, config::Range{0.0, 90.0, true, true});
    x.for_s = a.optional<double>("for_s", x.for_s, config::Range::at_least(0.0));
    x.action = a.optional_enum("action", x.action, action_names());
  }
  {
    config::Reader t = r.optional_child("tracking");
    TrackingOptions& x = o.tracking;
    x.enabled = t.optional<bool>("enabled", x.enabled);
    x.max_error_m = t.optional<double>("max_error_m", x.max_error_m, kPositive);
    x.for_s = t.optional<double>("for_s", x.for_s, config::Range::at_least(0.0));
    x.action = t.optional_enum("action", x.action, action_names());
  }
  {
    config::Reader p = r.optional_child("prearm");
    PrearmOptions& x = o.prearm;
    x.require_calibration = p.optional<bool>("require_calibration", x.require_calibration);
    x.require_estimator = p.optional<bool>("require_estimator", x.require_estimator);
    x.min_broadcast_rate_hz =
        p.optional<double>("min_broadcast_rate_hz", x.min_broadcast_rate_hz, config::Range::at_least(0.0));
    x.min_battery_pct = p.optional<double>("min_battery_pct", x.min_battery_pct, kPercent);
    x.max_calibration_age_days = p.optional<double>("max_calibration_age_days", x.max_calibration_age_days);
    x.require_procedure_calibration =
        p.optional<bool>("require_procedure_calibration", x.require_procedure_calibration);
  }
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw r.error("", e.what());
  }
  return o;
}

void SafetyOptions::save(config::Writer w) const {
  config::Writer g = w.child("gcs_link");
  g.set("enabled", gcs_link.enabled);
  g.set("hold_after_s", gcs_link.hold_after_s);
  g.set("land_after_s", gcs_link.land_after_s);
  config::Writer e = w.child("estimator");
  e.set("enabled", estimator.enabled);
  e.set("max_age_s", estimator.max_age_s);
  e.set("max_position_std_m", estimator.max_position_std_m);
  e.set("diverged_position_std_m", estimator.diverged_position_std_m);
  e.set("max_innovation_ratio", estimator.max_innovation_ratio);
  e.set("hold_s", estimator.hold_s);
  w.child("autopilot").set("enabled", autopilot.enabled);
  config::Writer b = w.child("battery");
  b.set("enabled", battery.enabled);
  b.set("low_pct", battery.low_pct);
  b.set_enum("low_action", battery.low_action, action_names());
  b.set("critical_pct", battery.critical_pct);
  b.set_enum("critical_action", battery.critical_action, action_names());
  config::Writer f = w.child("geofence");
  f.set("enabled", geofence.enabled);
  f.set("max_height_m", geofence.max_height_m);
  f.set("max_distance_m", geofence.max_distance_m);
  f.set_enum("action", geofence.action, action_names());
  config::Writer a = w.child("attitude");
  a.set("enabled", attitude.enabled);
  a.set("max_tilt_deg", attitude.max_tilt_deg);
  a.set("for_s", attitude.for_s);
  a.set_enum("action", attitude.action, action_names());
  config::Writer t = w.child("tracking");
  t.set("enabled", tracking.enabled);
  t.set("max_error_m", tracking.max_error_m);
  t.set("for_s", tracking.for_s);
  t.set_enum("action", tracking.action, action_names());
  config::Writer p = w.child("prearm");
  p.set("require_calibration", prearm.require_calibration);
  p.set("require_estimator", prearm.require_estimator);
  p.set("min_broadcast_rate_hz", prearm.min_broadcast_rate_hz);
  p.set("min_battery_pct", prearm.min_battery_pct);
  p.set("max_calibration_age_days", prearm.max_calibration_age_days);
  p.set("require_procedure_calibration", prearm.require_procedure_calibration);
}

namespace {
SafetyOptions load_root(const config::Node& node) {
  config::Reader r = node.reader();
  SafetyOptions o = SafetyOptions::load(r);
  r.finish();
  return o;
}
}  // namespace

SafetyOptions load_safety_options(const std::string& path) { return load_root(config::load_file(path)); }

SafetyOptions parse_safety_options(const std::string& yaml_text, const std::string& source_name) {
  return load_root(config::load_string(yaml_text, source_name));
}

}  // namespace kestrel::safety

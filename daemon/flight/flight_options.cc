#include "daemon/flight/flight_options.h"

#include <cmath>
#include <stdexcept>

#include "common/config/checks.h"

namespace kestrel::flight {
namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  config::require<std::invalid_argument>(ok, "flight", field, what);
}
using config::finite_positive;

FlightOptions load_root(const config::Node& node) {
  config::Reader r = node.reader();
  FlightOptions o = FlightOptions::load(r);
  r.finish();
  return o;
}

}  // namespace

void FlightOptions::validate() const {
  require(finite_positive(odometry_timeout_s) && odometry_timeout_s <= 1.0, "odometry_timeout_s",
          "must be in (0, 1] s");
  require(finite_positive(goto_max_speed_mps), "goto.max_speed_mps", "must be > 0");
  require(finite_positive(goto_max_accel_mps2), "goto.max_accel_mps2", "must be > 0");
  require(finite_positive(goto_max_yaw_rate_radps), "goto.max_yaw_rate_radps", "must be > 0");
  require(finite_positive(position_tolerance_m), "goto.position_tolerance_m", "must be > 0");
  require(finite_positive(yaw_tolerance_deg), "goto.yaw_tolerance_deg", "must be > 0");
  require(std::isfinite(settle_s) && settle_s >= 0.0, "goto.settle_s", "must be >= 0");
  require(std::isfinite(geofence_min_height_m), "geofence.min_height_m", "must be finite");
  require(std::isfinite(geofence_max_height_m) && geofence_max_height_m > geofence_min_height_m,
          "geofence.max_height_m", "must be > min_height_m");
  require(finite_positive(geofence_max_distance_m), "geofence.max_distance_m", "must be > 0");
}

FlightOptions FlightOptions::load(config::Reader r) {
  FlightOptions o;
  o.odometry_timeout_s = r.optional<double>("odometry_timeout_s", o.odometry_timeout_s);
  o.step_on_new_pose = r.optional<bool>("step_on_new_pose", o.step_on_new_pose);
  config::Reader g = r.optional_child("goto");
  o.goto_max_speed_mps = g.optional<double>("max_speed_mps", o.goto_max_speed_mps);
  o.goto_max_accel_mps2 = g.optional<double>("max_accel_mps2", o.goto_max_accel_mps2);
  o.goto_max_yaw_rate_radps = g.optional<double>("max_yaw_rate_radps", o.goto_max_yaw_rate_radps);
  o.position_tolerance_m = g.optional<double>("position_tolerance_m", o.position_tolerance_m);
  o.yaw_tolerance_deg = g.optional<double>("yaw_tolerance_deg", o.yaw_tolerance_deg);
  o.settle_s = g.optional<double>("settle_s", o.settle_s);
  config::Reader f = r.optional_child("geofence");
  o.geofence_min_height_m = f.optional<double>("min_height_m", o.geofence_min_height_m);
  o.geofence_max_height_m = f.optional<double>("max_height_m", o.geofence_max_height_m);
  o.geofence_max_distance_m = f.optional<double>("max_distance_m", o.geofence_max_distance_m);
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw r.error("", e.what());
  }
  return o;
}

void FlightOptions::save(config::Writer w) const {
  w.set("odometry_timeout_s", odometry_timeout_s);
  w.set("step_on_new_pose", step_on_new_pose);
  config::Writer g = w.child("goto");
  g.set("max_speed_mps", goto_max_speed_mps);
  g.set("max_accel_mps2", goto_max_accel_mps2);
  g.set("max_yaw_rate_radps", goto_max_yaw_rate_radps);
  g.set("position_tolerance_m", position_tolerance_m);
  g.set("yaw_tolerance_deg", yaw_tolerance_deg);
  g.set("settle_s", settle_s);
  config::Writer f = w.child("geofence");
  f.set("min_height_m", geofence_min_height_m);
  f.set("max_height_m", geofence_max_height_m);
  f.set("max_distance_m", geofence_max_distance_m);
}

FlightOptions load_flight_options(const std::string& path) { return load_root(config::load_file(path)); }

FlightOptions parse_flight_options(const std::string& yaml_text, const std::string& source_name) {
  return load_root(config::load_string(yaml_text, source_name));
}

}  // namespace kestrel::flight

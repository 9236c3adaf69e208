// Range, conflict, geofence and feasibility checks of a mission, and its planning.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <stdexcept>

#include "missions/format/mission.h"

namespace kestrel::missions {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kTrajectoryFenceDt_s = 0.02;
constexpr double kFeasibilityDt_s = 0.005;

std::string number_text(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", x);
  return buffer;
}

std::string wp_path(size_t i) { return "waypoints[" + std::to_string(i) + "]"; }

class Checker {
 public:
  Checker(const Mission& m, std::vector<Diagnostic>& out) : m_(m), out_(out) {}

  void report(DiagnosticKind kind, const std::string& path, std::string message) {
    out_.push_back({kind, m_.location_of(path), std::move(message), false});
  }
  bool usable(const std::string& path) const { return m_.unusable_fields.count(path) == 0; }

  // Reports a non-finite or out-of-range value; true when the value is usable and valid.
  bool number(const std::string& path, double value, const config::Range& range) {
    if (!usable(path)) return false;
    if (!std::isfinite(value)) {
      report(DiagnosticKind::kNotFinite, path,
             std::string(std::isnan(value) ? "NaN" : "infinity") + " is not a valid value");
      return false;
    }
    if (!range.contains(value)) {
      report(DiagnosticKind::kOutOfRange, path,
             number_text(value) + " is out of range " + range.describe());
      return false;
    }
    return true;
  }
  bool vector(const std::string& path, const Eigen::VectorXd& v, const config::Range& range) {
    if (!usable(path)) return false;
    bool ok = true;
    for (int i = 0; i < v.size(); ++i) {
      ok = number(path + "[" + std::to_string(i) + "]", v(i), range) && ok;
    }
    return ok;
  }

  void run() {
    using R = MissionRanges;
    const config::Range coordinate(-R::kMaxCoordinate_m, R::kMaxCoordinate_m);
    const config::Range angle_deg(-360.0, 360.0);

    if (usable("name") && m_.name.empty()) {
      report(DiagnosticKind::kOutOfRange, "name", "must not be empty");
    }
    if (usable("frame") && m_.frame != "world") {
      report(DiagnosticKind::kOutOfRange, "frame",
             "'" + m_.frame + "' is not supported (only 'world': z up, metres)");
    }
    const bool takeoff_ok = number("takeoff_height_m", m_.takeoff_height_m,
                                   config::Range(R::kMinHeight_m, R::kMaxFenceHeight_m));
    bool home_ok = usable("home");
    home_ok = number("home.x", m_.home_w_m.x(), coordinate) && home_ok;
    home_ok = number("home.y", m_.home_w_m.y(), coordinate) && home_ok;
    bool plan_ok = usable("limits") && usable("reference") && usable("yaw_mode") && takeoff_ok &&
                   home_ok;
    plan_ok = number("home.yaw_deg", m_.home_yaw_deg, angle_deg) && plan_ok;
    const bool speed_ok = number("limits.max_speed_mps", m_.limits.max_speed_mps,
                                 config::Range(0.0, R::kMaxSpeed_mps, true));
    const bool accel_ok = number("limits.max_accel_mps2", m_.limits.max_accel_mps2,
                                 config::Range(0.0, R::kMaxAccel_mps2, true));
    const bool yaw_rate_ok = number("limits.max_yaw_rate_degps", m_.limits.max_yaw_rate_degps,
                                    config::Range(0.0, R::kMaxYawRate_degps, true));
    plan_ok = plan_ok && speed_ok && accel_ok && yaw_rate_ok;

    bool fence_ok = usable("geofence");
    fence_ok = number("geofence.max_height_m", m_.geofence.max_height_m,
                      config::Range(0.0, R::kMaxFenceHeight_m, true)) && fence_ok;
    fence_ok = number("geofence.max_distance_m", m_.geofence.max_distance_m,
                      config::Range(0.0, R::kMaxCoordinate_m, true)) && fence_ok;
    bool polygon_ok = usable("geofence.polygon");
    const auto& poly = m_.geofence.polygon_w_m;
    for (size_t i = 0; i < poly.size(); ++i) {
      polygon_ok = vector("geofence.polygon[" + std::to_string(i) + "]", poly[i], coordinate) &&
                   polygon_ok;
    }
    if (polygon_ok && !poly.empty()) {
      double area2 = 0.0;
      for (size_t i = 0; i < poly.size(); ++i) {
        const auto& a = poly[i];
        const auto& b = poly[(i + 1) % poly.size()];
        area2 += a.x() * b.y() - b.x() * a.y();
      }
      if (poly.size() < 3 || std::abs(area2) < 1e-6) {
        report(DiagnosticKind::kOutOfRange, "geofence.polygon",
               "needs at least 3 vertices enclosing a non-zero area (got " +
                   std::to_string(poly.size()) + " vertices)");
        polygon_ok = false;
      }
    }
    fence_ok = fence_ok && polygon_ok;

    if (usable("repeat") &&
        (m_.repeat < 1 || m_.repeat > R::kMaxRepeat)) {
      report(DiagnosticKind::kOutOfRange, "repeat",
             std::to_string(m_.repeat) + " is out of range [1, " + std::to_string(R::kMaxRepeat) +
                 "]");
    }

    // Waypoints.
    bool waypoints_ok = usable("waypoints");
    if (usable("waypoints") && m_.waypoints.empty()) {
      report(DiagnosticKind::kOutOfRange, "waypoints", "needs at least one waypoint");
      waypoints_ok = false;
    }
    if (static_cast<int>(m_.waypoints.size()) > R::kMaxWaypoints) {
      report(DiagnosticKind::kOutOfRange, "waypoints",
             "more than " + std::to_string(R::kMaxWaypoints) + " waypoints");
      waypoints_ok = false;
    }
    const bool step = m_.reference == ReferenceMode::kStep;
    std::vector<bool> position_ok(m_.waypoints.size(), false);
    outside_.assign(m_.waypoints.size(), false);
    for (size_t i = 0; i < m_.waypoints.size(); ++i) {
      const MissionWaypoint& w = m_.waypoints[i];
      const std::string p = wp_path(i);
      bool ok = usable(p);
      if (!ok) {
        waypoints_ok = false;
        continue;
      }
      bool pos = number(p + ".x", w.p_w_m.x(), coordinate);
      pos = number(p + ".y", w.p_w_m.y(), coordinate) && pos;
      pos = number(p + ".z", w.p_w_m.z(), config::Range(R::kMinHeight_m, R::kMaxFenceHeight_m)) &&
            pos;
      position_ok[i] = pos;
      ok = pos;
      if (w.yaw_deg) ok = number(p + ".yaw_deg", *w.yaw_deg, angle_deg) && ok;
      ok = number(p + ".hold_s", w.hold_s, config::Range(0.0, R::kMaxHold_s)) && ok;
      if (!usable(p + ".yaw_deg")) ok = false;
      const bool last = i + 1 == m_.waypoints.size();
      for (const auto& [key, value, limit, limit_ok, limit_name] :
           {std::tuple{"velocity", w.v_w_mps, m_.limits.max_speed_mps, speed_ok,
                       "limits.max_speed_mps"},
            std::tuple{"acceleration", w.a_w_mps2, m_.limits.max_accel_mps2, accel_ok,
                       "limits.max_accel_mps2"}}) {
        const std::string field = p + "." + key;
        if (!usable(field)) {
          ok = false;
          continue;
        }
        if (!value) continue;
        if (!vector(field, *value, config::Range())) {
          ok = false;
          continue;
        }
        if (limit_ok && value->norm() > limit) {
          report(DiagnosticKind::kOutOfRange, field,
                 "magnitude " + number_text(value->norm()) + " exceeds " + limit_name + " (" +
                     number_text(limit) + ")");
          ok = false;
        }
        std::string conflict;
        if (step) conflict = "cannot be given with reference: step";
        else if (w.hold_s > 0.0) conflict = "cannot be given at a hold (holds are reached at rest)";
        else if (last) conflict = "cannot be given at the last waypoint (the mission ends at rest)";
        if (!conflict.empty()) {
          report(DiagnosticKind::kConflict, field, conflict);
          ok = false;
        }
      }
      if (step && usable(p + ".hold_s") && !(w.hold_s > 0.0)) {
        report(DiagnosticKind::kConflict, p + ".hold_s",
               "reference: step needs hold_s > 0 at every waypoint");
        ok = false;
      }
      waypoints_ok = waypoints_ok && ok;
    }

    // Geofence: take-off, home, waypoints.
    if (fence_ok) {
      if (takeoff_ok && m_.takeoff_height_m > m_.geofence.max_height_m) {
        report(DiagnosticKind::kOutsideGeofence, "takeoff_height_m",
               number_text(m_.takeoff_height_m) + " is above geofence.max_height_m (" +
                   number_text(m_.geofence.max_height_m) + ")");
      }
      if (home_ok && !m_.geofence.polygon_contains(m_.home_w_m)) {
        report(DiagnosticKind::kOutsideGeofence, usable("home") && m_.locations.count("home")
                                                     ? "home"
                                                     : "geofence.polygon",
               "the home position (" + number_text(m_.home_w_m.x()) + ", " +
                   number_text(m_.home_w_m.y()) + ") is outside geofence.polygon");
      }
      for (size_t i = 0; i < m_.waypoints.size(); ++i) {
        if (!position_ok[i]) continue;
        const Eigen::Vector3d& p = m_.waypoints[i].p_w_m;
        const std::string path = wp_path(i);
        if (p.z() > m_.geofence.max_height_m) {
          outside_[i] = true;
          report(DiagnosticKind::kOutsideGeofence, path + ".z",
                 number_text(p.z()) + " is above geofence.max_height_m (" +
                     number_text(m_.geofence.max_height_m) + ")");
        }
        if (home_ok) {
          const double d = (p.head<2>() - m_.home_w_m).norm();
          if (d > m_.geofence.max_distance_m) {
            outside_[i] = true;
            report(DiagnosticKind::kOutsideGeofence, path,
                   "horizontal distance from home " + number_text(d) +
                       " m exceeds geofence.max_distance_m (" +
                       number_text(m_.geofence.max_distance_m) + ")");
          }
        }
        if (!m_.geofence.polygon_contains(p.head<2>())) {
          outside_[i] = true;
          report(DiagnosticKind::kOutsideGeofence, path,
                 "(" + number_text(p.x()) + ", " + number_text(p.y()) +
                     ") is outside geofence.polygon");
        }
      }
    }

    // The planned trajectory: feasibility and geofence along the path.
    if (!(plan_ok && waypoints_ok && usable("repeat") && m_.repeat >= 1 &&
          m_.repeat <= R::kMaxRepeat)) {
      return;
    }
    MissionPlan plan;
    try {
      plan = plan_mission(m_);
    } catch (const std::exception& e) {
      report(DiagnosticKind::kInfeasibleSegment, "waypoints",
             std::string("the trajectory cannot be planned: ") + e.what());
      return;
    }
    auto from_index = [&](int segment) {
      const int to = plan.segment_waypoint[segment];
      for (int s = segment - 1; s >= 0; --s) {
        if (!plan.trajectory.segments()[s].is_hold || plan.segment_waypoint[s] != to) {
          return plan.segment_waypoint[s];
        }
      }
      return -1;
    };
    auto segment_from = [&](int segment) {
      const int to = plan.segment_waypoint[segment];
      const int from = from_index(segment);
      const std::string from_text = from < 0 ? "the take-off point" : wp_path(from);
      return "segment from " + from_text + " to " + wp_path(to);
    };
    if (m_.reference == ReferenceMode::kTrajectory) {
      const auto violations =
          check_feasibility(plan.trajectory, vehicle_limits(m_), kFeasibilityDt_s);
      std::map<std::pair<int, int>, bool> seen;  // (waypoint, kind): report each once
      for (const auto& v : violations) {
        const int wp = plan.segment_waypoint[v.segment];
        if (!seen.emplace(std::pair{wp, static_cast<int>(v.kind)}, true).second) continue;
        std::string text = "infeasible " + segment_from(v.segment) + ": " + v.describe(false);
        report(DiagnosticKind::kInfeasibleSegment, wp < 0 ? "takeoff_height_m" : wp_path(wp), text);
      }
    }
    if (!fence_ok) return;
    std::map<std::pair<int, int>, bool> seen;
    for (const auto& s : plan.trajectory.sample_uniform(kTrajectoryFenceDt_s)) {
      const int wp = plan.segment_waypoint[s.segment];
      // A segment to or from a waypoint that is itself outside has been reported already.
      const int from = from_index(s.segment);
      if ((wp >= 0 && outside_[wp]) || (from >= 0 && outside_[from])) continue;
      const std::string path = wp < 0 ? "takeoff_height_m" : wp_path(wp);
      auto once = [&](int what, const std::string& message) {
        if (seen.emplace(std::pair{wp, what}, true).second) {
          report(DiagnosticKind::kOutsideGeofence, path,
                 "the trajectory (" + segment_from(s.segment) + ") " + message);
        }
      };
      if (s.p_w_m.z() > m_.geofence.max_height_m + 1e-6) {
        once(0, "climbs to " + number_text(s.p_w_m.z()) + " m at t=" + number_text(s.t_s) +
                    " s, above geofence.max_height_m (" + number_text(m_.geofence.max_height_m) +
                    ")");
      }
      const double d = (s.p_w_m.head<2>() - m_.home_w_m).norm();
      if (d > m_.geofence.max_distance_m + 1e-6) {
        once(1, "reaches " + number_text(d) + " m from home at t=" + number_text(s.t_s) +
                    " s, beyond geofence.max_distance_m (" +
                    number_text(m_.geofence.max_distance_m) + ")");
      }
      if (!m_.geofence.polygon_contains(s.p_w_m.head<2>())) {
        once(2, "leaves geofence.polygon at t=" + number_text(s.t_s) + " s (" +
                    number_text(s.p_w_m.x()) + ", " + number_text(s.p_w_m.y()) + ")");
      }
    }
  }

 private:
  const Mission& m_;
  std::vector<Diagnostic>& out_;
  std::vector<bool> outside_;  // per waypoint: itself outside the geofence (reported)
};

}  // namespace

const char* to_string(DiagnosticKind kind) {
  switch (kind) {
    case DiagnosticKind::kIo: return "io";
    case DiagnosticKind::kSyntax: return "syntax";
    case DiagnosticKind::kMissingField: return "missing field";
    case DiagnosticKind::kUnknownKey: return "unknown key";
    case DiagnosticKind::kWrongType: return "wrong type";
    case DiagnosticKind::kNotFinite: return "not finite";
    case DiagnosticKind::kOutOfRange: return "out of range";
    case DiagnosticKind::kConflict: return "conflict";
    case DiagnosticKind::kOutsideGeofence: return "outside geofence";
    case DiagnosticKind::kInfeasibleSegment: return "infeasible segment";
    case DiagnosticKind::kUnsupported: return "unsupported";
  }
  return "unknown";
}

const char* to_string(BreachAction a) {
  switch (a) {
    case BreachAction::kHold: return "hold";
    case BreachAction::kLand: return "land";
    case BreachAction::kReturn: return "return";
  }
  return "land";
}
const char* to_string(EndAction a) { return a == EndAction::kHold ? "hold" : "land"; }
const char* to_string(ReferenceMode m) { return m == ReferenceMode::kStep ? "step" : "trajectory"; }
const char* to_string(YawMode m) { return m == YawMode::kFaceTravel ? "face_travel" : "given"; }

std::string Diagnostic::to_string() const {
  return config::format_location(where) + message + (warning ? " (warning)" : "");
}

config::Location Mission::location_of(const std::string& field_path) const {
  std::string path = field_path;
  while (true) {
    if (auto it = locations.find(path); it != locations.end()) {
      config::Location l = it->second;
      l.key_path = field_path;
      return l;
    }
    if (path.empty()) break;
    const size_t cut = path.find_last_of(".[");
    path = cut == std::string::npos ? "" : path.substr(0, cut);
  }
  config::Location l;
  l.file = source_file;
  l.key_path = field_path;
  return l;
}

bool Geofence::polygon_contains(const Eigen::Vector2d& p) const {
  const size_t n = polygon_w_m.size();
  if (n < 3) return true;
  bool inside = false;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = polygon_w_m[i];
    const Eigen::Vector2d& b = polygon_w_m[j];
    // On the boundary: inside.
    const Eigen::Vector2d ab = b - a;
    const Eigen::Vector2d ap = p - a;
    const double cross = ab.x() * ap.y() - ab.y() * ap.x();
    const double dot = ab.dot(ap);
    if (std::abs(cross) <= 1e-9 * (1.0 + ab.norm()) && dot >= 0.0 && dot <= ab.squaredNorm()) {
      return true;
    }
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x_cross = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x_cross) inside = !inside;
    }
  }
  return inside;
}

bool MissionLoadResult::ok() const {
  if (!mission) return false;
  return std::none_of(diagnostics.begin(), diagnostics.end(),
                      [](const Diagnostic& d) { return !d.warning; });
}

std::string MissionLoadResult::report() const {
  std::string out;
  for (const auto& d : diagnostics) out += d.to_string() + "\n";
  return out;
}

std::vector<Diagnostic> check_mission(const Mission& mission) {
  std::vector<Diagnostic> out;
  Checker(mission, out).run();
  return out;
}

PlannerOptions planner_options(const Mission& m) {
  PlannerOptions o;
  o.limits.max_speed_mps = m.limits.max_speed_mps;
  o.limits.max_accel_mps2 = m.limits.max_accel_mps2;
  o.limits.max_yaw_rate_radps = m.limits.max_yaw_rate_degps * kDegToRad;
  o.yaw_mode = m.yaw_mode;
  o.tighten = true;
  o.refine_times = true;
  return o;
}

VehicleLimits vehicle_limits(const Mission& m) {
  VehicleLimits v;  // tilt 28 deg, thrust 5..20 m/s^2 (facts file)
  v.max_speed_mps = m.limits.max_speed_mps;
  v.max_accel_mps2 = m.limits.max_accel_mps2;
  v.max_yaw_rate_radps = m.limits.max_yaw_rate_degps * kDegToRad;
  v.min_height_m = MissionRanges::kMinTrajectoryHeight_m;
  // The upper height bound is the geofence's, checked along the path by check_mission.
  return v;
}

MissionPlan plan_mission(const Mission& m) {
  if (m.waypoints.empty()) throw std::invalid_argument("plan_mission: no waypoints");
  if (m.repeat < 1) throw std::invalid_argument("plan_mission: repeat must be >= 1");
  MissionPlan plan;
  std::vector<Waypoint> list;
  std::vector<int> file_index;  // per list entry
  Waypoint start;
  start.p_w_m = Eigen::Vector3d(m.home_w_m.x(), m.home_w_m.y(), m.takeoff_height_m);
  start.yaw_rad = m.home_yaw_deg * kDegToRad;
  list.push_back(start);
  file_index.push_back(-1);
  for (int r = 0; r < m.repeat; ++r) {
    for (size_t i = 0; i < m.waypoints.size(); ++i) {
      const MissionWaypoint& mw = m.waypoints[i];
      Waypoint w;
      w.p_w_m = mw.p_w_m;
      w.v_w_mps = mw.v_w_mps;
      w.a_w_mps2 = mw.a_w_mps2;
      if (mw.yaw_deg) w.yaw_rad = *mw.yaw_deg * kDegToRad;
      w.hold_s = mw.hold_s;
      list.push_back(w);
      file_index.push_back(static_cast<int>(i));
    }
  }
  if (m.reference == ReferenceMode::kStep) {
    // Piecewise-constant reference: the take-off point, then each waypoint for hold_s.
    std::vector<TrajectorySegment> segments;
    double yaw_rad = m.home_yaw_deg * kDegToRad;
    for (size_t k = 1; k < list.size(); ++k) {
      if (list[k].yaw_rad) yaw_rad = *list[k].yaw_rad;
      TrajectorySegment s;
      s.duration_s = list[k].hold_s;
      for (int axis = 0; axis < 3; ++axis) {
        s.position[axis] = Polynomial::constant(list[k].p_w_m(axis), 9);
      }
      s.yaw = Polynomial::constant(yaw_rad, 5);
      s.is_hold = true;
      s.end_waypoint = static_cast<int>(k);
      segments.push_back(std::move(s));
      plan.segment_waypoint.push_back(file_index[k]);
    }
    plan.trajectory = Trajectory(std::move(segments));
    plan.allocation.trajectory = plan.trajectory;
    plan.allocation.within_limits = true;
    return plan;
  }
  plan.allocation = plan_trajectory(list, planner_options(m));
  plan.trajectory = plan.allocation.trajectory;
  for (const auto& s : plan.trajectory.segments()) {
    plan.segment_waypoint.push_back(file_index.at(s.end_waypoint));
  }
  return plan;
}

}  // namespace kestrel::missions

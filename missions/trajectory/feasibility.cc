#include "missions/trajectory/feasibility.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

namespace kestrel::missions {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr int kKinds = 8;

bool is_angle(ViolationKind k) { return k == ViolationKind::kTilt; }
bool is_rate(ViolationKind k) { return k == ViolationKind::kYawRate; }

}  // namespace

const char* to_string(ViolationKind kind) {
  switch (kind) {
    case ViolationKind::kSpeed: return "speed";
    case ViolationKind::kAcceleration: return "acceleration";
    case ViolationKind::kTilt: return "tilt";
    case ViolationKind::kThrustLow: return "thrust below minimum";
    case ViolationKind::kThrustHigh: return "thrust above maximum";
    case ViolationKind::kYawRate: return "yaw rate";
    case ViolationKind::kHeightLow: return "height below minimum";
    case ViolationKind::kHeightHigh: return "height above maximum";
  }
  return "unknown";
}

std::string Violation::describe(bool with_segment) const {
  const bool below = kind == ViolationKind::kThrustLow || kind == ViolationKind::kHeightLow;
  double value = worst_value;
  double bound = limit;
  const char* unit = "";
  switch (kind) {
    case ViolationKind::kSpeed: unit = "m/s"; break;
    case ViolationKind::kAcceleration:
    case ViolationKind::kThrustLow:
    case ViolationKind::kThrustHigh: unit = "m/s^2"; break;
    case ViolationKind::kTilt: unit = "deg"; break;
    case ViolationKind::kYawRate: unit = "deg/s"; break;
    case ViolationKind::kHeightLow:
    case ViolationKind::kHeightHigh: unit = "m"; break;
  }
  if (is_angle(kind) || is_rate(kind)) {
    value *= kRadToDeg;
    bound *= kRadToDeg;
  }
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer),
                "%s %.3g %s at t=%.2f s (%.2f..%.2f s) %s %.3g %s", to_string(kind), value, unit,
                t_worst_s, t_start_s, t_end_s, below ? "is below" : "exceeds", bound, unit);
  std::string text = buffer;
  if (with_segment) {
    text += " in segment " + std::to_string(segment) + " (to waypoint " +
            std::to_string(end_waypoint) + ")";
  }
  return text;
}

std::vector<std::string> VehicleLimits::problems() const {
  std::vector<std::string> out;
  auto positive = [&](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) out.push_back(std::string(name) + " must be finite and > 0");
  };
  positive(max_speed_mps, "max_speed_mps");
  positive(max_accel_mps2, "max_accel_mps2");
  positive(max_tilt_rad, "max_tilt_rad");
  positive(max_thrust_mps2, "max_thrust_mps2");
  positive(max_yaw_rate_radps, "max_yaw_rate_radps");
  if (!std::isfinite(min_thrust_mps2) || min_thrust_mps2 < 0.0 ||
      min_thrust_mps2 >= max_thrust_mps2) {
    out.push_back("min_thrust_mps2 must be finite, >= 0 and < max_thrust_mps2");
  }
  if (std::isnan(min_height_m) || std::isnan(max_height_m) || min_height_m >= max_height_m) {
    out.push_back("min_height_m must be < max_height_m");
  }
  if (!std::isfinite(relative_tolerance) || relative_tolerance < 0.0) {
    out.push_back("relative_tolerance must be finite and >= 0");
  }
  return out;
}

std::vector<Violation> check_feasibility(const Trajectory& trajectory, const VehicleLimits& limits,
                                         double dt_s) {
  if (const auto p = limits.problems(); !p.empty()) {
    throw std::invalid_argument("check_feasibility: invalid limits: " + p.front());
  }
  if (!(dt_s > 0.0)) throw std::invalid_argument("check_feasibility: dt_s must be > 0");

  std::vector<Violation> out;
  std::array<std::optional<Violation>, kKinds> open;
  const double slack = 1.0 + limits.relative_tolerance;

  auto close = [&](int k) {
    if (open[k]) out.push_back(*open[k]);
    open[k].reset();
  };
  // excess > 0 means violated; larger excess is worse.
  auto visit = [&](ViolationKind kind, const TrajectorySample& s, int segment, double value,
                   double limit, double excess) {
    const int k = static_cast<int>(kind);
    if (excess <= 0.0) {
      close(k);
      return;
    }
    if (open[k] && open[k]->segment != segment) close(k);
    if (!open[k]) {
      Violation v;
      v.kind = kind;
      v.segment = segment;
      v.end_waypoint = trajectory.segments()[segment].end_waypoint;
      v.t_start_s = v.t_worst_s = s.t_s;
      v.worst_value = value;
      v.limit = limit;
      open[k] = v;
    }
    Violation& v = *open[k];
    v.t_end_s = s.t_s;
    const bool below = kind == ViolationKind::kThrustLow || kind == ViolationKind::kHeightLow;
    if (below ? value < v.worst_value : value > v.worst_value) {
      v.worst_value = value;
      v.t_worst_s = s.t_s;
    }
  };

  const auto& segments = trajectory.segments();
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    const double t0 = trajectory.segment_start_s(i);
    const double duration = segments[i].duration_s;
    const int n = std::max(1, static_cast<int>(std::ceil(duration / dt_s)));
    for (int k = 0; k <= n; ++k) {
      TrajectorySample s = trajectory.sample(t0 + duration * k / n);
      const int seg = i;  // attribute the shared end sample to this segment
      const double speed = s.v_w_mps.norm();
      const double accel = s.a_w_mps2.norm();
      const Eigen::Vector3d f = s.a_w_mps2 + Eigen::Vector3d(0.0, 0.0, kGravity_mps2);
      const double thrust = f.norm();
      const double tilt = std::atan2(f.head<2>().norm(), f.z());
      const double yaw_rate = std::abs(s.yaw_rate_radps);
      const double z = s.p_w_m.z();
      visit(ViolationKind::kSpeed, s, seg, speed, limits.max_speed_mps,
            speed - limits.max_speed_mps * slack);
      visit(ViolationKind::kAcceleration, s, seg, accel, limits.max_accel_mps2,
            accel - limits.max_accel_mps2 * slack);
      visit(ViolationKind::kTilt, s, seg, tilt, limits.max_tilt_rad, tilt - limits.max_tilt_rad);
      visit(ViolationKind::kThrustLow, s, seg, thrust, limits.min_thrust_mps2,
            limits.min_thrust_mps2 - thrust);
      visit(ViolationKind::kThrustHigh, s, seg, thrust, limits.max_thrust_mps2,
            thrust - limits.max_thrust_mps2);
      visit(ViolationKind::kYawRate, s, seg, yaw_rate, limits.max_yaw_rate_radps,
            yaw_rate - limits.max_yaw_rate_radps * slack);
      visit(ViolationKind::kHeightLow, s, seg, z, limits.min_height_m, limits.min_height_m - z);
      visit(ViolationKind::kHeightHigh, s, seg, z, limits.max_height_m, z - limits.max_height_m);
    }
  }
  for (int k = 0; k < kKinds; ++k) close(k);
  std::sort(out.begin(), out.end(), [](const Violation& a, const Violation& b) {
    return a.t_start_s != b.t_start_s ? a.t_start_s < b.t_start_s : a.kind < b.kind;
  });
  return out;
}

}  // namespace kestrel::missions

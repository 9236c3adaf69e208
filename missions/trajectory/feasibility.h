// Feasibility of a trajectory against the vehicle's limits, checked before flight.
//
// The thrust direction follows from the reference acceleration: a multirotor must produce the
// specific force f_w = a_w + g e_z (per unit mass, m/s^2), so
//   thrust per unit mass  |f_w|                       in [min_thrust_mps2, max_thrust_mps2]
//   tilt                  atan2(|a_xy|, g + a_z)     <= max_tilt_rad   (angle of f_w from e_z)
// plus max speed |v|, max acceleration |a|, max |yaw rate| and the height bounds on p_z.
// Defaults: the flown system's controller bounds (../shared/docs/vehicle-and-sensor-facts.md):
// roll/pitch <= 28 deg, thrust per unit mass 5..20 m/s^2, yaw rate <= 1.5 rad/s.
//
// The trajectory is sampled every dt_s (and at every segment end); consecutive violating samples
// of one kind within one segment form one Violation with its interval, worst time and worst value,
// so every distinct violation is reported, each once.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "missions/trajectory/trajectory.h"

namespace kestrel::missions {

inline constexpr double kGravity_mps2 = 9.80665;

struct VehicleLimits {
  double max_speed_mps = 5.0;
  double max_accel_mps2 = 5.0;
  double max_tilt_rad = 28.0 * 3.14159265358979323846 / 180.0;
  double min_thrust_mps2 = 5.0;
  double max_thrust_mps2 = 20.0;
  double max_yaw_rate_radps = 1.5;
  double min_height_m = -std::numeric_limits<double>::infinity();
  double max_height_m = std::numeric_limits<double>::infinity();
  // Relative slack on the speed/acceleration/yaw-rate limits (the time allocation's tolerance).
  double relative_tolerance = 5e-3;

  std::vector<std::string> problems() const;
};

enum class ViolationKind {
  kSpeed,
  kAcceleration,
  kTilt,
  kThrustLow,
  kThrustHigh,
  kYawRate,
  kHeightLow,
  kHeightHigh,
};

const char* to_string(ViolationKind kind);

struct Violation {
  ViolationKind kind = ViolationKind::kSpeed;
  int segment = 0;            // trajectory segment index
  int end_waypoint = -1;      // the waypoint that segment ends at (TrajectorySegment)
  double t_start_s = 0.0;     // first violating sample
  double t_end_s = 0.0;       // last violating sample
  double t_worst_s = 0.0;     // sample of the worst value
  double worst_value = 0.0;   // in the unit of the kind: m/s, m/s^2, rad, m/s^2, rad/s, m
  double limit = 0.0;         // the bound that was crossed, same unit

  // "tilt 39.1 deg at t=2.35 s (2.10..2.61 s) exceeds 28.0 deg in segment 1 (to waypoint 2)";
  // without_segment: the text up to "deg".
  std::string describe(bool with_segment = true) const;
};

// Throws std::invalid_argument when limits.problems() is not empty or dt_s <= 0.
std::vector<Violation> check_feasibility(const Trajectory& trajectory, const VehicleLimits& limits,
                                         double dt_s = 0.005);

}  // namespace kestrel::missions

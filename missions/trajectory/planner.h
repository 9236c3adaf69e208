// Minimum-snap trajectories through waypoints with limit-respecting time allocation and yaw.
//
// Position: degree-9 polynomials per axis minimising the integrated squared snap, C^4 at interior
// waypoints (position..snap continuous), solved in closed form (min_derivative.h, Richter et al.
// 2013). Yaw: degree-5 polynomials minimising the integrated squared yaw jerk (C^2: yaw, yaw rate
// and yaw acceleration continuous), solved the same way with the same segment times; degree 5 is
// the lowest degree for which a minimum-jerk segment can match angle, rate and acceleration at both
// ends, which keeps the yaw-rate command smooth.
//
// Waypoint 0 is the start. The trajectory starts and ends at rest (all derivatives zero). A waypoint
// with hold_s > 0 is also reached at rest and held: the problem splits there into independent
// rest-to-rest pieces joined by stationary hold segments. Optional fixed velocity/acceleration at
// interior waypoints become fixed derivative values in the solve.
//
// Time allocation: (1) initial guess per segment from a trapezoidal speed profile (accelerate at
// max_accel to max_speed, cruise, decelerate: T = d/v + v/a, or 2 sqrt(d/a) for short segments),
// and the same for the yaw change against max_yaw_rate; (2) optionally, the gradient-based
// redistribution of Richter et al. Sec. 3.4: minimise J(T) at a fixed total time by projected
// gradient descent (central differences of J); (3) scale all segment times of a piece by
// s = max(v_peak / v_max, sqrt(a_peak / a_max), yawrate_peak / yawrate_max) and re-solve until s is
// within tolerance of 1 (uniform scaling is exact for rest-to-rest pieces: v ~ 1/s, a ~ 1/s^2; with
// fixed waypoint velocities it is iterated). With `tighten` the times also shrink until a limit is
// reached, so the trajectory is as fast as the limits allow.
//
// Yaw along the path: a waypoint's given yaw always wins. Otherwise, in kGiven mode the previous
// waypoint's yaw is kept (the first defaults to 0); in kFaceTravel mode the yaw at a waypoint is the
// direction of the horizontal velocity there (or of the chord to the next/previous waypoint where
// the vehicle is at rest or moving vertically). Waypoint yaws are unwrapped (each within pi of the
// previous), so the vehicle always turns the short way, and interpolated with the yaw polynomials.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "missions/trajectory/trajectory.h"

namespace kestrel::missions {

struct Waypoint {
  Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> v_w_mps;   // fixed velocity (interior waypoints without hold)
  std::optional<Eigen::Vector3d> a_w_mps2;  // fixed acceleration (same)
  std::optional<double> yaw_rad;            // given yaw
  double hold_s = 0.0;                      // reach at rest and hold this long
};

enum class YawMode { kGiven, kFaceTravel };

struct TrajectoryLimits {
  double max_speed_mps = 1.0;
  double max_accel_mps2 = 1.0;
  double max_yaw_rate_radps = 1.5;  // facts file: yaw rate <= 1.5 rad/s
};

struct PlannerOptions {
  TrajectoryLimits limits;
  YawMode yaw_mode = YawMode::kGiven;
  bool tighten = true;          // also shorten times until a limit is reached
  bool refine_times = false;    // Richter et al. gradient redistribution before the scaling
  int refine_iterations = 40;
  int max_scaling_iterations = 80;
  double scaling_tolerance = 2e-3;  // accept s in [1 - tol, 1] (or s <= 1 without tighten)
  int samples_per_segment = 100;    // for the peak search in the scaling
  double min_segment_s = 0.1;
  double face_travel_min_speed_mps = 0.1;  // below: use the chord direction for the heading

  // Every problem with the options, empty when valid.
  std::vector<std::string> problems() const;
};

struct PlanResult {
  Trajectory trajectory;
  bool within_limits = false;  // the sampled peaks are within the limits (+ tolerance)
  double peak_speed_mps = 0.0;
  double peak_accel_mps2 = 0.0;
  double peak_yaw_rate_radps = 0.0;
  int scaling_iterations = 0;
  double initial_snap_cost = 0.0;  // of the initial time guess (at the final total time scale)
  double refined_snap_cost = 0.0;  // after refinement (equal to initial without refine_times)
};

// Throws std::invalid_argument (message names the waypoint index and field) for invalid input:
// no waypoints, non-finite values, negative hold, velocity/acceleration at the first or last
// waypoint or together with a hold, invalid options.
PlanResult plan_trajectory(const std::vector<Waypoint>& waypoints, const PlannerOptions& options);

// Trapezoidal-profile duration of a rest-to-rest move of `distance` with the given rate limits.
double trapezoid_duration_s(double distance, double max_rate, double max_rate_derivative);

}  // namespace kestrel::missions

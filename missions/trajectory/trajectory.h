// A piecewise-polynomial reference trajectory in the world frame w (z up, metres, seconds from the
// trajectory start): 3-D position and yaw per segment, and its sampling.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "missions/trajectory/polynomial.h"

namespace kestrel::missions {

// The reference at one time. Derivatives are of the world-frame position; yaw about w's z axis.
struct TrajectorySample {
  double t_s = 0.0;                                 // from the trajectory start
  Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();  // position
  Eigen::Vector3d v_w_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_w_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d j_w_mps3 = Eigen::Vector3d::Zero();  // jerk
  Eigen::Vector3d s_w_mps4 = Eigen::Vector3d::Zero();  // snap
  double yaw_rad = 0.0;          // wrapped to [-pi, pi)
  double yaw_unwrapped_rad = 0.0;  // continuous along the trajectory
  double yaw_rate_radps = 0.0;
  double yaw_accel_radps2 = 0.0;
  int segment = 0;  // index of the segment the time falls in
};

struct TrajectorySegment {
  double duration_s = 0.0;
  std::array<Polynomial, 3> position;  // x, y, z in w (local time)
  Polynomial yaw;                      // unwrapped yaw, rad
  bool is_hold = false;                // a stationary hold inserted at a waypoint
  int end_waypoint = -1;               // index of the input waypoint this segment ends at
};

class Trajectory {
 public:
  Trajectory() = default;
  explicit Trajectory(std::vector<TrajectorySegment> segments);

  // Samples are clamped to [0, duration]: before the start the start state, after the end the end
  // state (derivatives of the last segment's end, which is at rest for planned trajectories).
  TrajectorySample sample(double t_s) const;
  TrajectorySample sample_ns(int64_t t_ns) const { return sample(static_cast<double>(t_ns) * 1e-9); }
  // Samples every dt_s from 0, plus the final time.
  std::vector<TrajectorySample> sample_uniform(double dt_s) const;

  double duration_s() const { return duration_s_; }
  bool empty() const { return segments_.empty(); }
  const std::vector<TrajectorySegment>& segments() const { return segments_; }
  double segment_start_s(int segment) const { return start_s_.at(segment); }
  int segment_at(double t_s) const;

  // int of the squared snap of the position over the whole trajectory (sum over axes).
  double snap_cost() const;
  // Arc length, integrated from samples every dt_s (trapezoid on the speed).
  double path_length_m(double dt_s = 1e-3) const;
  double max_speed_mps(double dt_s = 1e-3) const;
  double max_accel_mps2(double dt_s = 1e-3) const;
  double max_yaw_rate_radps(double dt_s = 1e-3) const;

 private:
  std::vector<TrajectorySegment> segments_;
  std::vector<double> start_s_;
  double duration_s_ = 0.0;
};

}  // namespace kestrel::missions

#include "missions/trajectory/trajectory.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace kestrel::missions {
namespace {

double wrap_pi(double angle_rad) {
  const double wrapped = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  return wrapped >= std::numbers::pi ? wrapped - 2.0 * std::numbers::pi : wrapped;
}

}  // namespace

Trajectory::Trajectory(std::vector<TrajectorySegment> segments) : segments_(std::move(segments)) {
  start_s_.reserve(segments_.size());
  double t = 0.0;
  for (const auto& s : segments_) {
    start_s_.push_back(t);
    t += s.duration_s;
  }
  duration_s_ = t;
}

int Trajectory::segment_at(double t_s) const {
  if (segments_.empty()) return -1;
  const auto it = std::upper_bound(start_s_.begin(), start_s_.end(), t_s);
  const int index = static_cast<int>(it - start_s_.begin()) - 1;
  return std::clamp(index, 0, static_cast<int>(segments_.size()) - 1);
}

TrajectorySample Trajectory::sample(double t_s) const {
  TrajectorySample out;
  out.t_s = t_s;
  if (segments_.empty()) return out;
  const double t_clamped = std::clamp(t_s, 0.0, duration_s_);
  const int i = segment_at(t_clamped);
  const TrajectorySegment& seg = segments_[i];
  const double tau = std::clamp(t_clamped - start_s_[i], 0.0, seg.duration_s);
  for (int axis = 0; axis < 3; ++axis) {
    const Polynomial& p = seg.position[axis];
    out.p_w_m(axis) = p.evaluate(tau, 0);
    out.v_w_mps(axis) = p.evaluate(tau, 1);
    out.a_w_mps2(axis) = p.evaluate(tau, 2);
    out.j_w_mps3(axis) = p.evaluate(tau, 3);
    out.s_w_mps4(axis) = p.evaluate(tau, 4);
  }
  out.yaw_unwrapped_rad = seg.yaw.evaluate(tau, 0);
  out.yaw_rad = wrap_pi(out.yaw_unwrapped_rad);
  out.yaw_rate_radps = seg.yaw.evaluate(tau, 1);
  out.yaw_accel_radps2 = seg.yaw.evaluate(tau, 2);
  out.segment = i;
  return out;
}

std::vector<TrajectorySample> Trajectory::sample_uniform(double dt_s) const {
  std::vector<TrajectorySample> out;
  if (segments_.empty() || !(dt_s > 0.0)) return out;
  const auto n = static_cast<long>(std::floor(duration_s_ / dt_s));
  out.reserve(n + 2);
  for (long k = 0; k <= n; ++k) out.push_back(sample(static_cast<double>(k) * dt_s));
  if (out.back().t_s < duration_s_) out.push_back(sample(duration_s_));
  return out;
}

double Trajectory::snap_cost() const {
  double cost = 0.0;
  for (const auto& s : segments_) {
    for (const auto& p : s.position) cost += p.derivative_cost(4, s.duration_s);
  }
  return cost;
}

double Trajectory::path_length_m(double dt_s) const {
  const auto samples = sample_uniform(dt_s);
  double length = 0.0;
  for (size_t k = 1; k < samples.size(); ++k) {
    const double dt = samples[k].t_s - samples[k - 1].t_s;
    length += 0.5 * dt * (samples[k].v_w_mps.norm() + samples[k - 1].v_w_mps.norm());
  }
  return length;
}

double Trajectory::max_speed_mps(double dt_s) const {
  double m = 0.0;
  for (const auto& s : sample_uniform(dt_s)) m = std::max(m, s.v_w_mps.norm());
  return m;
}

double Trajectory::max_accel_mps2(double dt_s) const {
  double m = 0.0;
  for (const auto& s : sample_uniform(dt_s)) m = std::max(m, s.a_w_mps2.norm());
  return m;
}

double Trajectory::max_yaw_rate_radps(double dt_s) const {
  double m = 0.0;
  for (const auto& s : sample_uniform(dt_s)) m = std::max(m, std::abs(s.yaw_rate_radps));
  return m;
}

}  // namespace kestrel::missions

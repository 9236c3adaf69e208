#include "sim/vehicle/dynamics.h"

#include <algorithm>
#include <cmath>

namespace kestrel::sim {

namespace {
// State vector offsets of the integrator.
constexpr int kP = 0, kV = 3, kRoll = 6, kRollRate = 7, kPitch = 8, kPitchRate = 9, kYaw = 10,
              kYawRate = 11, kThrust = 12;
// Horizontal speeds below this are "at rest" for static friction [m/s].
constexpr double kRestSpeedMps = 1e-6;

Eigen::Matrix3d euler_zyx(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}
}  // namespace

Eigen::Matrix3d RigidBodyState::R_w_b() const { return euler_zyx(roll_rad, pitch_rad, yaw_rad); }

Eigen::Quaterniond RigidBodyState::q_w_b() const {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX());
}

Eigen::Vector3d RigidBodyState::w_b_radps() const {
  // ZYX Euler kinematics: w_b = [droll - sin(pitch) dyaw,
  //                              cos(roll) dpitch + sin(roll) cos(pitch) dyaw,
  //                              -sin(roll) dpitch + cos(roll) cos(pitch) dyaw].
  const double sr = std::sin(roll_rad), cr = std::cos(roll_rad);
  const double sp = std::sin(pitch_rad), cp = std::cos(pitch_rad);
  return {roll_rate_radps - sp * yaw_rate_radps,
          cr * pitch_rate_radps + sr * cp * yaw_rate_radps,
          -sr * pitch_rate_radps + cr * cp * yaw_rate_radps};
}

M100Dynamics::M100Dynamics(const VehicleParams& params) : params_(params) { params_.validate(); }

double M100Dynamics::thrust_of_throttle_N(double throttle_pct) const {
  return (throttle_pct - params_.thrust_map_offset_pct) / params_.thrust_map_slope_pct_per_N;
}

double M100Dynamics::throttle_of_thrust_pct(double thrust_N) const {
  return params_.thrust_map_offset_pct + params_.thrust_map_slope_pct_per_N * thrust_N;
}

Eigen::Vector3d M100Dynamics::air_force_w_N(const Eigen::Vector3d& v_w_mps, double thrust_N,
                                            const Eigen::Vector3d& wind_w_mps) const {
  const Eigen::Vector3d v_rel = v_w_mps - wind_w_mps;
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  f.head<2>() = -thrust_N * params_.drag_linear_per_thrust_spm * v_rel.head<2>();
  f -= params_.drag_quadratic_Ns2pm2.cwiseProduct(v_rel.cwiseAbs().cwiseProduct(v_rel));
  return f;
}

M100Dynamics::Vec M100Dynamics::derivative(const Vec& x, const ActuatorInput& u,
                                           const Eigen::Vector3d& wind_w_mps) const {
  const VehicleParams& p = params_;
  Vec dx;
  const double thrust = x[kThrust];
  const Eigen::Vector3d v = x.segment<3>(kV);
  const Eigen::Vector3d z_b_w = euler_zyx(x[kRoll], x[kPitch], x[kYaw]).col(2);
  const Eigen::Vector3d f = z_b_w * thrust + air_force_w_N(v, thrust, wind_w_mps);
  dx.segment<3>(kP) = v;
  dx.segment<3>(kV) = f / p.mass_kg - Eigen::Vector3d(0.0, 0.0, p.gravity_mps2);
  const double wn2 = p.attitude_natural_frequency_radps * p.attitude_natural_frequency_radps;
  const double c = 2.0 * p.attitude_damping * p.attitude_natural_frequency_radps;
  dx[kRoll] = x[kRollRate];
  dx[kRollRate] = wn2 * (p.attitude_gain * u.roll_target_rad - x[kRoll]) - c * x[kRollRate];
  dx[kPitch] = x[kPitchRate];
  dx[kPitchRate] = wn2 * (p.attitude_gain * u.pitch_target_rad - x[kPitch]) - c * x[kPitchRate];
  dx[kYaw] = x[kYawRate];
  dx[kYawRate] = (p.yaw_rate_gain * u.yaw_rate_target_radps - x[kYawRate]) /
                 p.yaw_rate_time_constant_s;
  const double t_cmd = std::clamp(u.thrust_target_N, 0.0, p.max_thrust_N);
  dx[kThrust] = (t_cmd - thrust) / p.thrust_time_constant_s;
  dx.tail<2>().setZero();
  return dx;
}

void M100Dynamics::step(RigidBodyState& s, const ActuatorInput& u,
                        const Eigen::Vector3d& wind_w_mps, double dt_s) {
  const VehicleParams& p = params_;
  const double weight_N = p.mass_kg * p.gravity_mps2;
  const Eigen::Vector3d air_N = air_force_w_N(s.v_w_b_mps, s.thrust_N, wind_w_mps);
  const double lift_N = s.thrust_N * s.R_w_b()(2, 2) + air_N.z();
  resting_ = s.p_w_b_m.z() <= 0.0 && s.v_w_b_mps.z() <= 0.0 && lift_N < weight_N;

  if (resting_) {
    // On the landing gear: level, no vertical motion, friction against horizontal forces.
    const double t_cmd = std::clamp(u.thrust_target_N, 0.0, p.max_thrust_N);
    s.thrust_N += (t_cmd - s.thrust_N) * (1.0 - std::exp(-dt_s / p.thrust_time_constant_s));
    s.p_w_b_m.z() = 0.0;
    s.v_w_b_mps.z() = 0.0;
    s.roll_rad = s.roll_rate_radps = s.pitch_rad = s.pitch_rate_radps = 0.0;
    s.yaw_rate_radps = 0.0;
    const double normal_N = weight_N - lift_N;
    const Eigen::Vector2d f_h = air_N.head<2>();
    Eigen::Vector2d v_h = s.v_w_b_mps.head<2>();
    const double friction_N = p.ground_friction * normal_N;
    Eigen::Vector2d a_h = Eigen::Vector2d::Zero();
    if (v_h.norm() < kRestSpeedMps) {
      if (f_h.norm() > friction_N) a_h = (f_h - friction_N * f_h.normalized()) / p.mass_kg;
      v_h = a_h * dt_s;
    } else {
      a_h = (f_h - friction_N * v_h.normalized()) / p.mass_kg;
      const Eigen::Vector2d v_next = v_h + a_h * dt_s;
      v_h = v_next.dot(v_h) <= 0.0 ? Eigen::Vector2d::Zero() : v_next;  // friction stops it
    }
    s.p_w_b_m.head<2>() += v_h * dt_s;
    s.v_w_b_mps.head<2>() = v_h;
    a_w_mps2_ << a_h, 0.0;
    f_w_mps2_ = a_w_mps2_ + Eigen::Vector3d(0.0, 0.0, p.gravity_mps2);
    return;
  }

  Vec x;
  x.segment<3>(kP) = s.p_w_b_m;
  x.segment<3>(kV) = s.v_w_b_mps;
  x[kRoll] = s.roll_rad;
  x[kRollRate] = s.roll_rate_radps;
  x[kPitch] = s.pitch_rad;
  x[kPitchRate] = s.pitch_rate_radps;
  x[kYaw] = s.yaw_rad;
  x[kYawRate] = s.yaw_rate_radps;
  x[kThrust] = s.thrust_N;
  x.tail<2>().setZero();
  const Vec k1 = derivative(x, u, wind_w_mps);
  const Vec k2 = derivative(x + 0.5 * dt_s * k1, u, wind_w_mps);
  const Vec k3 = derivative(x + 0.5 * dt_s * k2, u, wind_w_mps);
  const Vec k4 = derivative(x + dt_s * k3, u, wind_w_mps);
  x += dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);

  s.p_w_b_m = x.segment<3>(kP);
  s.v_w_b_mps = x.segment<3>(kV);
  s.roll_rad = x[kRoll];
  s.roll_rate_radps = x[kRollRate];
  s.pitch_rad = x[kPitch];
  s.pitch_rate_radps = x[kPitchRate];
  s.yaw_rad = std::remainder(x[kYaw], 2.0 * M_PI);
  s.yaw_rate_radps = x[kYawRate];
  s.thrust_N = x[kThrust];
  const Vec dx = derivative(x, u, wind_w_mps);
  a_w_mps2_ = dx.segment<3>(kV);
  if (s.p_w_b_m.z() < 0.0) {
    // Touch-down: the ground stops the fall (an inelastic contact).
    s.p_w_b_m.z() = 0.0;
    if (s.v_w_b_mps.z() < 0.0) s.v_w_b_mps.z() = 0.0;
    a_w_mps2_.z() = std::max(a_w_mps2_.z(), 0.0);
  }
  f_w_mps2_ = a_w_mps2_ + Eigen::Vector3d(0.0, 0.0, p.gravity_mps2);
}

}  // namespace kestrel::sim

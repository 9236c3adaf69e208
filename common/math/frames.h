// The project's one list of frames and the conversions to and from the autopilot's frames.
//
// Frame letters (right-handed; paper sec. "Coordinate systems definition", ROS convention):
//   w  world: gravity-aligned, z up, fixed where VI odometry starts ("ENU-like": x and y
//      horizontal, z = -gravity direction). When the autopilot's ground frame is converted, w is
//      the NED frame n turned by pi about its x-axis: x north, y west, z up (R_w_n = Rx(pi)).
//   o  odometry: the VIO's fixed frame; identical to w in the paper, distinct once external pose
//      measurements (GPS, laser tracker) are fused.
//   b  body: the vehicle IMU frame as in the paper, FLU: x forward, y left, z up.
//   c  camera (ZR300 fisheye), optical convention: x right, y down, z along the optical axis.
//   v  VI-sensor IMU (ZR300 IMU).
//   n  NED: the N1 autopilot's ground frame, x north, y east, z down.
//   d  the N1 autopilot's body frame, FRD: x forward, y right, z down.
//
// Naming rule (../shared/STYLE.md #5): T_a_b maps coordinates in frame b into frame a,
//   p_a = T_a_b * p_b, so T_a_c = T_a_b * T_b_c (inner letters cancel). Likewise R_a_b, q_a_b.
//   p_a_b is the origin of b expressed in a; v_w_b the velocity of b in w; w_b (omega) body rates.
//
// Autopilot <-> paper: the paper turns every N1 measurement by pi about x ("rotated pi along the
// x-axis to align with B"), on both sides:
//   R_b_d = Rx(pi) = diag(1, -1, -1),   R_w_n = Rx(pi) = diag(1, -1, -1),
//   R_w_b = R_w_n * R_n_d * R_d_b.
// Since Rx(pi) Rz(a) Rx(pi) = Rz(-a) and Rx(pi) Ry(a) Rx(pi) = Ry(-a), the ZYX Euler angles map as
//   roll_b = roll_d,  pitch_b = -pitch_d,  yaw_w = -yaw_n,
// and body rates as omega_b = (p, -q, -r). These are the N1 link's sign rules
// (../shared/docs/n1-protocol.md, flag 0x2A): roll_deg = roll, pitch_deg = -pitch,
// yawrate_deg = -yawrate.
#pragma once

#include "common/math/so3.h"

namespace kestrel::math {

// Rx(pi): FRD autopilot body d -> FLU body b (its own inverse, so also R_d_b).
Mat3 R_b_d();
Quat q_b_d();  // (w, x, y, z) = (0, 1, 0, 0)
// Rx(pi): NED ground n -> z-up world w (north-west-up; its own inverse, so also R_n_w).
Mat3 R_w_n();
Quat q_w_n();

// Vectors (velocities, accelerations, rates, positions): v_b = R_b_d v_d = (x, -y, -z) etc.
Vec3 body_from_frd(const Vec3& v_d);
Vec3 frd_from_body(const Vec3& v_b);
Vec3 world_from_ned(const Vec3& v_n);
Vec3 ned_from_world(const Vec3& v_w);

// Attitude: q_w_b = q_w_n * q_n_d * q_d_b, and back. Results are canonical (w >= 0).
// q_n_d is the N1 broadcast attitude quaternion (sent as w, x, y, z: use quat_from_wxyz).
Quat q_w_b_from_q_n_d(const Quat& q_n_d);
Quat q_n_d_from_q_w_b(const Quat& q_w_b);

// ZYX Euler angles of R_n_d <-> of R_w_b: (roll, pitch, yaw) -> (roll, -pitch, -yaw).
EulerZyx euler_w_b_from_euler_n_d(const EulerZyx& e_n_d);
EulerZyx euler_n_d_from_euler_w_b(const EulerZyx& e_w_b);

// The attitude part of an N1 movement-control setpoint with flag 0x2A (body frame, angle mode,
// yaw rate): roll and pitch in degrees, yaw rate in degrees per second, all in the FRD frame.
struct N1AttitudeSetpoint {
  double roll_deg = 0.0;
  double pitch_deg = 0.0;
  double yawrate_dps = 0.0;  // deg/s
};

// From the paper's controller output (body FLU, rad and rad/s):
//   roll_deg = deg(roll_rad), pitch_deg = -deg(pitch_rad), yawrate_dps = -deg(yawrate_radps).
N1AttitudeSetpoint n1_setpoint_from_body(double roll_rad, double pitch_rad, double yawrate_radps);
// The inverse (for the simulator, which receives the setpoint). Returns (roll, pitch, yawrate) in
// the body FLU frame, rad and rad/s.
Vec3 body_from_n1_setpoint(const N1AttitudeSetpoint& sp);

}  // namespace kestrel::math
